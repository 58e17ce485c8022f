#!/usr/bin/env bash
# What --manifold adds to `snapmc mesh` (the issue's target: at most 30 % on bonsai), measured
# two ways, median of 5 fresh processes each, 2 threads:
#   * the whole command (read the volume, mesh, write the PLY), wall clock;
#   * the in-memory time from --stats-json: mesh_s without --manifold against mesh_s with it
#     (which includes manifold_s, fresh output pages and all).
# Then make_manifold alone, best of 20 in one process (bench_manifold).
#   bench/manifold/run.sh [BUILD_DIR] [VOLUME.raw ISO SNAP]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build}"
vol="${2:-$here/../../../shared/data/volumes/bonsai/bonsai_256x256x256_uint8.raw}"
iso="${3:-30.5}"
snap="${4:-0.3}"
cli="$build/cli/snapmc"
[[ -x "$cli" ]] || { echo "run.sh: $cli not built" >&2; exit 1; }
[[ -f "$vol" ]] || { echo "run.sh: $vol: no such file" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
median() { sort -g | sed -n 3p; }
walls=(); wallm=(); ms=(); msm=()
for i in 1 2 3 4 5; do
  for m in plain manifold; do
    flag=(); [[ $m == manifold ]] && flag=(--manifold --keep-pillows)
    t0=$(date +%s.%N)
    "$cli" mesh "$vol" --iso "$iso" --snap "$snap" --threads 2 "${flag[@]}" -o "$out/m.ply" >/dev/null
    t1=$(date +%s.%N)
    "$cli" mesh "$vol" --iso "$iso" --snap "$snap" --threads 2 "${flag[@]}" -o "$out/m.ply" --stats-json "$out/s.json" >/dev/null
    s=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["mesh_s"])' "$out/s.json")
    w=$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}')
    if [[ $m == plain ]]; then walls+=("$w"); ms+=("$s"); else wallm+=("$w"); msm+=("$s"); fi
  done
done
w0=$(printf '%s\n' "${walls[@]}" | median); w1=$(printf '%s\n' "${wallm[@]}" | median)
s0=$(printf '%s\n' "${ms[@]}" | median); s1=$(printf '%s\n' "${msm[@]}" | median)
printf '%-34s %10s %10s %8s\n' "$(basename "$vol") snap $snap" "mesh" "+manifold" "added"
awk -v a="$w0" -v b="$w1" 'BEGIN{printf "%-34s %9.3fs %9.3fs %7.0f%%\n", "whole command (wall)", a, b, 100*(b-a)/a}'
awk -v a="$s0" -v b="$s1" 'BEGIN{printf "%-34s %9.3fs %9.3fs %7.0f%%\n", "in memory (mesh_s)", a, b, 100*(b-a)/a}'
"$cli" mesh "$vol" --iso "$iso" --snap "$snap" -o "$out/in.ply" >/dev/null
[[ -x "$build/bench/manifold/bench_manifold" ]] && "$build/bench/manifold/bench_manifold" --repeat 20 "$out/in.ply"
