#!/usr/bin/env bash
# snapmc CLI end to end: each check prints its name and fails the test on the first error.
set -u
snapmc="$(realpath "$1")"; data="$(realpath "$2")"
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
# command-line errors: one "snapmc: error:" line naming the flag, non-zero exit, nothing written
for args in "table gen --cell tet --threads -1 -o $tmp/x.xit" "table gen --cell-file $tmp/nope.txt -o $tmp/x.xit" \
            "table gen --cell cube --labels foo -o $tmp/x.xit" "table gen --cell cube" "mesh $tmp/nope.nhdr --iso 1 -o $tmp/x.ply" \
            "mesh $data/volumes/fuel_64x64x64_uint8.nhdr --iso abc -o $tmp/x.ply" "quality $tmp/nope.ply" "info $tmp/nope" \
            "repair $tmp/nope.ply -o $tmp/x.ply"; do
  # shellcheck disable=SC2086
  "$snapmc" $args >/dev/null 2>"$tmp/err" && fail "accepted: $args"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] && grep -q "^snapmc: error: " "$tmp/err" || fail "$args: one-line error ($(cat "$tmp/err"))"
  [ ! -e "$tmp/x.xit" ] && [ ! -e "$tmp/x.ply" ] || fail "$args: output written"
done
grep -q "^snapmc: error: .*nope.ply" "$tmp/err" || fail "error names the file"
ok "command-line errors"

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
"$snapmc" mesh "$tmp/plate.raw" --dims 8 8 8 --type uint8 --iso 2 --snap 0.4 --manifold \
  -o "$tmp/p.off" --stats-json "$tmp/p.json" >/dev/null || fail "mesh --manifold (pillows dropped by default)"
"$snapmc" quality "$tmp/p.off" --json > "$tmp/pq.json" || fail "quality of --manifold output"
python3 - "$tmp/p.json" "$tmp/pq.json" <<'PY' || fail "--manifold output has pillows"
import json, sys
s = json.load(open(sys.argv[1]))
q = json.load(open(sys.argv[2]))["meshes"][0]["quality"]
assert s["pillow_triangles_removed"] > 0, s
assert q["duplicate_triangles"] == 0 and q["non_manifold_edges"] == 0 and q["boundary_edges"] == 0, q
PY
ok "mesh --manifold drops pillows by default: no duplicates"
"$snapmc" mesh "$tmp/plate.raw" --dims 8 8 8 --type uint8 --iso 2 --snap 0.4 --manifold --keep-pillows \
  -o "$tmp/pk.off" --stats-json "$tmp/pk.json" >/dev/null || fail "mesh --manifold --keep-pillows"
"$snapmc" mesh "$tmp/plate.raw" --dims 8 8 8 --type uint8 --iso 2 --snap 0.4 \
  -o "$tmp/pn.off" --stats-json "$tmp/pn.json" >/dev/null || fail "mesh without --manifold"
"$snapmc" repair "$tmp/pn.off" -o "$tmp/pr.off" > "$tmp/pr.txt" || fail "repair (pillows dropped by default)"
"$snapmc" repair "$tmp/pn.off" -o "$tmp/prk.off" --keep-pillows > "$tmp/prk.txt" || fail "repair --keep-pillows"
python3 - "$tmp/pk.json" "$tmp/pn.json" "$tmp/pr.txt" "$tmp/prk.txt" <<'PY' || fail "--keep-pillows"
import json, sys
k, n = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert "pillow_triangles_removed" not in k and k["triangles"] == n["triangles"] > 0, (k, n)
assert "pillows:" in open(sys.argv[3]).read() and "pillows:" not in open(sys.argv[4]).read()
PY
ok "--keep-pillows keeps the triangles (mesh and repair)"
"$snapmc" info "$fuel" | grep -q "64 x 64 x 64" || fail "info volume"
ok "quality/repair/info"
# NaN coordinates: counted, their triangles left out of the shape figures, never "min inf max -inf"
printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\nnan 0 0\n3 0 1 2\n3 1 3 2\n' \
  > "$tmp/nan.ply"
