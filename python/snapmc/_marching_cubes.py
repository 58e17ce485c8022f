"""snapmc.marching_cubes: a drop-in for scikit-image's ``skimage.measure.marching_cubes``.

The meshing is the C++ library's (``_snapmc.mesh_array`` -> ``mesher::mesh_grid``); this module
only checks the arguments as scikit-image 0.19 does, picks the table, and asks for the output in
scikit-image's conventions (axis order, dtypes, winding).
"""

import numbers
import warnings

import numpy as np

from . import _snapmc

__all__ = ["marching_cubes"]

# method -> table. 'lewiner' and 'lorensen' are scikit-image's names, accepted so that scripts
# keep working: 'lewiner' is its default (a topologically consistent surface), which snapmc's
# extended table also gives (see the differences in the docstring); 'lorensen' is plain Marching
# Cubes, snapmc's 'classic'. '_lorensen' is scikit-image 0.19's old copy of the latter.
_METHODS = {
    "extended": "extended",
    "lewiner": "extended",
    "classic": "classic",
    "lorensen": "classic",
    "_lorensen": "classic",
}


def marching_cubes(volume, level=None, *, spacing=(1.0, 1.0, 1.0), gradient_direction="descent",
                   step_size=1, allow_degenerate=True, method="extended", mask=None, snap=0.0,
                   manifold=False, keep_components=False, improve=False, target_angle=None, threads=None):
    """Isosurface of a 3-D array, like ``skimage.measure.marching_cubes`` (scikit-image 0.19).

    Swap ``from skimage.measure import marching_cubes`` for ``from snapmc import marching_cubes``
    and keep the rest of the script: the arguments mean the same, the output has the same shapes,
    dtypes, coordinate convention and face orientation.

    Parameters
    ----------
    volume : (M, N, P) ndarray
        The scalar field. Used in place in its own dtype (int8, uint8, int16, uint16, int32,
        uint32, int64, uint64, float32, float64; bool is read as uint8; float16 is converted to
        float32), C- or Fortran-ordered without a copy; any other view (non-contiguous, foreign
        byte order) is copied once.
    level : float or sequence of floats, optional
        Isovalue; default ``(min + max) / 2`` of the finite values. Must lie within the data range
        (``ValueError`` otherwise, as in scikit-image). A list, tuple or array of several values
        returns a list with one ``(verts, faces, normals, values)`` tuple per value (a one-element
        array is one value, as ``float(level)`` takes it in scikit-image).
    spacing : 3 floats
        Voxel spacing along array axes 0, 1, 2.
    gradient_direction : {'descent', 'ascent'}
        'descent' (object greater than exterior) or 'ascent': the same triangle winding as
        scikit-image (right-hand normals toward the greater values for 'descent').
    step_size : int
        Mesh every ``step_size``-th sample along each axis: the result is that of
        ``volume[::s, ::s, ::s]`` with spacing ``s * spacing``, as scikit-image computes it.
    allow_degenerate : bool
        False removes faces with two corners at the same (float32) position and merges those
        corners, as scikit-image does (faces are then int64, verts float32). The extended table
        and SnapMC never make degenerate triangles; 'classic' does at ties.
    method : {'extended', 'classic', 'lewiner', 'lorensen'} or IsoTable
        'extended' (default): the '-', '=', '+' table of Raman & Wenger: at ties (values equal
        to the level) no degenerate triangle. 'classic': Marching Cubes with the binary table
        (a value equal to the level counts as above it). 'lewiner' is accepted as 'extended' and
        'lorensen' as 'classic' (see Notes). A cube ``IsoTable`` (e.g. ``read_xit(...)``) is used
        as given.
    mask : (M, N, P) bool array, optional
        As in scikit-image: the cell with lowest corner ``(i, j, k)`` is meshed only where
        ``mask[i + s, j + s, k + s]`` is True (s = step_size); the surface is open elsewhere.
    snap : float in [0, 0.5]
        SnapMC's γ (needs the extended table): vertices closer than γ·(edge length) to a grid
        vertex snap onto it; triangle angles and edge lengths then obey the paper's bounds.
    manifold : bool
        Unglue what snapping glued into a combinatorial 2-manifold and drop zero-volume pillows
        (``snapmc mesh --manifold``).
    keep_components : bool
        With ``snap > 0``: snapping never makes a component of the region above the level (or
        of the one below) vanish or split (``snapmc mesh --keep-components``). SnapMC alone
        drops every piece thinner than about ``2 * snap`` voxels; with this the unsnapped
        surface stays within one voxel (the smallest spacing) of the output, and the paper's
        angle bounds hold. With ``improve`` the pass keeps it within that voxel too. Not with
        ``mask``.
    improve : bool
        Then the quality pass (``snapmc mesh --improve``): edge flips, vertex moves kept on the
        data's trilinear interpolant, collapses, until every triangle's smallest angle is at least
        ``target_angle`` where the pass can do it (``snap=0.3, manifold=True, improve=True`` is
        the surface for a solver). Not with ``mask``. The normals of moved vertices are the
        interpolant's gradient at their new place; values follow their vertices.
    target_angle : float, optional
        With ``improve``: the smallest angle to reach, degrees in (0, 60); default 20.
    threads : int, optional
        Worker threads; default all cores. The GIL is released while meshing.

    Returns
    -------
    verts : (V, 3) float32 array (float64 when spacing is not (1, 1, 1), as in scikit-image)
        Coordinates along array axes 0, 1, 2, times spacing.
    faces : (F, 3) int32 array (int64 with allow_degenerate=False)
    normals : (V, 3) float32 array
        Unit normals from the data's gradient, toward the lower values.
    values : (V,) float32 array
        scikit-image's measure of the data near each vertex: the largest ``max - min`` of the
        corner values over the cells around the vertex.

    Raises
    ------
    ValueError
        For every argument scikit-image rejects, and for those snapmc cannot honour.
    RuntimeError
        When there is no surface at the level ('No surface found at the given iso value.').

    Notes
    -----
    Differences from scikit-image's default (Lewiner) method, all by design:

    * Ambiguous faces (two diagonal corners above the level, two below) are resolved by the
      convex hull of the corners above (the '+' corners are joined); Lewiner resolves them by the
      trilinear interpolant, and for some ambiguous cells adds a vertex inside the cell. Every
      snapmc vertex lies on a grid edge (or, at ties and with snapping, on a grid vertex).
    * At ties snapmc places a vertex on the grid vertex once ('=' label) and makes no degenerate
      triangle; scikit-image counts the tie as below the level and makes zero-area triangles.
    * Normals are the gradient in world coordinates (spacing taken into account); scikit-image
      0.19 uses index coordinates, which differ when the spacing is anisotropic.
    * The default level and the range check use the data in its own dtype (scikit-image converts
      to float32 first); NaN and infinite values are left out, and cells touching them are not
      meshed.
    * ``values`` is computed in double from the data's own type.
    """
    if not isinstance(volume, np.ndarray) or volume.ndim != 3:
        raise ValueError("Input volume should be a 3D numpy array.")
    if min(volume.shape) < 2:
        raise ValueError("Input array must be at least 2x2x2.")
    table = _table(method)
    snap = _number(snap, "snap")
    if not 0.0 <= snap <= 0.5:
        raise ValueError(f"snap must be in [0, 0.5], got {snap}")
    if target_angle is not None and not improve:
        raise ValueError("target_angle applies with improve=True only")
    target_angle = 20.0 if target_angle is None else _number(target_angle, "target_angle")
    if not 0.0 < target_angle < 60.0:
        raise ValueError(f"target_angle must be in (0, 60) degrees, got {target_angle}")
    if improve and mask is not None:
        raise ValueError("improve cannot be combined with mask (the pass may move a vertex into a cell the mask leaves out)")
    if keep_components and not snap > 0:
        raise ValueError("keep_components applies with snap > 0 only (without snapping no component is lost)")
    if keep_components and mask is not None:
        raise ValueError("keep_components cannot be combined with mask (it needs the whole grid)")
    if snap > 0 and isinstance(table, str) and table == "classic":
        raise ValueError("snap needs the extended table ('=' labels); it cannot be combined with "
                         f"method={method!r}")
    if gradient_direction == "descent":
        faces_toward = "positive"
    elif gradient_direction == "ascent":
        faces_toward = "negative"
    else:
        raise ValueError(f"Incorrect input {gradient_direction} in `gradient_direction`, see docstring.")
    spacing = _spacing(spacing)
    step_size = int(step_size)
    if step_size < 1:
        raise ValueError("step_size must be at least one.")
    threads = _threads(threads)
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != volume.shape:
            raise ValueError("volume and mask must have the same shape.")
    values = _as_volume(volume)
    lo, hi = _finite_range(values, threads)
    if level is None:
        levels, single = [0.5 * (lo + hi)], True
    elif np.ndim(level) == 0 or (isinstance(level, np.ndarray) and level.size == 1):  # float(level), as scikit-image
        level = level.reshape(()) if isinstance(level, np.ndarray) else level
        levels, single = [_number(level, "level")], True
    else:
        levels, single = [_number(v, "level") for v in level], False
        if not levels:
            raise ValueError("level: an empty sequence of isovalues")
    for v in levels:
        if not lo <= v <= hi:
            raise ValueError("Surface level must be within volume data range.")
    s = step_size
    if s > 1:  # scikit-image's cubes of side s are the cells of the subsampled grid
        order = "F" if values.flags.f_contiguous and not values.flags.c_contiguous else "C"
        values = np.array(values[::s, ::s, ::s], order=order)
        spacing_used = tuple(s * x for x in spacing)
    else:
        spacing_used = spacing
    cell_mask = None
    if mask is not None:  # scikit-image meshes a cell where the mask is True at its upper corner
        m = mask if mask.dtype == np.bool_ else mask.astype(bool)
        cell_mask = m.view(np.uint8)[s::s, s::s, s::s]
    # scikit-image: float32 vertices times a float64 spacing give float64, unless (1, 1, 1);
    # allow_degenerate=False converts back to float32.
    points_dtype = "float32" if np.array_equal(spacing, (1, 1, 1)) or not allow_degenerate else "float64"
    results = []
    for v in levels:
        r = _snapmc.mesh_array(values, v, spacing=spacing_used, table=table, snap=snap,
                               cell_mask=cell_mask, normals=True, vertex_values=True,
                               manifold=bool(manifold), keep_components=bool(keep_components),
                               improve=bool(improve), target_angle=target_angle,
                               points_dtype=points_dtype,
                               faces_toward=faces_toward, threads=threads)
        if len(r["points"]) == 0:
            raise RuntimeError("No surface found at the given iso value.")
        if improve:
            _warn_remaining(r["stats"], target_angle)
        out = (r["points"], r["faces"], r["normals"], r["values"])
        if not allow_degenerate:
            out = _remove_degenerate_faces(*out)
        results.append(out)
    return results[0] if single else results


