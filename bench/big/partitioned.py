#!/usr/bin/env python3
"""Partitioned unstructured meshes: meshing ParaView's pieces of a big tetrahedral mesh on one
process and under mpirun, against the unpartitioned mesh in the same run.

Makes (once, with pvbatch under mpirun) an N^3-cube grid on [-1, 1]^3 split into 5 tetrahedra per
cube, interior points jittered, point field `gyroid`, written whole (`tets_N.vtu`) and as PIECES
pieces with global ids and one ghost layer (RedistributeDataSet, GenerateGlobalIds,
GhostCellsGenerator, XMLPUnstructuredGridWriter). Then measures SnapMC 0.3 at isovalue 0.3:

  - the .vtu in memory (the reference);
  - the .pvtu on one process (read every piece, merge by global id);
  - the .pvtu under `mpirun -n 1` and `-n 2` (--bind-to none): byte-identical to the one-process
    .pvtu output (checked), time and peak RSS per process.

Peak RSS is the largest of the run's processes (os.wait4 of mpirun reports its children's).
Prints one table. Usage: bench/big/partitioned.py [--build build] [--dir /var/tmp/snapmc_parts]
[--cubes 64] [--pieces 8]
"""
import argparse
import filecmp
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from measure import run  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--build", default="build")
ap.add_argument("--dir", default="/var/tmp/snapmc_parts")
ap.add_argument("--cubes", type=int, default=64)
ap.add_argument("--pieces", type=int, default=8)
args = ap.parse_args()
snapmc = os.path.abspath(os.path.join(args.build, "cli", "snapmc"))
os.makedirs(args.dir, exist_ok=True)
root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
name = "tets_%d" % args.cubes
whole = os.path.join(args.dir, name + ".vtu")
index = os.path.join(args.dir, "%s_%dp.pvtu" % (name, args.pieces))

MAKE = r'''
import sys
import numpy as np
from paraview.simple import (GenerateGlobalIds, GhostCellsGenerator, RedistributeDataSet,
                             XMLPUnstructuredGridWriter, XMLUnstructuredGridReader)
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter
n, whole, index = int(sys.argv[1]), sys.argv[2], sys.argv[3]
if True:  # pvbatch runs the script on rank 0 only; the filters below run on every rank
    img = vtkImageData(); img.SetDimensions(n + 1, n + 1, n + 1); img.SetOrigin(-1, -1, -1)
    img.SetSpacing(2 / n, 2 / n, 2 / n)
    split = vtkDataSetTriangleFilter(); split.SetInputData(img); split.TetrahedraOnlyOn(); split.Update()
    g = split.GetOutput()
    xyz = vtk_to_numpy(g.GetPoints().GetData()).astype(np.float64)
    inside = np.all(np.abs(xyz) < 1 - 1e-9, axis=1)
    xyz[inside] += np.random.default_rng(7).uniform(-0.15, 0.15, size=(int(inside.sum()), 3)) * (2 / n)
    pts = vtkPoints(); pts.SetDataTypeToDouble(); pts.SetData(numpy_to_vtk(xyz, deep=True)); g.SetPoints(pts)
    x, y, z = (np.pi * 2 * xyz[:, a] for a in range(3))
    f = numpy_to_vtk(np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x), deep=True)
    f.SetName("gyroid"); g.GetPointData().SetScalars(f)
    w = vtkXMLUnstructuredGridWriter(); w.SetInputData(g); w.SetFileName(whole); w.SetDataModeToAppended()
    w.EncodeAppendedDataOff(); w.SetHeaderTypeToUInt64(); assert w.Write() == 1
src = XMLUnstructuredGridReader(FileName=[whole])
w = XMLPUnstructuredGridWriter(Input=GhostCellsGenerator(Input=GenerateGlobalIds(Input=RedistributeDataSet(Input=src))),
                               FileName=index)
w.DataMode = "Appended"; w.EncodeAppendedData = 0; w.HeaderType = "UInt64"; w.GhostLevel = 1; w.UseSubdirectory = 1
w.UpdatePipeline()
'''


if not os.path.exists(index):
    script = os.path.join(args.dir, "make_pieces.py")
    open(script, "w").write(MAKE)
    print("making %s and %d pieces with pvbatch ..." % (whole, args.pieces), flush=True)
    subprocess.check_call(["mpirun"] + root + ["--oversubscribe", "-n", str(args.pieces), "pvbatch", script,
                                                str(args.cubes), whole, index])

common = ["--iso", "0.3", "--snap", "0.3"]
out = lambda tag: os.path.join(args.dir, "out_%s.ply" % tag)
rows = []
t, rss = run([snapmc, "mesh", whole] + common + ["--stats-json", out("vtu") + ".json", "-o", out("vtu")])
st = json.load(open(out("vtu") + ".json"))
rows.append(("the .vtu, in memory", t, rss, "%d tets, %d triangles" % (st["cells_meshed"], st["triangles"])))
t, rss = run([snapmc, "mesh", index] + common + ["--stats-json", out("one") + ".json", "-o", out("one")])
one = json.load(open(out("one") + ".json"))
same = all(one[k] == st[k] for k in ("triangles", "vertices", "snapped_vertices"))
rows.append(("the .pvtu, one process", t, rss, "%d pieces merged; counts %s the .vtu's" % (args.pieces, "equal" if same else "DIFFER from")))
for p in (1, 2):
    t, rss = run(["mpirun"] + root + ["--oversubscribe", "--bind-to", "none", "-n", str(p), snapmc, "mesh", index] + common +
                 ["-o", out("mpi%d" % p)])
    ident = filecmp.cmp(out("one"), out("mpi%d" % p), shallow=False)
    rows.append(("the .pvtu, `mpirun -n %d`" % p, t, rss, "identical" if ident else "DIFFERS"))

print("\n| run | time s | peak RSS MiB (largest process) | note |\n| --- | ---: | ---: | --- |")
for r in rows:
    print("| %s | %.2f | %.0f | %s |" % r)
print("\nSnapMC 0.3, isovalue 0.3, %d^3 cubes x 5 tets, %d pieces (one ghost layer), this machine (%d cores)."
      % (args.cubes, args.pieces, os.cpu_count()))
