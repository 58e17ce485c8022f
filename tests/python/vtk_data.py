"""VTK objects from snapmc's arrays and back, shared by the ParaView tests (run by pytest and by
pvpython)."""

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonDataModel import vtkImageData


def image_data(volume, spacing, origin, name):
    """vtkImageData over a Fortran-ordered (nx, ny, nz) volume (read_volume's layout)."""
    img = vtkImageData()
    img.SetDimensions(volume.shape)
    img.SetSpacing(spacing)
    img.SetOrigin(origin)
    a = numpy_support.numpy_to_vtk(volume.reshape(-1, order="F"), deep=1)
    a.SetName(name)
    img.GetPointData().SetScalars(a)
    return img


def polydata_arrays(pd):
    """(points, triangles, Isovalue array) of a SnapMC Contour output."""
    pts = numpy_support.vtk_to_numpy(pd.GetPoints().GetData()) if pd.GetNumberOfPoints() else np.zeros((0, 3))
    tris = numpy_support.vtk_to_numpy(pd.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    iso = numpy_support.vtk_to_numpy(pd.GetPointData().GetArray("Isovalue"))
    return pts, tris, iso


def appended(levels, mesh_one):
    """The surfaces mesh_one(level) -> (verts, faces, ...) of all levels appended, as the filter
    appends them."""
    verts, faces, base = [], [], 0
    for lv in levels:
        r = mesh_one(lv)
        verts.append(np.asarray(r[0], dtype=np.float64))
        faces.append(np.asarray(r[1]) + base)
        base += len(r[0])
    return np.concatenate(verts), np.concatenate(faces)
