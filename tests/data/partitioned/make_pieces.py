"""Writes the partitioned test meshes of this folder, as ParaView's parallel writer leaves them.

Run it here, once per dataset, with one MPI rank per piece (ParaView 5.11's pvbatch):

    cd tests/data/partitioned
    mpirun --allow-run-as-root --oversubscribe -n 3 pvbatch make_pieces.py tets
    mpirun --allow-run-as-root --oversubscribe -n 4 pvbatch make_pieces.py mixed
    mpirun --allow-run-as-root --oversubscribe -n 3 pvbatch make_pieces.py noghost   # after tets

(--allow-run-as-root is needed only as root, --oversubscribe only with fewer cores than ranks.)

Each run first writes the unpartitioned mesh `<name>.vtu` (plain VTK, on rank 0), then reads it
back through ParaView's parallel pipeline

    XMLUnstructuredGridReader -> RedistributeDataSet -> GenerateGlobalIds -> GhostCellsGenerator
      -> XMLPUnstructuredGridWriter (GhostLevel 1)

which leaves the index `<name>.pvtu` and one piece per rank in `<name>/<name>_<rank>.vtu`: point
arrays GlobalPointIds (the PPointData GlobalIds attribute) and vtkGhostType, cell arrays
GlobalCellIds (the PCellData GlobalIds attribute) and vtkGhostType, one layer of ghost cells.

  tets:  an 8 x 8 x 8 grid of cubes on [-1, 1]^3, each split into 5 tetrahedra (2560 tets, 729
         points), the interior points moved by up to 0.15 of the spacing along each axis (a fixed
         random draw: no interior point on the lattice) and every tet checked to keep a positive
         volume of at least 0.2 of the smallest unjittered one; point field `gyroid` =
         sin(pi x) cos(pi y) + sin(pi y) cos(pi z) + sin(pi z) cos(pi x); `steps` = gyroid rounded to
         quarters (many points exactly on 0.5).
  mixed: /work/shared/data/meshes/gmsh/hex_pyr_tet.vtu (Gmsh: 125 hexahedra, 25 pyramids, 597
         tets, 368 points) with only its point field `tangle` kept.

  noghost: tets' pieces without the Ghost Cells Generator (no ghost cells, GhostLevel 0): a
         process needs ghost cells, one process does not.

Everything is written appended, raw, zlib-compressed, with UInt64 headers.
"""

import os
import shutil
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import (GenerateGlobalIds, GhostCellsGenerator, RedistributeDataSet,
                             XMLPUnstructuredGridWriter, XMLUnstructuredGridReader)
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter

HERE = os.path.dirname(os.path.abspath(__file__))
PIECES = {"tets": 3, "mixed": 4, "noghost": 3}
MIXED_SOURCE = "/work/shared/data/meshes/gmsh/hex_pyr_tet.vtu"


def tets_mesh():
    n = 8
    img = vtkImageData()
    img.SetDimensions(n + 1, n + 1, n + 1)
    img.SetOrigin(-1, -1, -1)
    img.SetSpacing(2 / n, 2 / n, 2 / n)
    split = vtkDataSetTriangleFilter()
    split.SetInputData(img)
    split.TetrahedraOnlyOn()
    split.Update()
    grid = split.GetOutput()
    xyz = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    # Jitter interior points by up to 0.15 of the spacing (checked below: no tet flips or flattens).
    rng = np.random.default_rng(20261218)
    inside = np.all(np.abs(xyz) < 1 - 1e-9, axis=1)
    xyz[inside] += rng.uniform(-0.15, 0.15, size=(int(inside.sum()), 3)) * (2 / n)
    pts = vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(xyz, deep=True))
    grid.SetPoints(pts)
    x, y, z = (np.pi * xyz[:, a] for a in range(3))
    f = np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)
    arr = numpy_to_vtk(f, deep=True)
    arr.SetName("gyroid")
    grid.GetPointData().SetScalars(arr)
    # the same in steps of 1/4: many points exactly on an isovalue of 0.5, flat faces, snaps at 0.45
    steps = numpy_to_vtk(np.round(f * 4) / 4, deep=True)
    steps.SetName("steps")
    grid.GetPointData().AddArray(steps)
    # Check: tets only, every one of positive volume (VTK's order) well away from 0.
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 4)
    assert grid.GetNumberOfCells() == 5 * n ** 3 and set(vtk_to_numpy(grid.GetCellTypesArray())) == {10}
    a, b, c, d = (xyz[conn[:, i]] for i in range(4))
    vol = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6
    assert vol.min() > 0.2 * (2 / n) ** 3 / 6, vol.min()
    return grid


def mixed_mesh():
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(MIXED_SOURCE)
    r.Update()
    grid = r.GetOutput()
    pd = grid.GetPointData()
    for a in [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]:
        if a != "tangle":
            pd.RemoveArray(a)
    grid.GetPointData().SetActiveScalars("tangle")
    assert grid.GetNumberOfCells() == 747 and grid.GetNumberOfPoints() == 368
    return grid


def write_vtu(grid, path):
    w = vtkXMLUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(path)
    w.SetDataModeToAppended()
    w.EncodeAppendedDataOff()
    w.SetCompressorTypeToZLib()
    w.SetHeaderTypeToUInt64()
    assert w.Write() == 1, path


def main():
    if len(sys.argv) != 2 or sys.argv[1] not in PIECES:
        sys.exit("usage: mpirun -n <pieces> pvbatch make_pieces.py tets|mixed|noghost (3 for tets and noghost, 4 for mixed)")
    name = sys.argv[1]
    ranks = servermanager.ActiveConnection.GetNumberOfDataPartitions()
    if ranks != PIECES[name]:
        sys.exit(f"{name} has {PIECES[name]} pieces: run it with mpirun -n {PIECES[name]}, not {ranks}")

    if name == "noghost":  # tets' pieces without their ghost cells (after `tets`: reads tets.vtu)
        whole = os.path.join(HERE, "tets.vtu")
    else:
        whole = os.path.join(HERE, name + ".vtu")
        write_vtu(tets_mesh() if name == "tets" else mixed_mesh(), whole)

    index = os.path.join(HERE, name + ".pvtu")
    if os.path.exists(index):
        os.remove(index)
    shutil.rmtree(os.path.join(HERE, name), ignore_errors=True)
    src = XMLUnstructuredGridReader(FileName=[whole])
    parts = RedistributeDataSet(Input=src)
    ids = GenerateGlobalIds(Input=parts)
    ghosts = ids if name == "noghost" else GhostCellsGenerator(Input=ids)
    w = XMLPUnstructuredGridWriter(Input=ghosts, FileName=index)
    w.DataMode = "Appended"
    w.EncodeAppendedData = 0
    w.CompressorType = "ZLib"
    w.HeaderType = "UInt64"
    w.GhostLevel = 0 if name == "noghost" else 1
    w.UseSubdirectory = 1
    w.UpdatePipeline()


main()
