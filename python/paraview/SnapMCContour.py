"""ParaView plugin "SnapMC Contour": isosurfaces of image data and unstructured grids with
snapmc's extended ('-', '=', '+') table, classic Marching Cubes or SnapMC, the manifold repair and
the quality pass.

Load it in ParaView (Tools > Manage Plugins > Load New..., or ``LoadPlugin(path, ns=globals())``
in pvpython / pvbatch; ``snapmc.paraview.load_plugin()`` does both steps below), then Filters >
Alphabetical > SnapMC Contour. Properties: ContourBy (the point array), Isovalues (one or more),
Gamma (SnapMC's γ in [0, 0.5], 0 = no snapping), Table (Extended or Classic), Manifold,
KeepComponents (image data, Gamma > 0: snapping loses no piece of the surface, ``snapmc mesh
--keep-components``), Improve (the quality pass of ``snapmc mesh --improve``: 20 degrees where it
can).

The filter is built on the ``snapmc`` Python package (``snapmc.marching_cubes`` for image data,
``snapmc.contour`` for unstructured grids), which must be importable by ParaView's Python
(installed, or PYTHONPATH=<build>/python). Output: vtkPolyData, triangles facing the side below
the isovalue (as ``snapmc mesh`` writes them), point arrays ``Isovalue`` and, for image data,
``Normals`` (toward lower values).

ParaView 5.11's plugin loader imports ``inspect.getargspec``, which Python 3.11 removed: the
shim below must run before ParaView's ``paraview.detail.pythonalgorithm`` is first imported,
i.e. before ``LoadPlugin`` (this file applies it for itself too, which is enough when it is
imported as a module, e.g. with plain VTK).
"""

import collections
import inspect

if not hasattr(inspect, "getargspec"):  # Python >= 3.11
    _ArgSpec = collections.namedtuple("ArgSpec", "args varargs keywords defaults")

    def _getargspec(func):
        s = inspect.getfullargspec(func)
        return _ArgSpec(s.args, s.varargs, s.varkw, s.defaults)

    inspect.getargspec = _getargspec

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.util.vtkAlgorithm import VTKPythonAlgorithmBase
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import (vtkCellArray, vtkDataObject, vtkImageData, vtkPolyData,
                                           vtkUnstructuredGrid)

try:
    from paraview.util.vtkAlgorithm import smdomain, smhint, smproperty, smproxy
except ImportError:  # plain VTK (no ParaView): the same class, without the ParaView decorations
    class _NoDecorations:
        def __getattr__(self, name):
            return lambda *args, **kwargs: (lambda obj: obj)

    smproxy = smproperty = smdomain = smhint = _NoDecorations()

try:
    import snapmc
except ImportError as e:  # say what to do, in ParaView's output window
    raise ImportError("SnapMC Contour needs the snapmc Python package on ParaView's Python path "
                      "(cmake --install, or PYTHONPATH=<snapmc build>/python): " + str(e)) from e

TABLES = ("extended", "classic")


def _triangles_polydata(points, faces, arrays):
    """vtkPolyData of (n, 3) points, (m, 3) triangles and named (n,) / (n, 3) point arrays."""
    out = vtkPolyData()
    pts = vtkPoints()
    pts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=1))
    out.SetPoints(pts)
    cells = vtkCellArray()
    offsets = np.arange(0, 3 * len(faces) + 1, 3, dtype=np.int64)
    cells.SetData(numpy_support.numpy_to_vtkIdTypeArray(offsets, deep=1),
                  numpy_support.numpy_to_vtkIdTypeArray(np.ascontiguousarray(faces, dtype=np.int64).reshape(-1), deep=1))
    out.SetPolys(cells)
    for name, a in arrays.items():
        v = numpy_support.numpy_to_vtk(np.ascontiguousarray(a), deep=1)
        v.SetName(name)
        if name == "Normals":
            out.GetPointData().SetNormals(v)
        else:
            out.GetPointData().AddArray(v)
    return out


