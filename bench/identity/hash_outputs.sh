#!/usr/bin/env bash
# Prints one "sha256  case" line per `snapmc mesh` output over the shared volumes and meshes, so
# that a refactor can prove its outputs byte-identical: run it with the old and the new binary and
# `diff` the two listings.
#
# usage: bench/identity/hash_outputs.sh SNAPMC_BINARY [DATA_DIR] > hashes.txt
#   DATA_DIR defaults to ../shared/data beside the checkout.
# Cases per volume (at the paper's isovalue, or a bar value for volumes the paper does not use):
# extended MC (γ 0), SnapMC γ 0.3, classic MC, SnapMC 0.3 --manifold, SnapMC 0.3 --normals,
# --manifold --improve (with and without --keep-components, and at 1 thread);
# per unstructured mesh: γ 0 and 0.3 on each point field the case names, --manifold, and
# --manifold --improve.
set -euo pipefail
bin=${1:?usage: $0 SNAPMC_BINARY [DATA_DIR]}
here=$(cd "$(dirname "$0")" && pwd)
data=${2:-$here/../../../shared/data}
[ -d "$data/volumes" ] || { echo "hash_outputs: no shared data at $data" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

run() {  # run NAME ARGS...: mesh (2 threads unless THREADS says), then print the output's hash
  local name=$1; shift
  "$bin" mesh "$@" -o "$tmp/out.ply" --threads "${THREADS:-2}" >/dev/null 2>"$tmp/err" || { echo "FAILED  $name: $(cat "$tmp/err")"; return; }
  echo "$(sha256sum < "$tmp/out.ply" | cut -d' ' -f1)  $name"
}

volumes="aneurism/aneurism_256x256x256_uint8:100.5 bonsai/bonsai_256x256x256_uint8:30 engine/engine_256x256x128_uint8:100
fuel/fuel_64x64x64_uint8:80 silicium/silicium_98x34x34_uint8:130.5 marschner_lobb/marschner_lobb_41x41x41_uint8:100
marschner_lobb/marschner_lobb_41x41x41_float32:0.5 skull_cgal/skull_cgal_64x64x64_float32:2.9 nucleon/nucleon_41x41x41_uint8:100
neghip/neghip_cropped_64x64x64_uint8:100 hydrogen_orbital/hydrogen_orbital_64x64x64_float32:0.1 headsq/headsq_64x64x93_int16:1000"
for v in $volumes; do
  f=$data/volumes/${v%%:*}.nhdr iso=${v##*:} n=$(basename "${v%%:*}")
  [ -f "$f" ] || { echo "MISSING  $f"; continue; }
  run "$n iso=$iso extended" "$f" --iso "$iso"
  run "$n iso=$iso snap=0.3" "$f" --iso "$iso" --snap 0.3
  run "$n iso=$iso classic" "$f" --iso "$iso" --classic
  run "$n iso=$iso snap=0.3 manifold" "$f" --iso "$iso" --snap 0.3 --manifold
  run "$n iso=$iso snap=0.3 normals" "$f" --iso "$iso" --snap 0.3 --normals
  run "$n iso=$iso snap=0.3 manifold improve" "$f" --iso "$iso" --snap 0.3 --manifold --improve
  THREADS=1 run "$n iso=$iso snap=0.3 manifold improve (1 thread)" "$f" --iso "$iso" --snap 0.3 --manifold --improve
  run "$n iso=$iso snap=0.3 manifold keep-components improve" "$f" --iso "$iso" --snap 0.3 --manifold --keep-components --improve
done

meshes="gmsh/sphere.vtu:radius:0.3 gmsh/sphere.vtu:gyroid:0 gmsh/box.vtu:tangle:0 gmsh/hex_pyr_tet.vtu:radius:0.4
gmsh/wedges.vtu:gyroid:0.1 vtk-data/hexa.vtk::9 vtk-data/PentaHexa.vtk::0.5 vtk-data/tetraMesh.vtk::2
vtk-data/Tetrahedron.vtu:DistanceToCenter:0.5 vtk-data/uGridEx.vtk::13"
for m in $meshes; do
  IFS=: read -r path field iso <<<"$m"
  f=$data/meshes/$path
  [ -f "$f" ] || { echo "MISSING  $f"; continue; }
  fa=(); [ -n "$field" ] && fa=(--field "$field")
  run "$path ${field:-default} iso=$iso extended" "$f" "${fa[@]}" --iso "$iso"
  run "$path ${field:-default} iso=$iso snap=0.3" "$f" "${fa[@]}" --iso "$iso" --snap 0.3
  run "$path ${field:-default} iso=$iso snap=0.3 manifold" "$f" "${fa[@]}" --iso "$iso" --snap 0.3 --manifold
  run "$path ${field:-default} iso=$iso snap=0.3 manifold improve" "$f" "${fa[@]}" --iso "$iso" --snap 0.3 --manifold --improve
done
