#!/usr/bin/env bash
# MPI meshing end to end: `mpirun -n P snapmc mesh` writes the one-process output byte for byte
# for P = 1, 2, 3, 4, 7 (more processes than cores, and than some grids have cell planes per
# process), with and without SnapMC and normals, uint8/uint16/float32 inputs, PLY and STL; .pvtp
# pieces; and an error on any rank stops all ranks with one message and no output.
# Exit 77 (CTest: skipped) when the build has no MPI or mpirun is missing.
set -u
snapmc="$(realpath "$1")"; data="$(realpath "$2")"; have_mpi="${3:-OFF}"; here="$(dirname "$(realpath "$0")")"
# shellcheck source=mpi_common.sh
. "$(dirname "$(realpath "$0")")/mpi_common.sh"
python3 "$here/make_volumes.py" "$data" "$tmp/v" || fail "making the test volumes"

inputs=("$data/volumes/fuel_64x64x64_uint8.nhdr 80" "$tmp/v/fuel16.nhdr 20560" "$tmp/v/fuel_gzip.nhdr 80"
        "$data/volumes/marschner_lobb_41x41x41_float32.nhdr 0.5" "$tmp/v/wave.vti 0.3" "$tmp/v/flat.nhdr 1")
n=0
for pair in "${inputs[@]}"; do
  set -- $pair; in="$1"; iso="$2"
  for opts in "" "--snap 0.3" "--snap 0.3 --normals"; do
    fmts="ply"; [ "$opts" = "--snap 0.3" ] && fmts="ply stl"  # STL once: its bytes come from the same positions
    for fmt in $fmts; do
      # shellcheck disable=SC2086
      "$snapmc" mesh "$in" --iso "$iso" $opts -o "$tmp/ref.$fmt" 2>/dev/null || fail "one process: $in $opts"
      for p in 1 2 3 4 7; do
        # every process streams its share in sub-slabs of 3 cell planes when --snap is given
        sub=""; [ -n "$opts" ] && sub="--slab 3"
        # shellcheck disable=SC2086
        run "$p" mesh "$in" --iso "$iso" $opts $sub -o "$tmp/p.$fmt" >/dev/null 2>"$tmp/err" || fail "-n $p: $in $opts $sub: $(cat "$tmp/err")"
        cmp -s "$tmp/ref.$fmt" "$tmp/p.$fmt" || fail "-n $p differs: $in $opts .$fmt"
        n=$((n + 1))
      done
    done
  done
done
[ -z "$(find "$tmp" -name '*.ply.*-*' -o -name '*.stl.*-*')" ] || fail "spill files left: $(find "$tmp" -name '*-*-*')"
ok "$n MPI outputs byte-identical to one process (6 inputs x 3 option sets x ply, +stl, x P = 1 2 3 4 7, sub-slabs of 3 planes)"

fuel="$data/volumes/fuel_64x64x64_uint8.nhdr"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --normals --ascii -o "$tmp/ref.ply" || fail "ascii one process"
run 3 mesh "$fuel" --iso 80 --snap 0.3 --normals --ascii -o "$tmp/p.ply" >/dev/null || fail "ascii -n 3"
cmp -s "$tmp/ref.ply" "$tmp/p.ply" || fail "ASCII PLY under -n 3 differs"
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --normals -o "$tmp/ref.obj" || fail "obj one process"
run 4 mesh "$fuel" --iso 80 --snap 0.3 --normals -o "$tmp/p.obj" >/dev/null || fail "obj -n 4"
cmp -s "$tmp/ref.obj" "$tmp/p.obj" || fail "OBJ with normals under -n 4 differs"
ok "ASCII PLY and OBJ with normals byte-identical"

# more processes than cell planes (7 processes, 2 cell planes: 5 processes mesh nothing), and OFF
python3 - "$tmp/v" <<'PY'
import os, struct, sys
vals = [((i * 7 + j * 3 + k * 5) % 4) * 1.0 for k in range(3) for j in range(5) for i in range(5)]
open(os.path.join(sys.argv[1], "tiny.raw"), "wb").write(struct.pack("<%df" % len(vals), *vals))
open(os.path.join(sys.argv[1], "tiny.nhdr"), "w").write(
    "NRRD0004\ntype: float\ndimension: 3\nsizes: 5 5 3\nendian: little\nencoding: raw\ndata file: tiny.raw\n")
PY
for opts in "" "--snap 0.3 --normals"; do
  # shellcheck disable=SC2086
  "$snapmc" mesh "$tmp/v/tiny.nhdr" --iso 1.5 $opts -o "$tmp/ref.off" || fail "tiny one process"
  # shellcheck disable=SC2086
  run 7 mesh "$tmp/v/tiny.nhdr" --iso 1.5 $opts -o "$tmp/p.off" >/dev/null 2>"$tmp/err" || fail "tiny -n 7: $(cat "$tmp/err")"
  cmp -s "$tmp/ref.off" "$tmp/p.off" || fail "tiny grid under -n 7 (empty ranks) differs: $opts"
