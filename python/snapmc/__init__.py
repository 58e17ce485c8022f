"""snapmc: extended ('-', '=', '+') isosurface lookup tables for any convex cell and the SnapMC
quality isosurface mesher (Raman & Wenger 2008), from Python.

* :func:`marching_cubes` -- a drop-in for ``skimage.measure.marching_cubes``; ``snap=γ`` for
  SnapMC, ``manifold=True`` for the repair.
* :func:`contour` -- isosurfaces of unstructured meshes (meshio meshes, VTK-style arrays,
  :func:`read_mesh`); :func:`to_meshio` for the result.
* :func:`isotable`, :func:`read_xit`, :func:`cell_names` -- lookup tables.
* :func:`read_volume`, :func:`read_surface`, :func:`write_surface`, :func:`quality` -- files and
  mesh quality, as the ``snapmc`` command line has them.

The compiled core ``snapmc._snapmc`` wires the C++ libraries; nothing is computed in Python but
argument checks and the conventions of scikit-image's interface.
"""

from ._snapmc import FormatError, __version__
from ._marching_cubes import marching_cubes
from ._unstructured import contour, read_mesh, to_meshio, grid_to_meshio, UnstructuredGrid
from ._tables import isotable, read_xit, cell_names, IsoTable, CELL_NAMES
from ._io import read_volume, read_surface, write_surface
from ._quality import quality

__all__ = [
    "marching_cubes", "contour", "read_mesh", "to_meshio", "grid_to_meshio", "UnstructuredGrid",
    "isotable", "read_xit", "cell_names", "IsoTable", "CELL_NAMES",
    "read_volume", "read_surface", "write_surface", "quality", "FormatError", "__version__",
]