"$snapmc" quality "$tmp/nan.ply" > "$tmp/nq.txt" || fail "quality of a mesh with NaN points"
grep -q "NON-FINITE POINTS 1 .*their 1 triangles are left out" "$tmp/nq.txt" || fail "quality names the NaN points"
grep -q "angles      min 45.000 deg   max 90.000 deg" "$tmp/nq.txt" || fail "quality angles of the finite triangle"
grep -v NON-FINITE "$tmp/nq.txt" | grep -q inf && fail "quality prints inf"
"$snapmc" quality "$tmp/nan.ply" --json | python3 -c '
import json, sys
q = json.load(sys.stdin)["meshes"][0]["quality"]
assert q["nonfinite_points"] == 1 and q["nonfinite_triangles"] == 1 and q["measured_triangles"] == 1, q
assert q["min_angle_deg"] == 45 and q["max_angle_deg"] == 90, q' || fail "quality --json nonfinite_points"
"$snapmc" quality "$tmp/f.ply" --ref "$tmp/nan.ply" >/dev/null 2>"$tmp/err" && fail "--ref with NaN points accepted"
grep -q "^snapmc: error: .*nan.ply: 1 point with NaN or infinite coordinates" "$tmp/err" || fail "--ref NaN message"
ok "quality of a mesh with NaN points"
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

# a non-finite isovalue is an argument error, reported alone (no "mesh is empty" warning first)
for v in inf -inf nan; do
  "$snapmc" mesh "$fuel" --iso "$v" -o "$tmp/bad.ply" 2>"$tmp/err" >/dev/null && fail "--iso $v accepted"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "--iso $v: one line ($(cat "$tmp/err"))"
  grep -q "^snapmc: error: --iso must be a finite number" "$tmp/err" || fail "--iso $v message ($(cat "$tmp/err"))"
  [ ! -e "$tmp/bad.ply" ] || fail "--iso $v: output written"
done
ok "non-finite --iso"

# every argument is checked before any input is read: on a truncated volume the argument error wins
bad_arg() {  # $1 = expected message part; the rest = mesh arguments after the input
  local want="$1"; shift
  "$snapmc" mesh "$tmp/fuel_64x64x64_uint8.raw" "$@" -o "$tmp/bad.ply" 2>"$tmp/err" >/dev/null && fail "accepted: $*"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$*: one line ($(cat "$tmp/err"))"
  grep -q "^snapmc: error: .*$want" "$tmp/err" || fail "$*: argument error expected before reading ($(cat "$tmp/err"))"
  [ ! -e "$tmp/bad.ply" ] || fail "$*: output written"
}
bad_arg "--snap must be in \[0, 0.5\], got 0.7" --iso 80 --snap 0.7
bad_arg "--snap must be in" --iso 80 --snap -0.1
bad_arg "cannot be combined with --classic" --iso 80 --snap 0.3 --classic
bad_arg "--target-angle requires --improve" --iso 80 --snap 0.3 --target-angle 25
bad_arg "--separate must be a distance" --iso 80 --manifold --separate -1
bad_arg "--separate applies with --manifold only" --iso 80 --separate 0.1
bad_arg "--keep-pillows applies with --manifold only" --iso 80 --keep-pillows
bad_arg "contradict each other" --iso 80 --manifold --keep-pillows --drop-pillows
bad_arg "--type: unknown scalar type 'uint7'" --iso 80 --type uint7
bad_arg "--dims must be positive" --iso 80 --dims 0 64 64
bad_arg "--spacing must be positive" --iso 80 --spacing 1 0 1
"$snapmc" table gen --cell cube --labels binary -o "$tmp/bin.xit" >/dev/null || fail "binary cube table"
bad_arg "bin.xit: --snap needs a ternary" --iso 80 --snap 0.3 --table "$tmp/bin.xit"
"$snapmc" mesh "$fuel" --iso 80 --dims 64 64 64 -o "$tmp/bad.ply" 2>"$tmp/err" && fail "--dims on NRRD accepted"
grep -q "apply to .raw input only" "$tmp/err" || fail "--dims on NRRD message"
"$snapmc" mesh "$data/formats_xml/vtu_ascii.vtu" --iso 1 --normals -o "$tmp/bad.ply" 2>"$tmp/err" && fail "--normals on vtu"
grep -q "apply to regular volumes only" "$tmp/err" || fail "--normals on vtu message"
ok "arguments checked before any input is read"

# --field naming no field of the input is an error listing what the file has
"$snapmc" mesh "$fuel" --iso 80 --field density -o "$tmp/bad.ply" 2>"$tmp/err" && fail "--field on NRRD accepted"
grep -q "^snapmc: error: .*fuel_64x64x64_uint8.nhdr: no field named 'density': a NRRD volume has one scalar field, unnamed" \
  "$tmp/err" || fail "--field on NRRD message ($(cat "$tmp/err"))"; [ ! -e "$tmp/bad.ply" ] || fail "written for bad --field"
