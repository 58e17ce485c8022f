"""snapmc.isotable / read_xit: the lookup tables of ``snapmc table gen|info|verify`` as objects."""

import numbers
import os

import numpy as np

from . import _snapmc
from ._marching_cubes import _threads

__all__ = ["isotable", "read_xit", "cell_names", "IsoTable", "CELL_NAMES"]

IsoTable = _snapmc.IsoTable


def cell_names():
    """The catalogue's cell names: cube, tetrahedron, pyramid, bipyramid, wedge, octahedron,
    pentagonal-prism, hexagonal-prism (``isotable`` also takes 'tet', 'hex', 'prism')."""
    return list(_snapmc.cell_names())


CELL_NAMES = tuple(cell_names())


def isotable(cell="cube", *, vertices=None, labels="ternary", orientation="negative", name=None, threads=None):
    """The isosurface lookup table of a convex cell, built by the exact convex-hull construction
    (``snapmc table gen``).

    Parameters
    ----------
    cell : str
        A catalogue cell (see :func:`cell_names`); ignored when ``vertices`` is given.
    vertices : (n, 3) array-like, optional
        A user's convex cell by its vertices (4 to 12), as ``--cell-file`` reads them: integers,
        or decimals taken exactly as written (Python's shortest repr of a float: 0.866 is
        866/1000), or strings. Rejected (ValueError): duplicates, coplanar points, a point that
        is not a vertex of the hull.
    labels : {'ternary', 'binary'}
        '-', '=', '+' labels (3^n entries, Raman & Wenger's extended table) or classic 2^n.
    orientation : {'negative', 'positive'}
        The side triangle normals face.
    name : str, optional
        The user cell's name (default 'user').

    Returns
    -------
    IsoTable
        ``num_entries``, ``entry(i)`` (the (k, 3) triangles of entry i over iso-vertex ids),
        ``entry_labels(i)``, ``iso_vertices`` (('vertex', i) or ('edge', e) per id), ``triangles``
        and ``offsets`` (all entries), the cell (``cell_name``, ``cell_vertices`` as exact doubled
        integers, ``cell_edges``, ``cell_facets``), ``verify()`` and ``write_xit(path)``.
    """
    threads = _threads(threads)
    if vertices is None:
        if not isinstance(cell, str):
            raise ValueError(f"cell must be a catalogue name ({', '.join(CELL_NAMES)}), got {cell!r}")
        return _snapmc.generate_catalogue_table(cell, labels=labels, orientation=orientation, threads=threads)
    rows = [list(r) for r in (vertices.tolist() if isinstance(vertices, np.ndarray) else vertices)]
    if any(len(r) != 3 for r in rows):
        raise ValueError("vertices must be an (n, 3) array of coordinates")
    coords = [[_decimal(x) for x in r] for r in rows]
    return _snapmc.generate_user_table(name or "user", coords, labels=labels, orientation=orientation,
                                       threads=threads)


def read_xit(path):
    """An :class:`IsoTable` from a ``.xit`` file (the IJK layout, versions 1 and 2, BASE3 and
    BINARY). Bad files raise :class:`snapmc.FormatError` naming the line and element."""
    return _snapmc.read_xit(os.fspath(path))


def _decimal(x):
    """A coordinate as the exact decimal text the library parses."""
    if isinstance(x, str):
        return x
    if isinstance(x, (bool, np.bool_)):
        raise ValueError(f"vertices: {x!r} is not a coordinate")
    if isinstance(x, (numbers.Integral, np.integer)):
        return str(int(x))
    if isinstance(x, (numbers.Real, np.floating)):
        return repr(float(x))
    raise ValueError(f"vertices: {x!r} is not a coordinate")
