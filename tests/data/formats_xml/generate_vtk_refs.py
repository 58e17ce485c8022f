# Regenerates the small reference files beside this script, written by VTK itself (VTK 9.1):
#   python3 generate_vtk_refs.py   (needs the `vtk` Python module)
import vtk, os
out = os.path.dirname(os.path.abspath(__file__))

# ---------------- ImageData -----------------
img = vtk.vtkImageData()
img.SetExtent(2, 6, 0, 3, 1, 3)
img.SetOrigin(0.5, -1.0, 2.0)
img.SetSpacing(0.1, 0.2, 0.3)
dens = vtk.vtkShortArray(); dens.SetName("density")
temp = vtk.vtkFloatArray(); temp.SetName("temp")
grad = vtk.vtkDoubleArray(); grad.SetName("grad"); grad.SetNumberOfComponents(3)
for k in range(1, 4):
    for j in range(0, 4):
        for i in range(2, 7):
            dens.InsertNextValue(i * 7 - j * 13 + k * 101 - 200)
            temp.InsertNextValue(0.5 * i + 0.25 * j * k)
            grad.InsertNextTuple3(i, j, k)
pd = img.GetPointData()
pd.AddArray(dens); pd.AddArray(grad); pd.AddArray(temp)
pd.SetActiveScalars("temp")

def wimg(name, mode, header64, comp, encode=True, big=False):
    w = vtk.vtkXMLImageDataWriter()
    w.SetFileName(os.path.join(out, name)); w.SetInputData(img)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    if header64: w.SetHeaderTypeToUInt64()
    else: w.SetHeaderTypeToUInt32()
    if comp: w.SetCompressorTypeToZLib(); w.SetBlockSize(64)
    else: w.SetCompressorTypeToNone()
    w.SetEncodeAppendedData(1 if encode else 0)
    if big: w.SetByteOrderToBigEndian()
    else: w.SetByteOrderToLittleEndian()
    assert w.Write() == 1

wimg("vti_ascii.vti", "ascii", True, False)
wimg("vti_binary_u32.vti", "binary", False, False)
wimg("vti_binary_u64_zlib.vti", "binary", True, True)
wimg("vti_appended_raw_u64.vti", "appended", True, False, encode=False)
wimg("vti_appended_b64_zlib_u32.vti", "appended", False, True, encode=True)
wimg("vti_appended_raw_zlib_be.vti", "appended", True, True, encode=False, big=True)
wimg("vti_appended_raw_be_u32.vti", "appended", False, False, encode=False, big=True)

# ---------------- UnstructuredGrid -----------------
pts = vtk.vtkPoints(); pts.SetDataTypeToDouble()
def P(x, y, z): return pts.InsertNextPoint(x, y, z)
ug = vtk.vtkUnstructuredGrid()
def cell(t, ids):
    l = vtk.vtkIdList()
    for q in ids: l.InsertNextId(q)
    ug.InsertNextCell(t, l)
# hexahedron (VTK order) on [0,1]^3
h = [P(0,0,0), P(1,0,0), P(1,1,0), P(0,1,0), P(0,0,1), P(1,0,1), P(1,1,1), P(0,1,1)]
# voxel (bit order) on [2,3]x[0,1]x[0,1]
v = [P(2 + (b & 1), (b >> 1) & 1, (b >> 2) & 1) for b in range(8)]
t = [P(4,0,0), P(5,0,0), P(4,1,0), P(4,0,1)]
wd = [P(6,0,0), P(7,0,0), P(6,1,0), P(6,0,1), P(7,0,1), P(6,1,1)]
py = [P(8,0,0), P(9,0,0), P(9,1,0), P(8,1,0), P(8.5,0.5,1)]
qt = [P(10,0,0), P(11,0,0), P(10,1,0), P(10,0,1), P(10.5,0,0), P(10.5,0.5,0), P(10,0.5,0), P(10,0,0.5), P(10.5,0,0.5), P(10,0.5,0.5)]
tri = [P(12,0,0), P(13,0,0), P(12,1,0)]
ug.SetPoints(pts)
cell(vtk.VTK_HEXAHEDRON, h)
cell(vtk.VTK_VOXEL, v)
cell(vtk.VTK_TETRA, t)
cell(vtk.VTK_WEDGE, wd)
cell(vtk.VTK_PYRAMID, py)
cell(vtk.VTK_QUADRATIC_TETRA, qt)
# polyhedron: the hexahedron's corners again, as a face stream
hf = [[0,3,2,1], [4,5,6,7], [0,1,5,4], [1,2,6,5], [2,3,7,6], [3,0,4,7]]
stream = [len(hf)]
for f in hf:
    stream.append(len(f)); stream.extend(h[q] for q in f)
