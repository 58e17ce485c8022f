#!/usr/bin/env bash
# Grid mesher benchmark: ours (bench_grid) and VTK's vtkFlyingEdges3D / vtkMarchingCubes on the
# same volumes in the same run, then a table with ratios ours / FlyingEdges (same thread count),
# and the peak memory of meshing a 256^3 uint8 volume.
#   bench/grid/run.sh [BUILD_DIR] [REPEAT] [VOLUME]
#
# Two tables:
#  * warm (best of REPEAT in one process, over ROUNDS=3 alternations of ours and VTK's): the
#    extraction itself. Fresh pages are very expensive
#    on this kind of VM (~10 us per 4 KiB fault), and whether glibc hands a run recycled or fresh
#    pages depends on what ran before (VTK's time on engine moved 4x with the order of the
#    volumes). Both sides therefore run with glibc's mmap threshold pinned, so repeated runs reuse
#    warm heap pages on both sides alike.
#  * cold (median of 3 fresh processes, both sides 2 threads): `snapmc mesh --stats-json` mesh_s
#    (volume in memory to mesh in memory, file I/O excluded) against one vtkFlyingEdges3D
#    Update in a fresh Python process: what a one-shot command pays, page faults included.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build}"
repeat="${2:-5}"
only="${3:-}"
data="${SNAPMC_DATA:-$here/../../../shared/data/volumes}"
bin="$build/bench/grid/bench_grid"
[[ -x "$bin" ]] || { echo "run.sh: $bin not built (cmake --build $build --target bench_grid)" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
onlyarg=(); [[ -n "$only" ]] && onlyarg=(--only "$only")
export MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=4294967296 MALLOC_TOP_PAD_=0
have_vtk=0
/usr/bin/python3 -c "import vtk" 2>/dev/null && have_vtk=1
[[ $have_vtk == 1 ]] || echo "run.sh: /usr/bin/python3 has no vtk module (Debian python3-vtk9): VTK columns left empty" >&2
# ROUNDS alternations of ours and VTK's (default 3), best of all: the host's load comes and goes
# over seconds, and alternating exposes both sides to the same spells.
: > "$out/ours.txt"; : > "$out/vtk.txt"
for ((round = 1; round <= ${ROUNDS:-3}; ++round)); do
  "$bin" --repeat "$repeat" --data "$data" "${onlyarg[@]}" | tee -a "$out/ours.txt"
  [[ $have_vtk == 1 ]] && /usr/bin/python3 "$here/vtk_bench.py" "$data" "$repeat" "$only" | tee -a "$out/vtk.txt"
done
for v in aneurism bonsai; do
  [[ -z "$only" || "$only" == "$v" ]] && "$bin" --data "$data" --memory "$v" | tee -a "$out/mem.txt" || true
done
/usr/bin/python3 - "$out/ours.txt" "$out/vtk.txt" <<'PY'
import sys
rows = {}
for f in sys.argv[1:]:
    for line in open(f):
        p = line.split()
        if len(p) < 6 or p[1] == "MISSING":
            continue
        key, row = (p[0], p[1], int(p[2])), (float(p[3]), int(p[4]), int(p[5]))
        if key not in rows or row[0] < rows[key][0]:
            rows[key] = row
vols = []
for (v, _, _) in rows:
    if v not in vols:
        vols.append(v)
print()
print(f"{'volume':15} {'mode':17} {'thr':>3} {'seconds':>9} {'triangles':>10} {'vertices':>9} {'/ FE':>6}")
for v in vols:
    for mode in ("extended", "classic", "snapmc0.3", "vtkFlyingEdges3D", "vtkMarchingCubes"):
        for thr in (1, 2):
            r = rows.get((v, mode, thr))
            if not r:
                continue
            fe = rows.get((v, "vtkFlyingEdges3D", thr))
            ratio = f"{r[0] / fe[0]:6.2f}" if fe and fe[0] > 0 else "     -"
            print(f"{v:15} {mode:17} {thr:3d} {r[0]:9.4f} {r[1]:10d} {r[2]:9d} {ratio}")
PY

# ---- cold: fresh processes, default allocator settings
unset MALLOC_MMAP_THRESHOLD_ MALLOC_TRIM_THRESHOLD_ MALLOC_TOP_PAD_
cli="$build/cli/snapmc"
[[ -x "$cli" ]] || { echo "run.sh: $cli not built: no cold table" >&2; exit 0; }
declare -A vol=([bonsai]="bonsai/bonsai_256x256x256_uint8.raw 30.5" [engine]="engine/engine_256x256x128_uint8.raw 100.5")
echo
printf '%-8s %-22s %9s %9s %9s %7s\n' volume mode run1 run2 run3 '/ FE'
for v in bonsai engine; do
  [[ -z "$only" || "$only" == "$v" ]] || continue
  read -r rel iso <<<"${vol[$v]}"
  [[ -f "$data/$rel" ]] || continue
  fe=()
  if [[ $have_vtk == 1 ]]; then
    for i in 1 2 3; do fe+=("$(/usr/bin/python3 "$here/vtk_bench.py" "$data" --cold "$v" | awk '{print $4}')"); done
  fi
  femed="$(printf '%s\n' "${fe[@]:-}" | sort -g | sed -n 2p)"
  for snap in 0 0.3; do
    ts=()
    for i in 1 2 3; do
      "$cli" mesh "$data/$rel" --iso "$iso" --snap "$snap" --threads 2 -o "$out/m.ply" --stats-json "$out/s.json" >/dev/null
      ts+=("$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["mesh_s"])' "$out/s.json")")
    done
    med="$(printf '%s\n' "${ts[@]}" | sort -g | sed -n 2p)"
    ratio="-"; [[ -n "$femed" ]] && ratio="$(awk -v a="$med" -v b="$femed" 'BEGIN{printf "%.2f", a/b}')"
    mode="snapmc mesh --snap $snap"
    printf '%-8s %-22s %9.4f %9.4f %9.4f %7s\n' "$v" "$mode" "${ts[0]}" "${ts[1]}" "${ts[2]}" "$ratio"
  done
  [[ ${#fe[@]} -eq 3 ]] && printf '%-8s %-22s %9.4f %9.4f %9.4f %7s\n' "$v" "vtkFlyingEdges3D" "${fe[0]}" "${fe[1]}" "${fe[2]}" "1.00"
done
