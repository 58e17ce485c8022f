"""snapmc.read_volume / read_surface / write_surface: the CLI's file formats."""

import os

import numpy as np

from . import _snapmc

__all__ = ["read_volume", "read_surface", "write_surface"]


def read_volume(path, *, field=None, dims=None, dtype=None, endian="little", spacing=None, origin=None,
                header_bytes=0):
    """Read a volume in any format ``snapmc mesh`` reads: raw, NRRD (.nrrd, .nhdr), VTK legacy
    STRUCTURED_POINTS (.vtk), VTK XML ImageData (.vti).

    Returns ``(array, spacing, origin)``. The array holds the values in their own dtype (a uint8
    volume stays uint8) without a copy of what was read; it is Fortran-ordered with shape
    ``(nx, ny, nz)``, indexed ``a[x, y, z]`` (the files' x-fastest layout), so
    ``marching_cubes(a, spacing=spacing)`` gives world coordinates (x, y, z) minus ``origin``,
    the CLI's. ``a.T`` is the same data as a C-ordered (z, y, x) array (with ``spacing[::-1]``).

    ``field`` picks a named point array (default: the first scalar one). ``dims`` (nx, ny, nz),
    ``dtype`` ('uint8', 'int16', 'float32', ...; also NRRD spellings), ``endian``, ``spacing``,
    ``origin`` and ``header_bytes`` describe a headerless .raw file; dims and dtype are also read
    from names like ``bonsai_256x256x256_uint8.raw``. Bad files raise :class:`snapmc.FormatError`
    (an OSError and a ValueError) naming the file and the field.
    """
    if dtype is not None and not isinstance(dtype, str):
        dtype = np.dtype(dtype).name
    a, sp, org, _ = _snapmc.read_volume(os.fspath(path), field=field or "",
                                        dims=None if dims is None else tuple(int(d) for d in dims),
                                        dtype=dtype or "", endian=endian,
                                        spacing=None if spacing is None else tuple(float(s) for s in spacing),
                                        origin=None if origin is None else tuple(float(o) for o in origin),
                                        header_bytes=int(header_bytes))
    return a, sp, org


def read_surface(path):
    """Read a triangle surface (.ply .off .obj .stl .vtp; polygons fan-triangulated):
    ``(verts (n, 3) float64, faces (m, 3) int32, normals (n, 3) float32 or None)``."""
    return _snapmc.read_surface(os.fspath(path))


def write_surface(path, verts, faces, normals=None, *, ascii=False):
    """Write a triangle surface by extension: .ply (binary little-endian, or ASCII), .off, .obj,
    .stl (binary, or ASCII), .vtp, through a temporary file renamed into place. ``verts`` (n, 3),
    ``faces`` (m, 3) indices into them, ``normals`` (n, 3) optional (formats that hold them)."""
    _snapmc.write_surface(os.fspath(path), np.asarray(verts), np.asarray(faces),
                          normals=None if normals is None else np.asarray(normals), ascii=bool(ascii))