def contour_image(image, array, isovalues, gamma=0.0, table="extended", manifold=False, improve=False,
                  keep_components=False):
    """The isosurfaces of a vtkImageData point array: snapmc.marching_cubes on the array's own
    memory (x fastest: a Fortran-ordered (nx, ny, nz) view), in world coordinates.
    Returns (points, faces, {'Isovalue': ..., 'Normals': ...}) for all isovalues together."""
    dims = image.GetDimensions()
    if any(d < 2 for d in dims):
        raise ValueError(f"SnapMC Contour: image data of dimensions {dims} has no cells")
    direction = image.GetDirectionMatrix() if hasattr(image, "GetDirectionMatrix") else None
    if direction is not None and not direction.IsIdentity():
        raise ValueError("SnapMC Contour: image data with a direction matrix is not supported")
    values = numpy_support.vtk_to_numpy(array)
    if values.ndim != 1:
        raise ValueError(f"SnapMC Contour: '{array.GetName()}' has {array.GetNumberOfComponents()} components; "
                         "pick a scalar array")
    volume = values.reshape(dims, order="F")  # a view: VTK's x-fastest layout
    spacing = image.GetSpacing()
    p0 = np.array(image.GetPoint(0))
    return _collect(lambda v: snapmc.marching_cubes(volume, v, spacing=spacing, gradient_direction="ascent",
                                                    method=table, snap=gamma, manifold=manifold,
                                                    keep_components=keep_components, improve=improve),
                    isovalues, (values.min(), values.max()), offset=p0)


def contour_unstructured(grid, array, isovalues, gamma=0.0, manifold=False, improve=False):
    """The isosurfaces of a vtkUnstructuredGrid point array: snapmc.contour on its cells (VTK's
    cell types, offsets and connectivity, converted as a .vtu file is)."""
    if grid.GetNumberOfCells() == 0:
        raise ValueError("SnapMC Contour: the unstructured grid has no cells")
    types = numpy_support.vtk_to_numpy(grid.GetCellTypesArray())
    if (types == 42).any():
        raise ValueError("SnapMC Contour: polyhedron cells are not supported by the filter (use `snapmc mesh FILE.vtu`)")
    cells = grid.GetCells()
    mesh = (numpy_support.vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64),
            types.astype(np.int64),
            numpy_support.vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64),
            numpy_support.vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64))
    values = numpy_support.vtk_to_numpy(array)
    if values.ndim != 1:
        raise ValueError(f"SnapMC Contour: '{array.GetName()}' has {array.GetNumberOfComponents()} components; "
                         "pick a scalar array")
    return _collect(lambda v: snapmc.contour(mesh, v, field=values, snap=gamma, manifold=manifold,
                                             improve=improve) + (None,),
                    isovalues, (values.min(), values.max()))


def _collect(mesh_one, isovalues, value_range, offset=None):
    """Every isovalue's surface appended into one; isovalues outside the data range or without a
    surface add nothing (as ParaView's Contour)."""
    pts, tris, iso, nrm = [], [], [], []
    base = 0
    for v in isovalues:
        if not value_range[0] <= v <= value_range[1]:
            continue
        try:
            r = mesh_one(v)
        except RuntimeError:  # no surface at this value
            continue
        verts, faces, normals = r[0], r[1], r[2]
        pts.append(np.asarray(verts, dtype=np.float64) + (0 if offset is None else offset))
        tris.append(np.asarray(faces, dtype=np.int64) + base)
        iso.append(np.full(len(verts), v, dtype=np.float64))
        if normals is not None:
            nrm.append(normals)
        base += len(verts)
    if not pts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), {"Isovalue": np.zeros(0)}
    arrays = {"Isovalue": np.concatenate(iso)}
    if nrm:
        arrays["Normals"] = np.concatenate(nrm).astype(np.float32)
    return np.concatenate(pts), np.concatenate(tris), arrays