def _warn_remaining(stats, target_angle):
    """As ``snapmc mesh --improve`` warns: the pass never gives up silently."""
    left = stats.get("improve_remaining_below_target", 0)
    if left:
        warnings.warn(f"improve: {left} triangle{'' if left == 1 else 's'} still below {target_angle:g} deg "
                      f"(min angle {stats['improve_min_angle_after_deg']:.2f} deg)", RuntimeWarning, stacklevel=3)


def _table(method):
    if isinstance(method, _snapmc.IsoTable):
        return method
    if isinstance(method, str) and method in _METHODS:
        return _METHODS[method]
    raise ValueError(f"method should be one of {', '.join(repr(m) for m in _METHODS)} or a cube IsoTable, "
                     f"got {method!r}")


def _number(x, what):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (numbers.Real, np.integer, np.floating)):
        if not (isinstance(x, np.ndarray) and x.ndim == 0):
            raise ValueError(f"{what} must be a real number, got {x!r}")
    v = float(x)
    if not np.isfinite(v):
        raise ValueError(f"{what} must be finite, got {v}")
    return v


def _spacing(spacing):
    try:
        sp = tuple(float(x) for x in spacing)
    except (TypeError, ValueError):
        raise ValueError("`spacing` must consist of three floats.") from None
    if len(sp) != 3:
        raise ValueError("`spacing` must consist of three floats.")
    if not all(np.isfinite(x) and x > 0 for x in sp):
        raise ValueError(f"spacing must be positive and finite, got {sp}")
    return sp


