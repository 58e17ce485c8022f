#!/usr/bin/env bash
# Streamed meshing end to end: `snapmc mesh --slab N` (and over --memory-limit) writes the same
# bytes as the in-memory path, for every input format and encoding the streams read, several slab
# sizes (1, sizes that do not divide the grid, the whole grid), with and without SnapMC and normals,
# every streamable output format; and it fails cleanly (one line, nothing written) where it must.
set -u
snapmc="$(realpath "$1")"; data="$(realpath "$2")"; here="$(dirname "$(realpath "$0")")"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }
python3 "$here/make_volumes.py" "$data" "$tmp/v" || fail "making the test volumes"

# input and isovalue pairs: NRRD raw uint8 (detached), NRRD gzip, NRRD uint16 big-endian, float32
# NRRD, VTK legacy binary, VTI appended raw, raw named by its dims
inputs=("$data/volumes/fuel_64x64x64_uint8.nhdr 80" "$tmp/v/fuel_gzip.nhdr 80" "$tmp/v/fuel16.nhdr 20560"
        "$data/volumes/marschner_lobb_41x41x41_float32.nhdr 0.5" "$tmp/v/wave.vtk 0.3" "$tmp/v/wave.vti 0.3"
        "$tmp/v/wave_23x17x29_float32.raw 0.3" "$data/volumes/silicium_98x34x34_uint8.nhdr 100" "$tmp/v/flat.nhdr 1")
n=0
for pair in "${inputs[@]}"; do
  set -- $pair; in="$1"; iso="$2"
  for opts in "" "--snap 0.3" "--snap 0.3 --normals" "--snap 0.5 --duplicates drop-both"; do
    for fmt in ply stl; do
      # shellcheck disable=SC2086
      "$snapmc" mesh "$in" --iso "$iso" $opts -o "$tmp/ref.$fmt" 2>/dev/null || fail "in memory: $in $opts"
      for slab in 1 3 7 1000; do
        # shellcheck disable=SC2086
        "$snapmc" mesh "$in" --iso "$iso" $opts --slab $slab -o "$tmp/s.$fmt" 2>"$tmp/err" || fail "--slab $slab: $in $opts: $(cat "$tmp/err")"
        cmp -s "$tmp/ref.$fmt" "$tmp/s.$fmt" || fail "--slab $slab differs: $in $opts .$fmt"
        n=$((n + 1))
      done
    done
  done
done
ok "$n streamed outputs byte-identical to in-memory (9 inputs x 4 option sets x ply/stl x slabs 1 3 7 1000)"

fuel="$data/volumes/fuel_64x64x64_uint8.nhdr"
for fmt in "ply --ascii" "stl --ascii" obj off; do
  set -- $fmt
  "$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --normals ${2:-} -o "$tmp/ref.$1" || fail "in memory .$1"
  "$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --normals ${2:-} --slab 5 -o "$tmp/s.$1" || fail "streamed .$1"
  cmp -s "$tmp/ref.$1" "$tmp/s.$1" || fail "streamed .$1 ${2:-} differs"
done
ok "ASCII PLY, ASCII STL, OBJ and OFF streamed byte-identical"

# automatic: a volume over --memory-limit is streamed, same bytes, and --stats says in how many slabs
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --memory-limit 256K --stats -o "$tmp/auto.ply" >"$tmp/out" || fail "--memory-limit"
grep -Eq "^slabs +([2-9]|[1-9][0-9]+)$" "$tmp/out" || fail "--memory-limit 256K did not stream: $(cat "$tmp/out")"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 -o "$tmp/ref.ply" || fail "in memory"
cmp -s "$tmp/ref.ply" "$tmp/auto.ply" || fail "automatic streaming differs"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --memory-limit 1G --stats -o "$tmp/mem.ply" | grep -q "^slabs" && fail "a volume within --memory-limit was streamed"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --slab 4 --stats-json "$tmp/s.json" -o "$tmp/s.ply" >/dev/null || fail "--stats-json streamed"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --stats-json "$tmp/m.json" -o "$tmp/m.ply" >/dev/null || fail "--stats-json in memory"
python3 - "$tmp/s.json" "$tmp/m.json" <<'PY' || fail "streamed counts differ from in-memory counts"
import json, sys
s, m = (json.load(open(p)) for p in sys.argv[1:])
for k in ("triangles", "vertices", "snapped_vertices", "boundary_triangles", "duplicate_pairs", "skipped_nonfinite_cells"):
    assert s[k] == m[k], (k, s[k], m[k])
assert s["slabs"] == 16, s["slabs"]
PY
ok "--memory-limit streams automatically; counts equal the in-memory ones"

# errors: one line, nothing written, an existing output untouched
echo "keep me" > "$tmp/keep.ply"
check_error() {  # expected-message args...
  local want="$1"; shift
  "$snapmc" "$@" -o "$tmp/keep.ply" >/dev/null 2>"$tmp/err" && fail "accepted: $*"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] && grep -q "^snapmc: error: .*$want" "$tmp/err" || fail "$*: expected one line with '$want', got: $(cat "$tmp/err")"
  [ "$(cat "$tmp/keep.ply")" = "keep me" ] || fail "$*: the existing output changed"
  [ -z "$(find "$tmp" -maxdepth 1 -name 'keep.ply?*')" ] || fail "$*: a temporary was left"
}
check_error "--manifold needs the whole surface" mesh "$fuel" --iso 80 --snap 0.3 --slab 4 --manifold
check_error "raise --memory-limit" mesh "$fuel" --iso 80 --snap 0.3 --memory-limit 256K --improve
check_error "--keep-components needs" mesh "$fuel" --iso 80 --snap 0.3 --slab 4 --keep-components
check_error "expected a size" mesh "$fuel" --iso 80 --memory-limit 12Q
check_error "--slab must be" mesh "$fuel" --iso 80 --slab -2
head -c 100000 "$data/volumes/fuel_64x64x64_uint8.raw" > "$tmp/v/short.raw"
sed 's/fuel_64x64x64_uint8.raw/short.raw/' "$fuel" > "$tmp/v/short.nhdr"
check_error "short.nhdr.*truncated" mesh "$tmp/v/short.nhdr" --iso 80 --slab 4
head -c 3000 "$tmp/v/fuel.raw.gz" > "$tmp/v/cut.raw.gz"
sed 's/fuel.raw.gz/cut.raw.gz/' "$tmp/v/fuel_gzip.nhdr" > "$tmp/v/cut.nhdr"
check_error "cut.raw.gz" mesh "$tmp/v/cut.nhdr" --iso 80 --slab 4
"$snapmc" mesh "$fuel" --iso 80 --slab 4 -o "$tmp/x.vtp" 2>"$tmp/err" && fail ".vtp streamed"
grep -q "VTP cannot be written in pieces" "$tmp/err" || fail ".vtp message: $(cat "$tmp/err")"
[ ! -e "$tmp/x.vtp" ] || fail ".vtp written"
ok "streamed errors: one line, nothing written, existing output untouched"
