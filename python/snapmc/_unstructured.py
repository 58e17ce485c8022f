"""snapmc.contour: isosurfaces of unstructured meshes (meshio meshes, VTK-style arrays, files).

The cells go to the library as VTK lists them (``UnstructuredGrid.from_vtk`` converts them with
the .vtu reader's own code), so a mesh contoured here gives the vertices, the triangles and their
orientation that ``snapmc mesh FILE.vtu`` gives for the same cells.
"""

import os

import numpy as np

from . import _snapmc
from ._marching_cubes import _number, _threads, _warn_remaining

__all__ = ["contour", "read_mesh", "to_meshio", "grid_to_meshio", "UnstructuredGrid"]

UnstructuredGrid = _snapmc.UnstructuredGrid

# VTK hexahedron order <-> snapmc's bit order (cells::kHexFromVtk, its own inverse).
_HEX_FROM_VTK = [0, 1, 3, 2, 4, 5, 7, 6]
_FIELD = "snapmc_field"  # the name a field given as an array gets


def read_mesh(path):
    """Read an unstructured mesh (.vtu, .vtk UNSTRUCTURED_GRID, Gmsh .msh 2.2/4.1) with the CLI's
    readers: an :class:`UnstructuredGrid` that :func:`contour` takes as it is (cells in snapmc's
    reference vertex orders; ``grid_to_meshio`` gives VTK orders back). Bad files raise
    :class:`snapmc.FormatError` naming the file and the field."""
    return _snapmc.read_unstructured(os.fspath(path))


def contour(mesh, level, *, field=None, snap=0.0, manifold=False, improve=False, target_angle=None, threads=None,
            table_cache=None):
    """Isosurface of a point field on an unstructured mesh (what ``snapmc mesh FILE`` does).

    Parameters
    ----------
    mesh : meshio.Mesh, UnstructuredGrid, or (points, cell_types, offsets, connectivity)
        A ``meshio.Mesh`` (cell blocks 'tetra', 'hexahedron', 'wedge', 'pyramid', 'penta_prism',
        'hexa_prism', their quadratic variants by their corners, lower-dimensional blocks, which
        are skipped; mixed blocks), an :class:`UnstructuredGrid` from :func:`read_mesh`, or plain
        VTK-style arrays: points (n, 3), cell_types (c,) VTK type ids, offsets (c + 1 prefix sums
        from 0, or c end offsets as in a .vtu), connectivity (VTK vertex orders).
    level : float or sequence of floats
        Isovalue(s); a sequence returns a list of results.
    field : str or (n,) array, optional
        The point field: a name in ``mesh.point_data`` (default: the first field with one
        component, as the CLI picks), or the values themselves (required for plain arrays).
    snap : float in [0, 0.5]
        SnapMC's γ, a fraction of each edge's own length.
    manifold : bool
        Unglue into a 2-manifold and drop pillows (``snapmc mesh --manifold``).
    improve : bool
        Then the quality pass (``snapmc mesh FILE --improve``): flips, moves kept on the field's
        linear interpolant in each tetrahedron (vertices in other cells stay), collapses, toward
        ``target_angle`` (on sliver-rich tetrahedral meshes SnapMC alone leaves about 1 degree).
    target_angle : float, optional
        With ``improve``: the smallest angle to reach, degrees in (0, 60); default 20.
    threads : int, optional
        Worker threads (default all cores); the GIL is released while meshing.
    table_cache : str, optional
        Directory keeping the tables generated for cells without a compiled-in one (hexagonal
        prisms, polyhedra) as .xit (``--table-cache``).

    Returns
    -------
    verts : (V, 3) float64, faces : (F, 3) int32
        Triangles face the side below the level (right-hand rule), as the CLI writes them; the
        vertices are the used mesh points (by id), then the edge crossings (by edge).
    """
    grid, name = _as_grid(mesh, field)
    snap = _number(snap, "snap")
    if target_angle is not None and not improve:
        raise ValueError("target_angle applies with improve=True only")
    target_angle = 20.0 if target_angle is None else _number(target_angle, "target_angle")
    if not 0.0 < target_angle < 60.0:
        raise ValueError(f"target_angle must be in (0, 60) degrees, got {target_angle}")
    threads = _threads(threads)
    levels = [_number(level, "level")] if np.ndim(level) == 0 else [_number(v, "level") for v in level]
    if not levels:
        raise ValueError("level: an empty sequence of isovalues")
    results = []
    for v in levels:
        r = grid.contour(v, field=name, snap=snap, manifold=bool(manifold), improve=bool(improve),
                         target_angle=target_angle, threads=threads,
                         table_cache=os.fspath(table_cache) if table_cache else "")
        if len(r["faces"]) == 0:
            raise RuntimeError(f"No surface found at the given iso value ({v}).")
        if improve:
            _warn_remaining(r["stats"], target_angle)
        results.append((r["points"], r["faces"]))
    return results[0] if np.ndim(level) == 0 else results