"$snapmc" mesh "$tmp/plate.raw" --dims 8 8 8 --type uint8 --iso 2 --field density -o "$tmp/bad.ply" 2>"$tmp/err" \
  && fail "--field on raw accepted"
grep -q "plate.raw: no field named 'density': a raw volume has one unnamed scalar field" "$tmp/err" || fail "--field on raw message"
"$snapmc" mesh "$data/formats_xml/vti_ascii.vti" --iso 1 --field nope -o "$tmp/bad.ply" 2>"$tmp/err" && fail "--field on vti accepted"
grep -q "vti_ascii.vti: .*no DataArray named 'nope' (arrays: 'density'" "$tmp/err" || fail "--field on vti message"
"$snapmc" mesh "$data/formats_xml/vtu_ascii.vtu" --iso 1 --field nope -o "$tmp/bad.ply" 2>"$tmp/err" && fail "--field on vtu accepted"
grep -q "vtu_ascii.vtu: --field: no point field named 'nope' (point fields: 'f', 'vec')" "$tmp/err" || fail "--field on vtu message"
[ "$(wc -l < "$tmp/err")" -eq 1 ] && [ ! -e "$tmp/bad.ply" ] || fail "--field error: one line, nothing written"
ok "--field that the input lacks"

# outputs: every output checked against every input and the others before anything is read or
# written; all outputs of a run committed together or not at all
cp "$fuel" "$data/volumes/fuel_64x64x64_uint8.raw" "$tmp/"
in="$tmp/fuel_64x64x64_uint8.nhdr"
cp "$in" "$tmp/in.before"
echo old > "$tmp/keep.ply"; echo old > "$tmp/keep.json"
one_error() {  # $1 = what; the command failed with one "snapmc: error:" line naming $2
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$1: one-line error ($(cat "$tmp/err"))"
  grep -q "^snapmc: error: .*$2" "$tmp/err" || fail "$1: error names $2 ($(cat "$tmp/err"))"
}
unchanged() {  # $1 = what
  cmp -s "$in" "$tmp/in.before" || fail "$1: input changed"
  [ "$(cat "$tmp/keep.ply")" = old ] && [ "$(cat "$tmp/keep.json")" = old ] || fail "$1: an existing output changed"
  ls -A "$tmp" | grep -q '^\.snapmc-' && fail "$1: temporary left behind"
  return 0
}
(cd "$tmp" && "$snapmc" mesh fuel_64x64x64_uint8.nhdr --iso 80 -o keep.ply --stats-json ./fuel_64x64x64_uint8.nhdr) \
  2>"$tmp/err" >/dev/null && fail "--stats-json = input accepted"
one_error "--stats-json = input" "would overwrite the input"; unchanged "--stats-json = input"
"$snapmc" mesh "$in" --iso 80 -o "$tmp/keep.ply" --stats-json "$tmp/./keep.ply" 2>"$tmp/err" >/dev/null \
  && fail "--stats-json = -o accepted"
one_error "--stats-json = -o" "name the same file"; unchanged "--stats-json = -o"
"$snapmc" mesh "$in" --iso 80 -o "$tmp/keep.ply" --stats-json "$tmp/no/such/dir/s.json" 2>"$tmp/err" >/dev/null \
  && fail "--stats-json in a missing directory accepted"
one_error "--stats-json in a missing directory" "does not exist"; unchanged "--stats-json in a missing directory"
ln -s "$in" "$tmp/link.ply"
"$snapmc" mesh "$in" --iso 80 -o "$tmp/link.ply" 2>"$tmp/err" >/dev/null && fail "-o = symlink to the input accepted"
one_error "-o = symlink to the input" "would overwrite the input"; unchanged "-o = symlink to the input"
"$snapmc" mesh "$in" --iso 80 -o "$tmp/keep.ply" --stats-json "$tmp/fuel_64x64x64_uint8.raw" 2>"$tmp/err" >/dev/null \
  && fail "--stats-json = the NRRD data file accepted"
one_error "--stats-json = the NRRD data file" "data file"; cmp -s "$tmp/fuel_64x64x64_uint8.raw" "$data/volumes/fuel_64x64x64_uint8.raw" \
  || fail "NRRD data file changed"; unchanged "--stats-json = the NRRD data file"