cell(vtk.VTK_POLYHEDRON, stream)
cell(vtk.VTK_TRIANGLE, tri)
f = vtk.vtkDoubleArray(); f.SetName("f")
vec = vtk.vtkFloatArray(); vec.SetName("vec"); vec.SetNumberOfComponents(3)
for p in range(pts.GetNumberOfPoints()):
    x, y, z = pts.GetPoint(p)
    f.InsertNextValue(x + 2 * y + 3 * z); vec.InsertNextTuple3(x, y, z)
ug.GetPointData().AddArray(f); ug.GetPointData().AddArray(vec)
cid = vtk.vtkIntArray(); cid.SetName("cid")
for c in range(ug.GetNumberOfCells()): cid.InsertNextValue(c)
ug.GetCellData().AddArray(cid)

def wug(name, mode, header64, comp, id64, encode=False):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetFileName(os.path.join(out, name)); w.SetInputData(ug)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    if header64: w.SetHeaderTypeToUInt64()
    else: w.SetHeaderTypeToUInt32()
    if id64: w.SetIdTypeToInt64()
    else: w.SetIdTypeToInt32()
    if comp: w.SetCompressorTypeToZLib(); w.SetBlockSize(128)
    else: w.SetCompressorTypeToNone()
    w.SetEncodeAppendedData(1 if encode else 0)
    assert w.Write() == 1

wug("vtu_ascii.vtu", "ascii", True, False, True)
wug("vtu_binary_zlib_i32.vtu", "binary", False, True, False)
wug("vtu_appended_raw_i64.vtu", "appended", True, False, True)

# ---------------- PolyData -----------------
pp = vtk.vtkPoints(); pp.SetDataTypeToFloat()
for q in [(0,0,0), (1,0,0), (0,1,0), (1,1,0), (2,0.5,0), (3,0,0), (3,1,0)]: pp.InsertNextPoint(q)
poly = vtk.vtkPolyData(); poly.SetPoints(pp)
polys = vtk.vtkCellArray()
polys.InsertNextCell(3); [polys.InsertCellPoint(q) for q in (0, 1, 2)]
polys.InsertNextCell(4); [polys.InsertCellPoint(q) for q in (1, 4, 3, 2)]
poly.SetPolys(polys)
strips = vtk.vtkCellArray()
strips.InsertNextCell(4); [strips.InsertCellPoint(q) for q in (4, 5, 3, 6)]
poly.SetStrips(strips)
lines = vtk.vtkCellArray()
lines.InsertNextCell(2); lines.InsertCellPoint(0); lines.InsertCellPoint(6)
poly.SetLines(lines)
nrm = vtk.vtkFloatArray(); nrm.SetName("Normals"); nrm.SetNumberOfComponents(3)
for q in range(7): nrm.InsertNextTuple3(0, 0, 1)
poly.GetPointData().SetNormals(nrm)

def wpd(name, mode):
    w = vtk.vtkXMLPolyDataWriter()
    w.SetFileName(os.path.join(out, name)); w.SetInputData(poly)
    {"ascii": w.SetDataModeToAscii, "appended": w.SetDataModeToAppended}[mode]()
    assert w.Write() == 1

wpd("vtp_vtk_ascii.vtp", "ascii")
wpd("vtp_vtk_appended_zlib.vtp", "appended")
print("ok")