def to_meshio(verts, faces, point_data=None):
    """The surface ``(verts, faces)`` as a ``meshio.Mesh`` (one 'triangle' block), e.g. to write
    any format meshio knows: ``snapmc.to_meshio(v, f).write('out.vtu')``."""
    meshio = _meshio()
    return meshio.Mesh(np.asarray(verts), [("triangle", np.asarray(faces))], point_data=point_data or {})


def grid_to_meshio(grid):
    """An :class:`UnstructuredGrid` as a ``meshio.Mesh``: consecutive cells of one type form a
    block, hexahedra go back to VTK's vertex order, the point fields become point_data."""
    meshio = _meshio()
    from meshio._vtk_common import vtk_to_meshio_type  # meshio's own VTK names

    if grid.has_polyhedra:
        raise ValueError("grid_to_meshio: polyhedron cells have no meshio block form here")
    types, offs, conn = np.asarray(grid.cell_types), np.asarray(grid.offsets), np.asarray(grid.connectivity)
    blocks = []
    start = 0
    n = len(types)
    while start < n:
        t = types[start]
        end = start + 1
        while end < n and types[end] == t and offs[end + 1] - offs[end] == offs[start + 1] - offs[start]:
            end += 1
        k = int(offs[start + 1] - offs[start])
        data = conn[offs[start]:offs[end]].reshape(end - start, k)
        if t == 12:
            data = data[:, _HEX_FROM_VTK]
        blocks.append((vtk_to_meshio_type[int(t)], np.array(data)))
        start = end
    return meshio.Mesh(np.array(grid.points), blocks,
                       point_data={k: np.array(v) for k, v in grid.point_data.items()})


def _meshio():
    try:
        import meshio
    except ImportError:
        raise ImportError("this needs meshio (Debian: apt-get install python3-meshio)") from None
    return meshio


def _with_field(points, types, offsets, connectivity, point_data, field, source):
    """A grid from VTK arrays plus the field to contour by name ('' = the first scalar one)."""
    point_data = dict(point_data or {})
    if field is None:
        name = ""
    elif isinstance(field, str):
        if field not in point_data:
            have = ", ".join(repr(k) for k in point_data) or "none"
            raise ValueError(f"field: no point field named {field!r} (point fields: {have})")
        name = field
    else:
        values = np.asarray(field, dtype=np.float64)
        if values.shape != (len(points),):
            raise ValueError(f"field: expected {len(points)} values (one per point), got shape {values.shape}")
        point_data = {_FIELD: values}
        name = _FIELD
    numeric = {k: np.asarray(v) for k, v in point_data.items()}
    numeric = {k: v for k, v in numeric.items() if v.dtype.kind in "iuf" and v.ndim in (1, 2)}
    grid = UnstructuredGrid.from_vtk(np.asarray(points, dtype=np.float64), types, offsets, connectivity,
                                     point_data=numeric, source=source)
    return grid, name


def _as_grid(mesh, field):
    if isinstance(mesh, UnstructuredGrid):
        if field is None or isinstance(field, str):
            return mesh, field or ""
        return mesh.with_field(_FIELD, field), _FIELD  # a field given as values
    if isinstance(mesh, (tuple, list)):
        if len(mesh) != 4:
            raise ValueError("mesh as arrays: (points, cell_types, offsets, connectivity)")
        if field is None or isinstance(field, str):
            raise ValueError("mesh as arrays: give the field's values, field=array (one per point)")
        points, types, offsets, conn = mesh
        return _with_field(points, types, offsets, conn, None, field, "arrays")
    if hasattr(mesh, "cells") and hasattr(mesh, "points"):  # a meshio.Mesh
        return _from_meshio(mesh, field)
    raise ValueError(f"mesh must be a meshio.Mesh, an UnstructuredGrid or (points, cell_types, offsets, "
                     f"connectivity), got {type(mesh).__name__}")


def _from_meshio(mesh, field):
    from meshio._vtk_common import meshio_to_vtk_type

    types, sizes, conn = [], [], []
    for block in mesh.cells:
        if block.type not in meshio_to_vtk_type or block.type == "polyhedron":
            raise ValueError(f"meshio cell block '{block.type}' is not supported (read such files with snapmc.read_mesh)")
        data = np.asarray(block.data)
        if data.ndim != 2:
            raise ValueError(f"meshio cell block '{block.type}': expected a 2-D array of point ids")
        types.append(np.full(len(data), meshio_to_vtk_type[block.type], dtype=np.int64))
        sizes.append(np.full(len(data), data.shape[1], dtype=np.int64))
        conn.append(data.reshape(-1).astype(np.int64))
    if not types:
        raise ValueError("the meshio mesh has no cells")
    types, sizes, conn = np.concatenate(types), np.concatenate(sizes), np.concatenate(conn)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    return _with_field(mesh.points, types, offsets, conn, mesh.point_data, field, "meshio mesh")