"$snapmc" mesh "$in" --iso 80 -o "$tmp" 2>"$tmp/err" >/dev/null && fail "-o = a directory accepted"
"$snapmc" mesh "$in" --iso 80 -o "$tmp/$(printf 'x%.0s' $(seq 300)).ply" 2>"$tmp/err" >/dev/null && fail "over-long name accepted"
one_error "over-long -o name" "file name longer"
# a write that fails after validation (file size limit): the other output is not committed either
python3 - "$tmp/blob_8x8x8_uint8.raw" <<'PY'
import sys
d = bytearray(8 * 8 * 8); d[3 + 8 * (3 + 8 * 3)] = 10
open(sys.argv[1], "wb").write(bytes(d))
PY
(trap '' XFSZ; ulimit -f 2; "$snapmc" mesh "$tmp/blob_8x8x8_uint8.raw" --iso 5 -o "$tmp/keep.ply" --stats-json "$tmp/keep.json") \
  2>"$tmp/err" >/dev/null && fail "failed --stats-json write accepted"
one_error "failed --stats-json write" "keep.json: write failed"; unchanged "failed --stats-json write"
"$snapmc" mesh "$tmp/blob_8x8x8_uint8.raw" --iso 5 -o "$tmp/b.ply" --stats-json "$tmp/b.json" >/dev/null \
  && [ -s "$tmp/b.ply" ] && [ -s "$tmp/b.json" ] || fail "both outputs written"
"$snapmc" repair "$tmp/b.ply" -o "$tmp/./b.ply" 2>"$tmp/err" >/dev/null && fail "repair -o = input accepted"
one_error "repair -o = input" "would overwrite the input"
ln "$tmp/b.ply" "$tmp/hard.ply"
"$snapmc" repair "$tmp/b.ply" -o "$tmp/hard.ply" 2>"$tmp/err" >/dev/null && fail "repair -o = hard link to input accepted"
one_error "repair -o = hard link" "would overwrite the input"
"$snapmc" quality "$tmp/b.ply" --svg "$tmp/b.ply" 2>"$tmp/err" >/dev/null && fail "quality --svg = input accepted"
one_error "quality --svg = input" "would overwrite the input"
"$snapmc" quality "$tmp/b.ply" --svg "$tmp/no/dir/h.svg" 2>"$tmp/err" >/dev/null && fail "quality --svg in a missing directory accepted"
one_error "quality --svg in a missing directory" "does not exist"
cp "$data/cells/pentagonal_prism.txt" "$tmp/cell.txt"
"$snapmc" table gen --cell-file "$tmp/cell.txt" -o "$tmp/cell.txt" 2>"$tmp/err" >/dev/null && fail "table gen -o = --cell-file accepted"
one_error "table gen -o = --cell-file" "would overwrite the --cell-file"
"$snapmc" table gen --cell cube -o "$tmp/no/dir/c.xit" 2>"$tmp/err" >/dev/null && fail "table gen in a missing directory accepted"
one_error "table gen in a missing directory" "does not exist"
ok "outputs checked before the run, committed together"

# the quality pass: mesh --improve, and improve on a surface file + its volume
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold --improve --stats-json "$tmp/i.json" -o "$tmp/i.ply" >/dev/null 2>"$tmp/err" \
  || fail "mesh --improve ($(cat "$tmp/err"))"
python3 - "$tmp/i.json" <<'PY' || fail "mesh --improve stats"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["improve_min_angle_before_deg"] < 20 <= j["improve_min_angle_after_deg"], j
assert j["improve_below20_after"] == 0 and j["improve_remaining_below_target"] == 0, j
assert j["degenerate_triangles"] == 0 and j["non_manifold_edges"] == 0 and j["min_angle_deg"] >= 20, j
assert j["improve_relocations"] > 0 and j["improve_s"] >= 0, j
PY
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold -o "$tmp/m.ply" >/dev/null || fail "mesh --manifold"
"$snapmc" improve "$tmp/m.ply" --volume "$fuel" --iso 80 --threads 1 -o "$tmp/i1.ply" >/dev/null || fail "improve 1 thread"
"$snapmc" improve "$tmp/m.ply" --volume "$fuel" --iso 80 --threads 2 --stats -o "$tmp/i2.ply" > "$tmp/out" || fail "improve 2 threads"
cmp -s "$tmp/i1.ply" "$tmp/i2.ply" || fail "improve output depends on the thread count"
cmp -s "$tmp/i1.ply" "$tmp/i.ply" || fail "improve on the file differs from mesh --improve"
grep -qE "^improve_below20_after +0$" "$tmp/out" || fail "improve --stats"
"$snapmc" quality "$tmp/i1.ply" | grep -q "degenerate triangles 0 " || fail "improve: degenerate triangles"
"$snapmc" improve "$tmp/m.ply" --volume "$tmp/nope.nhdr" --iso 80 -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null && fail "improve without its volume"
one_error "improve --volume missing" "nope.nhdr"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold --separate 0.01 --improve -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null \
  && fail "--improve after --separate accepted"
