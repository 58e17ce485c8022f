"""snapmc.quality: the figures of ``snapmc quality --json``."""

import json
import os

import numpy as np

from . import _snapmc
from ._marching_cubes import _number

__all__ = ["quality"]


def quality(verts, faces, ref=None, *, unit=1.0, samples_per_triangle=10.0):
    """Triangle quality and topology of a surface, as ``snapmc quality --json`` reports it.

    Returns a dict with the keys of that JSON's ``"quality"`` object: points, triangles, edges,
    min/max angle (degrees), edge lengths, areas, radius ratio (2r/R, 1 for an equilateral
    triangle), the two angle histograms, degenerate / duplicate triangles, boundary /
    non-manifold / inconsistent edges, non-manifold vertices, components, Euler characteristic.

    ``ref``: a reference surface, ``(verts, faces)`` or a surface file; adds ``"reference"``:
    ``{"to_reference", "from_reference": {"hausdorff", "mean", "rms", "samples"}, "hausdorff"}``,
    the METRO-style distances of ``--ref``. ``unit`` divides lengths (areas by its square), as
    ``--unit``; ``samples_per_triangle`` as ``--samples-per-triangle``.
    """
    unit = _number(unit, "unit")
    if unit <= 0:
        raise ValueError(f"unit must be a positive length, got {unit}")
    verts, faces = np.asarray(verts), np.asarray(faces)
    q = json.loads(_snapmc.analyze_json(verts, faces, length_unit=unit))
    if ref is not None:
        if isinstance(ref, (str, os.PathLike)):
            rv, rf, _ = _snapmc.read_surface(os.fspath(ref))
        else:
            rv, rf = (np.asarray(a) for a in ref)
        spt = _number(samples_per_triangle, "samples_per_triangle")
        if spt < 0:
            raise ValueError(f"samples_per_triangle must be >= 0, got {spt}")
        for what, v in (("verts", verts), ("ref", rv)):
            if np.asarray(v).size and not np.isfinite(np.asarray(v, dtype=np.float64)).all():
                raise ValueError(f"quality: {what} has NaN or infinite coordinates; reference distances need finite points")
        q["reference"] = _snapmc.reference_distances(verts, faces, rv, rf, length_unit=unit,
                                                     samples_per_triangle=spt)
    return q