done
ok "7 processes on 2 cell planes (empty ranks), OFF, byte-identical"

# the counts of --stats-json reduced over ranks equal the one-process counts
"$snapmc" mesh "$fuel" --iso 80 --snap 0.3 --stats-json "$tmp/one.json" -o "$tmp/one.ply" >/dev/null || fail "stats one"
run 3 mesh "$fuel" --iso 80 --snap 0.3 --stats-json "$tmp/three.json" -o "$tmp/three.ply" >/dev/null || fail "stats -n 3"
python3 - "$tmp/one.json" "$tmp/three.json" <<'PY' || fail "reduced counts differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for k in ("triangles", "vertices", "snapped_vertices", "boundary_triangles", "duplicate_pairs"):
    assert a[k] == b[k], (k, a[k], b[k])
assert b["processes"] == 3
PY
ok "--stats-json counts reduced over ranks"

# .pvtp: one .vtp piece per rank that has a vertex, and the index; the pieces hold every triangle
ml="$tmp/v/wave.vti"  # its surface crosses every slab (Marschner-Lobb's lies in the middle third)
"$snapmc" mesh "$ml" --iso 0.3 --snap 0.3 --stats-json "$tmp/ml.json" -o "$tmp/ml.ply" >/dev/null || fail "ML one process"
run 3 mesh "$ml" --iso 0.3 --snap 0.3 --normals -o "$tmp/out.pvtp" >/dev/null 2>"$tmp/err" || fail ".pvtp: $(cat "$tmp/err")"
[ -f "$tmp/out.pvtp" ] || fail ".pvtp index missing"
total=0; pieces=0
for src in $(grep -o 'Source="[^"]*"' "$tmp/out.pvtp" | sed 's/Source="//; s/"$//'); do
  t=$("$snapmc" quality "$tmp/$src" --json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["meshes"][0]["quality"]["triangles"])') || fail "piece $src unreadable"
  total=$((total + t)); pieces=$((pieces + 1))
done
want=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["triangles"])' "$tmp/ml.json")
[ "$pieces" -eq 3 ] && [ "$total" -eq "$want" ] || fail ".pvtp: $pieces pieces hold $total triangles, the surface $want"
if command -v pvpython >/dev/null && timeout 120 pvpython --version >/dev/null 2>&1; then
  (cd "$tmp" && timeout 300 pvpython --force-offscreen-rendering -c "
from paraview.simple import OpenDataFile, servermanager
r = OpenDataFile('out.pvtp'); r.UpdatePipeline(); d = servermanager.Fetch(r)
assert d.GetNumberOfCells() == $want and d.GetPointData().GetNormals() is not None, d.GetNumberOfCells()
print('paraview reads', d.GetNumberOfCells())") >"$tmp/pv.out" 2>&1 || fail "ParaView cannot read the .pvtp: $(cat "$tmp/pv.out")"
  grep -q "ERR|" "$tmp/pv.out" && fail "ParaView reports errors reading the .pvtp: $(cat "$tmp/pv.out")"
  ok ".pvtp read by ParaView: $want triangles with normals"
fi
ok ".pvtp: $pieces pieces + index, $total triangles"

# errors on any rank: one message, non-zero exit, no output, an existing output untouched
# a file cut short: found when the header is read, on every rank
head -c 200000 "$data/volumes/fuel_64x64x64_uint8.raw" > "$tmp/v/short.raw"
sed 's/fuel_64x64x64_uint8.raw/short.raw/' "$fuel" > "$tmp/v/short.nhdr"
check_error 3 "short.nhdr.*truncated" mesh "$tmp/v/short.nhdr" --iso 80 --snap 0.3
# a gzip stream cut in the middle: ranks past the cut fail while decoding
head -c 3000 "$tmp/v/fuel.raw.gz" > "$tmp/v/cut.raw.gz"
sed 's/fuel.raw.gz/cut.raw.gz/' "$tmp/v/fuel_gzip.nhdr" > "$tmp/v/cut.nhdr"
check_error 4 "rank [1-3]: .*cut.raw.gz" mesh "$tmp/v/cut.nhdr" --iso 80
check_error 2 "nope.nhdr" mesh "$tmp/v/nope.nhdr" --iso 80
check_error 2 "--iso must be a finite" mesh "$fuel" --iso inf
check_error 3 "--manifold needs the whole surface" mesh "$fuel" --iso 80 --snap 0.3 --manifold
check_error 2 "only .snapmc mesh." quality "$tmp/ref.ply"
ok "errors on any rank: one message, nothing written"
