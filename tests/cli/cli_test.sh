#!/usr/bin/env bash
# snapmc CLI end to end: each check prints its name and fails the test on the first error.
set -u
snapmc="$1"; data="$2"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }

"$snapmc" --version | grep -q "snapmc" || fail "--version"; ok "--version"
"$snapmc" --help >/dev/null || fail "--help"; ok "--help"

# tables
"$snapmc" table gen --cell cube --verify -o "$tmp/cube.xit" >/dev/null || fail "table gen cube"
"$snapmc" table info "$tmp/cube.xit" | grep -q "entries:        6561" || fail "table info entries"
"$snapmc" table verify "$tmp/cube.xit" | grep -q "verified" || fail "table verify"
"$snapmc" table gen --cell pyramid --labels binary --orient pos -o "$tmp/p.xit" >/dev/null || fail "table gen binary pos"
"$snapmc" table info "$tmp/p.xit" | grep -q "entries:        32" || fail "binary pyramid entries"
"$snapmc" table gen --cell-file "$data/cells/pentagonal_prism.txt" -o "$tmp/pp.xit" >/dev/null || fail "user cell"
ok "table gen/info/verify"
# a broken table fails verification with exit status 3: drop one triangle of a non-empty entry
python3 - "$tmp/cube.xit" "$tmp/broken.xit" <<'PY'
import re, sys
s = open(sys.argv[1]).read()
m = re.search(r"<s> 1 (\d+) (\d+) (\d+) </s>", s)
s = s[:m.start()] + "<s> 0 </s>" + s[m.end():]
open(sys.argv[2], "w").write(s)
PY
"$snapmc" table verify "$tmp/broken.xit" >/dev/null 2>"$tmp/err"; rc=$?
[ "$rc" -eq 3 ] || fail "verify of a broken table exits 3 (got $rc)"
grep -q "separation" "$tmp/err" || fail "verify names the failed check"
ok "broken table rejected"
"$snapmc" table gen --cell dodecahedron -o "$tmp/x.xit" 2>"$tmp/err" && fail "unknown cell accepted"
grep -q "unknown cell" "$tmp/err" || fail "unknown cell message"; [ ! -e "$tmp/x.xit" ] || fail "file written on error"
ok "bad cell"

# meshing a volume
fuel="$data/volumes/fuel_64x64x64_uint8.nhdr"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --stats-json "$tmp/s.json" -o "$tmp/f.ply" >/dev/null || fail "mesh fuel"
python3 - "$tmp/s.json" <<'PY' || fail "mesh stats json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["degenerate_triangles"] == 0, j
assert j["min_angle_deg"] >= 12.7 and j["max_angle_deg"] <= 144.2 and j["min_edge_length"] >= 0.42, j
assert j["snapped_vertices"] > 0 and j["mesh_s"] >= 0
PY
ok "mesh fuel snapmc 0.3 within Table 1 bounds"
"$snapmc" mesh "$fuel" --iso 80 --classic --stats -o "$tmp/c.stl" | grep -E "^degenerate_triangles +[1-9]" >/dev/null \
  || fail "classic MC shows degenerate triangles at ties"
ok "classic degenerate at ties"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --threads 1 -o "$tmp/t1.ply" >/dev/null
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --threads 2 -o "$tmp/t2.ply" >/dev/null
cmp -s "$tmp/t1.ply" "$tmp/t2.ply" || fail "output differs between thread counts"; ok "thread-independent output"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold -o "$tmp/m.off" >/dev/null || fail "mesh --manifold"
"$snapmc" quality "$tmp/m.off" --json > "$tmp/q.json" || fail "quality"
python3 - "$tmp/q.json" <<'PY' || fail "manifold output"
import json, sys
q = json.load(open(sys.argv[1]))["meshes"][0]["quality"]
assert q["non_manifold_edges"] == 0 and q["non_manifold_vertices"] == 0 and q["duplicate_triangles"] == 0, q
PY
ok "mesh --manifold is a manifold"
"$snapmc" quality "$tmp/f.ply" --ref "$tmp/c.stl" --json >/dev/null || fail "quality --ref"
"$snapmc" repair "$tmp/f.ply" -o "$tmp/r.vtp" >/dev/null || fail "repair"
# a one-voxel '+' plate in '-': SnapMC 0.4 collapses it to a pillow-only sheet
python3 - "$tmp/plate.raw" <<'PY'
import sys
d = bytearray(8 * 8 * 8)
for j in range(2, 6):
    for i in range(2, 6):
        d[i + 8 * (j + 8 * 4)] = 3
open(sys.argv[1], "wb").write(bytes(d))
PY
"$snapmc" mesh "$tmp/plate.raw" --dims 8 8 8 --type uint8 --iso 2 --snap 0.4 --manifold --drop-pillows \
  -o "$tmp/p.off" --stats-json "$tmp/p.json" >/dev/null || fail "mesh --drop-pillows"
"$snapmc" quality "$tmp/p.off" --json > "$tmp/pq.json" || fail "quality of --drop-pillows output"
python3 - "$tmp/p.json" "$tmp/pq.json" <<'PY' || fail "--drop-pillows output"
import json, sys
s = json.load(open(sys.argv[1]))
q = json.load(open(sys.argv[2]))["meshes"][0]["quality"]
assert s["pillow_triangles_removed"] > 0, s
assert q["duplicate_triangles"] == 0 and q["non_manifold_edges"] == 0 and q["boundary_edges"] == 0, q
PY
ok "mesh --manifold --drop-pillows has no duplicates"
"$snapmc" info "$fuel" | grep -q "64 x 64 x 64" || fail "info volume"
ok "quality/repair/info"
for fmt in ply off obj stl vtp; do "$snapmc" mesh "$fuel" --iso 80 -o "$tmp/o.$fmt" >/dev/null || fail "write .$fmt"; done
ok "every output format"

# errors: one line, non-zero exit, nothing written
"$snapmc" mesh "$fuel" --iso 80 --snap 0.7 -o "$tmp/bad.ply" 2>"$tmp/err" && fail "snap 0.7 accepted"
[ ! -e "$tmp/bad.ply" ] || fail "output written for bad snap"; [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "one-line error"
"$snapmc" mesh "$tmp/nope.nhdr" --iso 1 -o "$tmp/bad.ply" 2>/dev/null && fail "missing input accepted"
"$snapmc" mesh "$fuel" --iso 80 -o "$tmp/no/such/dir/x.ply" 2>/dev/null && fail "unwritable output accepted"
"$snapmc" mesh "$fuel" --iso 80 -o "$tmp/x.xyz" 2>/dev/null && fail "unknown output format accepted"
head -c 1000 "$data/volumes/fuel_64x64x64_uint8.raw" > "$tmp/fuel_64x64x64_uint8.raw"
"$snapmc" mesh "$tmp/fuel_64x64x64_uint8.raw" --iso 80 -o "$tmp/bad.ply" 2>"$tmp/err" && fail "truncated raw accepted"
grep -q "bytes" "$tmp/err" || fail "truncated raw message names the sizes"
"$snapmc" mesh "$fuel" --iso 1000 -o "$tmp/empty.ply" 2>"$tmp/err" >/dev/null || fail "out-of-range isovalue must exit 0"
grep -q "outside the data range" "$tmp/err" || fail "out-of-range warning"
ok "errors"
echo "all CLI checks passed"
