#!/usr/bin/env bash
# Grid mesher benchmark: ours (bench_grid) and VTK's vtkFlyingEdges3D / vtkMarchingCubes on the
# same volumes in the same run, then a table with ratios ours / FlyingEdges (same thread count),
# and the peak memory of meshing a 256^3 uint8 volume.
#   bench/grid/run.sh [BUILD_DIR] [REPEAT] [VOLUME]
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
"$bin" --repeat "$repeat" --data "$data" "${onlyarg[@]}" | tee "$out/ours.txt"
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
  /usr/bin/python3 "$here/vtk_bench.py" "$data" "$repeat" "$only" | tee "$out/vtk.txt"
else
  echo "run.sh: /usr/bin/python3 has no vtk module (Debian python3-vtk9): VTK columns left empty" >&2
  : > "$out/vtk.txt"
fi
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
        rows[(p[0], p[1], int(p[2]))] = (float(p[3]), int(p[4]), int(p[5]))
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