one_error "--improve with --separate" "--separate"
ok "mesh --improve / improve: 20 degrees, deterministic, same result either way"

# improve --reference: the fidelity guard on files, exactly as mesh --keep-components --improve
# runs it (the unsnapped surface, one grid unit: 0.05 here)
ml="$data/volumes/marschner_lobb_41x41x41_float32.nhdr"
"$snapmc" mesh "$ml" --iso 0.5 --snap 0 -o "$tmp/u.ply" >/dev/null || fail "unsnapped"
"$snapmc" mesh "$ml" --iso 0.5 --snap 0.3 --manifold --keep-components -o "$tmp/k.ply" >/dev/null || fail "keep"
"$snapmc" mesh "$ml" --iso 0.5 --snap 0.3 --manifold --keep-components --improve --stats-json "$tmp/ki.json" \
  -o "$tmp/ki.ply" >/dev/null 2>&1 || fail "keep --improve"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference "$tmp/u.ply" --reference-distance 0.05 \
  -o "$tmp/kr.ply" >/dev/null 2>&1 || fail "improve --reference"
cmp -s "$tmp/ki.ply" "$tmp/kr.ply" || fail "improve --reference differs from mesh --keep-components --improve"
python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['improve_reference_refusals'] > 0" "$tmp/ki.json" \
  || fail "the guard refused nothing on Marschner-Lobb (the comparison above would prove little)"
rm -f "$tmp/x.ply"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference-distance 0.05 -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null \
  && fail "--reference-distance without --reference accepted"
one_error "--reference-distance alone" "needs --reference"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference "$tmp/u.ply" -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null \
  && fail "--reference without a distance accepted"
one_error "--reference without --reference-distance" "--reference needs --reference-distance"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference "$tmp/u.ply" --reference-distance -1 -o "$tmp/x.ply" \
  2>"$tmp/err" >/dev/null && fail "--reference-distance -1 accepted"
one_error "--reference-distance -1" "--reference-distance must be a finite distance > 0"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference-distance 0 -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null \
  && fail "--reference-distance 0 without --reference accepted"
one_error "--reference-distance 0 alone" "needs --reference"
"$snapmc" improve "$tmp/k.ply" --volume "$ml" --iso 0.5 --reference "$tmp/nope.ply" --reference-distance 1 -o "$tmp/x.ply" \
  2>"$tmp/err" >/dev/null && fail "missing --reference accepted"
one_error "improve --reference missing" "nope.ply"
[ -e "$tmp/x.ply" ] && fail "an output written for a bad command"
ok "improve --reference: the guard of mesh --keep-components --improve, on files"
# --keep-components: a one-voxel '+' blob whose crossings all lie within γ of it vanishes under
# SnapMC; with --keep-components it stays (one protected component), and --distances reports it
python3 - "$tmp/blob.raw" <<'PY'
import sys
d = bytearray(8 * 8 * 8)
d[3 + 8 * (3 + 8 * 3)] = 3
open(sys.argv[1], "wb").write(bytes(d))
PY
"$snapmc" mesh "$tmp/blob.raw" --dims 8 8 8 --type uint8 --iso 2.5 --snap 0.3 -o "$tmp/b0.ply" --stats-json "$tmp/b0.json" \
  2>/dev/null >/dev/null || fail "mesh blob"
"$snapmc" mesh "$tmp/blob.raw" --dims 8 8 8 --type uint8 --iso 2.5 --snap 0.3 --keep-components --distances \
  -o "$tmp/b1.ply" --stats-json "$tmp/b1.json" >/dev/null || fail "mesh blob --keep-components"
