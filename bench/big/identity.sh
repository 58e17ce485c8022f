#!/usr/bin/env bash
# Streamed and MPI outputs against the in-memory output, byte for byte (cmp), on the shared
# volumes: every volume at its usual isovalue, gamma 0 and 0.3, with and without normals; streamed
# with slabs of 1, 7 and 37 cell planes (37 divides none of them), and mpirun -n 2, 3, 4, 7 (each
# process streaming sub-slabs of 5 planes). Prints one line per volume and a total; exit 1 on any
# difference.
# usage: bench/big/identity.sh SNAPMC_BINARY [DATA_DIR]
set -u
bin=$(realpath "${1:?usage: $0 SNAPMC_BINARY [DATA_DIR]}")
here=$(cd "$(dirname "$0")" && pwd)
data=${2:-$here/../../../shared/data}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
as_root=(); [ "$(id -u)" -eq 0 ] && as_root=(--allow-run-as-root)
mpi=1; command -v mpirun >/dev/null || mpi=0
volumes="aneurism/aneurism_256x256x256_uint8:100.5 bonsai/bonsai_256x256x256_uint8:30 engine/engine_256x256x128_uint8:100
fuel/fuel_64x64x64_uint8:80 silicium/silicium_98x34x34_uint8:130.5 marschner_lobb/marschner_lobb_41x41x41_uint8:100
marschner_lobb/marschner_lobb_41x41x41_float32:0.5 skull_cgal/skull_cgal_64x64x64_float32:2.9 nucleon/nucleon_41x41x41_uint8:100
neghip/neghip_cropped_64x64x64_uint8:100 hydrogen_orbital/hydrogen_orbital_64x64x64_float32:0.1 headsq/headsq_64x64x93_int16:1000"
same=0; differ=0
for v in $volumes; do
  f=$data/volumes/${v%%:*}.nhdr iso=${v##*:} n=$(basename "${v%%:*}")
  [ -f "$f" ] || { echo "MISSING $f"; continue; }
  s0=$same d0=$differ
  for opts in "--snap 0" "--snap 0.3" "--snap 0 --normals" "--snap 0.3 --normals"; do
    # shellcheck disable=SC2086
    "$bin" mesh "$f" --iso "$iso" $opts -o "$tmp/ref.ply" 2>/dev/null
    check() { if cmp -s "$tmp/ref.ply" "$tmp/out.ply"; then same=$((same + 1)); else differ=$((differ + 1)); echo "DIFFERS: $n $opts $*"; fi; }
    for slab in 1 7 37; do
      # shellcheck disable=SC2086
      "$bin" mesh "$f" --iso "$iso" $opts --slab $slab -o "$tmp/out.ply" 2>/dev/null; check "--slab $slab"
    done
    [ $mpi -eq 1 ] || continue
    for p in 2 3 4 7; do
      # shellcheck disable=SC2086
      mpirun "${as_root[@]}" --oversubscribe -n $p "$bin" mesh "$f" --iso "$iso" $opts --slab 5 -o "$tmp/out.ply" >/dev/null 2>&1; check "-n $p"
    done
  done
  echo "$n: $((same - s0)) identical, $((differ - d0)) different"
done
echo "total: $same identical, $differ different"
[ $differ -eq 0 ]