@smproxy.filter(name="SnapMCContour", label="SnapMC Contour")
@smhint.xml('<ShowInMenu category="SnapMC"/>')
@smproperty.input(name="Input", port_index=0)
@smdomain.datatype(dataTypes=["vtkImageData", "vtkUnstructuredGrid"], composite_data_supported=False)
class SnapMCContour(VTKPythonAlgorithmBase):
    """Isosurfaces with snapmc: extended or classic table, SnapMC snapping, manifold repair, the
    quality pass."""

    def __init__(self):
        VTKPythonAlgorithmBase.__init__(self, nInputPorts=1, nOutputPorts=1, inputType="vtkDataSet",
                                        outputType="vtkPolyData")
        self._isovalues = [0.5]
        self._gamma = 0.0
        self._table = 0
        self._manifold = False
        self._keep_components = False
        self._improve = False

    def FillInputPortInformation(self, port, info):
        info.Remove(self.INPUT_REQUIRED_DATA_TYPE())
        info.Append(self.INPUT_REQUIRED_DATA_TYPE(), "vtkImageData")
        info.Append(self.INPUT_REQUIRED_DATA_TYPE(), "vtkUnstructuredGrid")
        return 1

    @smproperty.xml("""
      <StringVectorProperty name="ContourBy" label="Contour By" command="SetInputArrayToProcess"
                            number_of_elements="5" element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties><Property name="Input" function="Input"/></RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array to contour.</Documentation>
      </StringVectorProperty>""")
    def SetInputArrayToProcess(self, idx, port, connection, field, name):
        return VTKPythonAlgorithmBase.SetInputArrayToProcess(self, idx, port, connection, field, name)

    @smproperty.xml("""
      <DoubleVectorProperty name="Isovalues" label="Isovalues" command="SetIsovalue" set_number_command="SetNumberOfIsovalues"
                            number_of_elements="1" default_values="0.5" number_of_elements_per_command="1"
                            repeat_command="1" use_index="1">
        <ArrayRangeDomain name="scalar_range">
          <RequiredProperties><Property name="Input" function="Input"/><Property name="ContourBy" function="ArraySelection"/></RequiredProperties>
        </ArrayRangeDomain>
        <Documentation>The isovalues; one surface each, appended.</Documentation>
      </DoubleVectorProperty>""")
    def SetIsovalue(self, i, value):
        if i >= len(self._isovalues):
            self._isovalues.extend([0.0] * (i + 1 - len(self._isovalues)))
        if self._isovalues[i] != value:
            self._isovalues[i] = value
            self.Modified()

    def SetNumberOfIsovalues(self, n):
        if len(self._isovalues) != n:
            self._isovalues = (self._isovalues + [0.0] * n)[:n]
            self.Modified()

    def SetIsovalues(self, values):
        """Python use (outside ParaView): all isovalues at once."""
        self._isovalues = [float(v) for v in values]
        self.Modified()

    @smproperty.doublevector(name="Gamma", label="Gamma", default_values=0.0)
    @smdomain.doublerange(min=0.0, max=0.5)
    def SetGamma(self, gamma):
        if self._gamma != gamma:
            self._gamma = float(gamma)
            self.Modified()

    @smproperty.intvector(name="Table", default_values=0)
    @smdomain.xml('<EnumerationDomain name="enum"><Entry value="0" text="Extended (-, =, +)"/>'
                  '<Entry value="1" text="Classic (binary)"/></EnumerationDomain>')
    def SetTable(self, table):
        if self._table != table:
            self._table = int(table)
            self.Modified()

    @smproperty.intvector(name="Manifold", default_values=0)
    @smdomain.xml('<BooleanDomain name="bool"/>')
    def SetManifold(self, manifold):
        if self._manifold != bool(manifold):
            self._manifold = bool(manifold)
            self.Modified()

    @smproperty.intvector(name="KeepComponents", label="Keep Components", default_values=0)
    @smdomain.xml('<BooleanDomain name="bool"/>')
    def SetKeepComponents(self, keep):
        """Image data with Gamma > 0 (snapmc mesh --keep-components): snapping never makes a piece
        of either side vanish or split; the unsnapped surface stays within one voxel."""
        if self._keep_components != bool(keep):
            self._keep_components = bool(keep)
            self.Modified()

    @smproperty.intvector(name="Improve", default_values=0)
    @smdomain.xml('<BooleanDomain name="bool"/>')
    def SetImprove(self, improve):
        """The quality pass (snapmc mesh --improve): smallest angle 20 degrees where it can."""
        if self._improve != bool(improve):
            self._improve = bool(improve)
            self.Modified()

    def _array(self, data):
        info = self.GetInputArrayInformation(0)
        name = info.Get(vtkDataObject.FIELD_NAME()) if info is not None and info.Has(vtkDataObject.FIELD_NAME()) else None
        pd = data.GetPointData()
        arr = pd.GetArray(name) if name else (pd.GetScalars() or (pd.GetArray(0) if pd.GetNumberOfArrays() else None))
        if arr is None:
            raise ValueError(f"SnapMC Contour: no point array {name!r} to contour" if name else
                             "SnapMC Contour: the input has no point array")
        return arr

    def RequestData(self, request, inInfo, outInfo):
        data = vtkDataObject.GetData(inInfo[0])
        output = vtkPolyData.GetData(outInfo)
        if isinstance(data, vtkImageData):
            pts, tris, arrays = contour_image(data, self._array(data), self._isovalues, self._gamma,
                                              TABLES[self._table], self._manifold, self._improve,
                                              self._keep_components)
        elif isinstance(data, vtkUnstructuredGrid):
            if self._table != 0:
                raise ValueError("SnapMC Contour: the classic table applies to image data only")
            if self._keep_components:
                raise ValueError("SnapMC Contour: Keep Components applies to image data only")
            pts, tris, arrays = contour_unstructured(data, self._array(data), self._isovalues, self._gamma,
                                                     self._manifold, self._improve)
        else:
            raise ValueError(f"SnapMC Contour: input {type(data).__name__} is neither image data nor an unstructured grid")
        output.ShallowCopy(_triangles_polydata(pts, tris, arrays))
        return 1