python3 - "$tmp/b0.json" "$tmp/b1.json" <<'PY' || fail "--keep-components keeps the blob"
import json, sys
b0, b1 = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert b0["triangles"] == 0, b0
assert b1["triangles"] == 8 and b1["protected_components"] == 1 and b1["protected_vertices"] == 1, b1
assert b1["degenerate_triangles"] == 0 and b1["hausdorff_from_unsnapped"] <= 0.3 + 1e-9, b1
PY
# on Marschner-Lobb at 100 (thin sheets and slivers, many values equal to the isovalue): SnapMC
# --manifold drops pieces 2 grid units away; with --keep-components the unsnapped surface stays
# within one grid unit, no collapsed sheet is left for pillow removal, and the result is a clean
# manifold
ml="$data/volumes/marschner_lobb_41x41x41_uint8.nhdr"
"$snapmc" mesh "$ml" --iso 100 --snap 0.3 --manifold --distances -o "$tmp/ml0.ply" --stats-json "$tmp/ml0.json" \
  >/dev/null 2>&1 || fail "mesh marschner_lobb"
"$snapmc" mesh "$ml" --iso 100 --snap 0.3 --manifold --keep-components --distances -o "$tmp/ml1.ply" \
  --stats-json "$tmp/ml1.json" >/dev/null 2>&1 || fail "mesh marschner_lobb --keep-components"
python3 - "$tmp/ml0.json" "$tmp/ml1.json" <<'PY' || fail "--keep-components keeps marschner_lobb within a grid unit"
import json, sys
m0, m1 = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert m0["hausdorff_from_unsnapped"] > 1.5 and m0["pillow_triangles_removed"] > 0, m0
assert m1["hausdorff_from_unsnapped"] <= 1.0 and m1["pillow_triangles_removed"] == 0, m1
q = m1["quality"]
assert m1["degenerate_triangles"] == 0 and m1["duplicate_triangles"] == 0 and m1["non_manifold_edges"] == 0, m1
assert q["non_manifold_vertices"] == 0 and m1["min_angle_deg"] >= 12.7, q
assert "reconnected_components" in m1 and "lifted_vertices" in m1, m1
PY
bad_arg "--keep-components applies with --snap only" --iso 80 --keep-components
bad_arg "--distances is a figure of --stats" --iso 80 --distances
ok "--keep-components keeps a component snapping would remove; --distances"
# the quality pass on a tetrahedral mesh (a Kuhn split of a 7^3 lattice, field = distance to a point)
python3 - "$tmp/tets.vtk" <<'PY'
import sys, math
n = 7
pts = [(i, j, k) for k in range(n) for j in range(n) for i in range(n)]
idx = lambda i, j, k: i + n * (j + n * k)
kuhn = [(0, 1, 3, 7), (0, 1, 5, 7), (0, 2, 3, 7), (0, 2, 6, 7), (0, 4, 5, 7), (0, 4, 6, 7)]
tets = []
for k in range(n - 1):
    for j in range(n - 1):
        for i in range(n - 1):
            c = [idx(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2)) for q in range(8)]
            tets += [[c[a] for a in t] for t in kuhn]
f = [math.dist(p, (2.9, 3.1, 3.05)) for p in pts]
with open(sys.argv[1], "w") as o:
    o.write("# vtk DataFile Version 3.0\ntets\nASCII\nDATASET UNSTRUCTURED_GRID\n")
    o.write("POINTS %d double\n" % len(pts) + "".join("%d %d %d\n" % p for p in pts))
    o.write("CELLS %d %d\n" % (len(tets), 5 * len(tets)) + "".join("4 %d %d %d %d\n" % tuple(t) for t in tets))
    o.write("CELL_TYPES %d\n" % len(tets) + "10\n" * len(tets))
    o.write("POINT_DATA %d\nSCALARS r double 1\nLOOKUP_TABLE default\n" % len(pts) + "".join("%.17g\n" % v for v in f))
PY
"$snapmc" mesh "$tmp/tets.vtk" --iso 2.2 --snap 0.3 --manifold -o "$tmp/t0.ply" >/dev/null || fail "mesh tets"
"$snapmc" mesh "$tmp/tets.vtk" --iso 2.2 --snap 0.3 --manifold --improve --stats-json "$tmp/t1.json" -o "$tmp/t1.ply" \
  >/dev/null 2>&1 || fail "mesh tets --improve"