def _threads(threads):
    if threads is None:
        return 0
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (numbers.Integral, np.integer)) or threads < 1:
        raise ValueError(f"threads must be a positive integer or None (all cores), got {threads!r}")
    return int(threads)


def _as_volume(a):
    """The array the library reads: in place when it can be, else copied once."""
    dt = a.dtype
    if dt == np.bool_:
        a = a.view(np.uint8)
    elif dt.kind == "f" and dt.itemsize < 4:
        a = a.astype(np.float32)
    elif dt.kind == "f" and dt.itemsize > 8:
        a = a.astype(np.float64)
    elif dt.kind not in "iuf":
        raise ValueError(f"the volume's dtype {dt} is not a real number type (int8 ... uint64, float32, float64)")
    if not a.dtype.isnative:
        a = a.astype(a.dtype.newbyteorder("="))
    if not (a.flags.c_contiguous or a.flags.f_contiguous):
        a = np.ascontiguousarray(a)
    return a


def _finite_range(a, threads):
    r = _snapmc.value_range(a, threads=threads)
    if r is None:
        raise ValueError("the volume has no finite value")
    return r


def _remove_degenerate_faces(verts, faces, normals, values):
    """scikit-image's allow_degenerate=False: faces with two corners at the same float32 position
    go, and such corners merge into the smallest index among them; faces come back as int64."""
    v = verts.astype(np.float32, copy=False)
    f = faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    ab, ac, bc = (a == b).all(axis=1), (a == c).all(axis=1), (b == c).all(axis=1)
    bad = ab | ac | bc
    if not bad.any():
        return v, f.astype(np.int64), normals, values
    pairs = np.concatenate([f[ab][:, [0, 1]], f[ac][:, [0, 2]], f[bc][:, [1, 2]]]).astype(np.int64)
    joined = np.unique(pairs)
    _, group = np.unique(v[joined], axis=0, return_inverse=True)
    group = group.reshape(-1)
    first = np.full(group.max() + 1, len(v), dtype=np.int64)
    np.minimum.at(first, group, joined)
    vmap = np.arange(len(v), dtype=np.int64)
    vmap[joined] = first[group]
    keep = vmap == np.arange(len(v))
    new_id = np.cumsum(keep) - 1
    return v[keep], new_id[vmap[f[~bad]]], normals[keep], values[keep]
