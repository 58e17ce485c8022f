"""Run by test_paraview.py under pvpython / pvbatch: load the SnapMC Contour plugin, apply it to a
volume (.vti) and an unstructured grid (.vtu) read by ParaView's own readers, and compare each
output with snapmc.marching_cubes / snapmc.contour on the same data. Prints one JSON line."""

import json
import os
import sys

import snapmc.paraview

snapmc.paraview.load_plugin()  # the inspect.getargspec shim, then LoadPlugin: defines SnapMCContour here

from paraview import servermanager  # noqa: E402
from paraview.simple import XMLImageDataReader, XMLUnstructuredGridReader  # noqa: E402

import numpy as np  # noqa: E402
from vtkmodules.util import numpy_support  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkUnstructuredGrid  # noqa: E402
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter, vtkXMLUnstructuredGridWriter  # noqa: E402
from vtkmodules.vtkCommonCore import vtkPoints  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkCellArray  # noqa: E402

import snapmc  # noqa: E402
from vtk_data import appended, image_data, polydata_arrays  # noqa: E402  (beside this script)

data, tmp = sys.argv[1], sys.argv[2]
report = {"paraview_python": sys.version.split()[0], "checks": []}


def check(name, ok, detail=""):
    report["checks"].append({"name": name, "ok": bool(ok), "detail": detail})


def apply(reader, array, levels, gamma=0.0, manifold=0, table=None, improve=0, keep=0):
    """The filter on a reader's output, its properties set as a ParaView user sets them."""
    f = SnapMCContour(Input=reader)  # noqa: F821 (defined by load_plugin)
    f.ContourBy = ["POINTS", array]
    f.Isovalues = levels
    f.Gamma = gamma
    f.Manifold = manifold
    f.Improve = improve
    f.KeepComponents = keep
    if table:
        f.Table = table
    f.UpdatePipeline()
    return servermanager.Fetch(f)


# ---- image data: the Marschner-Lobb volume (uint8, ties at 128) written as .vti, read by ParaView
vol, spacing, origin = snapmc.read_volume(os.path.join(data, "volumes", "marschner_lobb_41x41x41_uint8.nhdr"))
img = image_data(vol, spacing, origin, "density")
w = vtkXMLImageDataWriter()
w.SetFileName(os.path.join(tmp, "ml.vti"))
w.SetInputData(img)
w.Write()
reader = XMLImageDataReader(FileName=[os.path.join(tmp, "ml.vti")])
for levels, gamma, table, manifold, improve, keep in [([128.0], 0.0, "Extended (-, =, +)", 0, 0, 0),
                                                      ([100.5, 150.5], 0.3, "Extended (-, =, +)", 1, 0, 0),
                                                      ([128.0], 0.0, "Classic (binary)", 0, 0, 0),
                                                      ([100.5], 0.3, "Extended (-, =, +)", 1, 1, 0),
                                                      ([100.5], 0.3, "Extended (-, =, +)", 1, 1, 1)]:
    out = apply(reader, "density", levels, gamma, manifold, table, improve, keep)
    pts, tris, iso = polydata_arrays(out)
    method = "classic" if table.startswith("Classic") else "extended"
    ev, ef = appended(levels, lambda lv: snapmc.marching_cubes(vol, lv, spacing=spacing, gradient_direction="ascent",
                                                               method=method, snap=gamma, manifold=bool(manifold),
                                                               improve=bool(improve), keep_components=bool(keep)))
    ev = ev + np.array(origin)
    name = f"image {levels} gamma={gamma} {method} manifold={manifold} improve={improve} keep_components={keep}"
    check(name + ": points", pts.shape == ev.shape and np.allclose(pts, ev, atol=1e-5), f"{pts.shape} vs {ev.shape}")
    check(name + ": triangles", tris.shape == ef.shape and (tris == ef).all(), f"{tris.shape} vs {ef.shape}")
    check(name + ": isovalue array", sorted(set(iso.tolist())) == sorted(levels))
    check(name + ": normals", out.GetPointData().GetNormals() is not None)

# ---- unstructured grid: Gmsh's mixed hex/pyramid/tet mesh with a field, written as .vtu
g = snapmc.read_mesh(os.path.join(data, "formats_legacy", "mixed41.msh"))
pts = np.array(g.points)
r = np.linalg.norm(pts - pts.mean(axis=0), axis=1)
conn = np.array(g.connectivity)
offs = np.asarray(g.offsets)
types = np.asarray(g.cell_types)
for c in np.flatnonzero(types == 12):  # hexahedra back to VTK's order
    conn[offs[c]:offs[c] + 8] = conn[offs[c]:offs[c] + 8][[0, 1, 3, 2, 4, 5, 7, 6]]
ug = vtkUnstructuredGrid()
p = vtkPoints()
p.SetData(numpy_support.numpy_to_vtk(pts, deep=1))
ug.SetPoints(p)
ca = vtkCellArray()
ca.SetData(numpy_support.numpy_to_vtkIdTypeArray(offs.astype(np.int64), deep=1),
           numpy_support.numpy_to_vtkIdTypeArray(conn.astype(np.int64), deep=1))
ug.SetCells(numpy_support.numpy_to_vtk(types.astype(np.uint8), deep=1, array_type=3), ca)
ra = numpy_support.numpy_to_vtk(r, deep=1)
ra.SetName("r")
ug.GetPointData().AddArray(ra)
w = vtkXMLUnstructuredGridWriter()
w.SetFileName(os.path.join(tmp, "mixed.vtu"))
w.SetInputData(ug)
w.Write()
ureader = XMLUnstructuredGridReader(FileName=[os.path.join(tmp, "mixed.vtu")])
for levels, gamma, manifold, improve in [([0.5], 0.0, 0, 0), ([0.4, 0.6], 0.3, 1, 0), ([0.5], 0.3, 1, 1)]:
    got_pts, got_tris, iso = polydata_arrays(apply(ureader, "r", levels, gamma, manifold, improve=improve))
    direct = snapmc.read_mesh(os.path.join(tmp, "mixed.vtu"))  # the same file, snapmc's reader
    ev, ef = appended(levels, lambda lv: snapmc.contour(direct, lv, field="r", snap=gamma, manifold=bool(manifold),
                                                        improve=bool(improve)))
    name = f"unstructured {levels} gamma={gamma} manifold={manifold} improve={improve}"
    check(name + ": points", got_pts.shape == ev.shape and np.allclose(got_pts, ev, atol=1e-12))
    check(name + ": triangles", got_tris.shape == ef.shape and (got_tris == ef).all(), f"{got_tris.shape} vs {ef.shape}")

# an isovalue outside the range gives an empty output, not an error
check("image: isovalue out of range is empty", apply(reader, "density", [1000.0]).GetNumberOfPoints() == 0)
print("SNAPMC_PARAVIEW_REPORT " + json.dumps(report))