"$snapmc" improve "$tmp/t0.ply" --mesh "$tmp/tets.vtk" --iso 2.2 -o "$tmp/t2.ply" >/dev/null 2>&1 || fail "improve --mesh"
cmp -s "$tmp/t1.ply" "$tmp/t2.ply" || fail "improve --mesh differs from mesh --improve"
python3 - "$tmp/t1.json" <<'PY' || fail "improve on tets"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["improve_min_angle_after_deg"] >= j["improve_min_angle_before_deg"], j
assert j["degenerate_triangles"] == 0 and j["non_manifold_edges"] == 0, j
PY
"$snapmc" improve "$tmp/t0.ply" --iso 2.2 -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null && fail "improve without a field source"
one_error "improve without --volume/--mesh" "--volume VOL or --mesh GRID"
ok "improve on tetrahedral input (mesh --improve and improve --mesh agree)"
"$snapmc" improve "$tmp/m.ply" --volume "$tmp/fuel_64x64x64_uint8.raw" --iso 80 -o "$tmp/x.ply" 2>"$tmp/err" >/dev/null \
  && fail "improve --volume on a headerless raw file accepted"
one_error "improve --volume .raw" "needs a volume with a header"
ok "improve: combinations it cannot honour are errors"
# --improve --normals: the vertices it moved get the interpolant's gradient, unit, toward '-' like
# the mesher's; the others keep theirs
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold --normals --ascii -o "$tmp/n0.ply" >/dev/null || fail "--normals"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --manifold --improve --normals --ascii -o "$tmp/n1.ply" >/dev/null \
  || fail "--improve --normals"
python3 - "$tmp/n0.ply" "$tmp/n1.ply" <<'PY' || fail "--improve --normals: the normals"
import sys
def load(fn):
    lines = open(fn).read().split("\n")
    nv = int([l for l in lines if l.startswith("element vertex")][0].split()[2])
    i = lines.index("end_header") + 1
    return [tuple(map(float, l.split())) for l in lines[i:i + nv]]
before = {p[:3]: p[3:] for p in load(sys.argv[1])}
kept = moved = 0
for p in load(sys.argv[2]):
    n = p[3:]
    assert abs(sum(x * x for x in n) - 1) < 1e-5, p
    if p[:3] in before:
        kept += 1
        assert n == before[p[:3]], p
    else:  # toward '-': the nearest old vertex's normal points the same way
        moved += 1
        q = min(before, key=lambda o: sum((a - b) ** 2 for a, b in zip(o, p[:3])))
        assert sum(a * b for a, b in zip(n, before[q])) > 0.5, (p, q, before[q])
assert kept > 0 and moved > 0, (kept, moved)
PY
ok "--improve --normals: moved vertices take the gradient, the others keep theirs"
# partitioned .pvtu on one process: the pieces merged (no MPI needed); info, mesh --improve and improve --mesh
parts="$data/partitioned"
"$snapmc" info "$parts/mixed.pvtu" | grep -q "partitioned: 4 pieces, ghost level 1" || fail "info .pvtu"
"$snapmc" info "$parts/mixed.pvtu" | grep -q "cells:      747" || fail "info .pvtu: the merged cells"
"$snapmc" mesh "$parts/tets.pvtu" --iso 0.3 --snap 0.3 --manifold --improve -o "$tmp/pv1.ply" >/dev/null 2>&1 || fail "mesh .pvtu --improve"
"$snapmc" mesh "$parts/tets.pvtu" --iso 0.3 --snap 0.3 --manifold -o "$tmp/pv0.ply" >/dev/null 2>&1 || fail "mesh .pvtu"
"$snapmc" improve "$tmp/pv0.ply" --mesh "$parts/tets.pvtu" --iso 0.3 -o "$tmp/pv2.ply" >/dev/null 2>&1 || fail "improve --mesh .pvtu"
cmp -s "$tmp/pv1.ply" "$tmp/pv2.ply" || fail "improve --mesh .pvtu differs from mesh --improve"
"$snapmc" mesh "$parts/tets.pvtu" --iso 0.3 --slab 4 -o "$tmp/x.ply" >/dev/null 2>"$tmp/err" && fail "--slab on .pvtu accepted"
one_error "--slab on .pvtu" "--slab applies to regular volumes only"
ok "partitioned .pvtu on one process: info, mesh, improve"
echo "all CLI checks passed"
