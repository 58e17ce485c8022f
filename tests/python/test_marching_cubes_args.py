"""snapmc.marching_cubes: every argument, every dtype and memory order, the bad-argument matrix,
zero-copy input, and agreement with the CLI (`snapmc mesh`) on the same volume."""

import os
import tracemalloc

import warnings

import numpy as np
import pytest

import snapmc
from snapmc import _snapmc
from conftest import (cli, data, degenerate_count, raw_volume, run_cli, signed_volume,  # noqa: F401
                      smooth_field)


def canonical(verts, faces, decimals=5):
    """A mesh as a set of oriented triangles of rounded corner positions (vertex order aside)."""
    v = np.round(np.asarray(verts, dtype=np.float64), decimals)
    tris = v[np.asarray(faces)]
    out = set()
    for t in tris:
        t = [tuple(p) for p in t]
        k = min(range(3), key=lambda i: t[i])
        out.add(tuple(t[k:] + t[:k]))
    return out


@pytest.fixture(scope="module")
def fuel():
    return raw_volume("fuel")


# ---- volume dtypes and memory orders


INT_VOLUME = np.random.default_rng(1).integers(0, 6, size=(13, 11, 9))


@pytest.mark.parametrize("dtype", ["int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64",
                                   "float32", "float64", "bool", "float16"])
def test_every_dtype_gives_the_same_surface(dtype):
    ref = snapmc.marching_cubes(INT_VOLUME.astype(np.float64), 2.5 if dtype != "bool" else 0.5)
    vol = INT_VOLUME.astype(dtype) if dtype != "bool" else INT_VOLUME > 2
    if dtype == "bool":
        ref = snapmc.marching_cubes((INT_VOLUME > 2).astype(np.float64), 0.5)
    got = snapmc.marching_cubes(vol, 2.5 if dtype != "bool" else 0.5)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("make", [
    lambda a: np.asfortranarray(a),
    lambda a: a[:, ::2, :],                     # not contiguous: copied once
    lambda a: a[::-1, :, :],                    # negative strides
    lambda a: a.astype(a.dtype.newbyteorder(">")),  # foreign byte order
    lambda a: np.asfortranarray(a)[:, 1:, :],   # a non-contiguous view of a Fortran array
])
def test_memory_orders_give_the_same_surface(make):
    base = smooth_field((17, 19, 15), seed=3)
    view = make(base)
    ref = snapmc.marching_cubes(np.ascontiguousarray(view), 0.3)
    got = snapmc.marching_cubes(view, 0.3)
    if got_same_layout(view):  # read through the same x-fastest layout: the same triangles
        assert canonical(*ref[:2]) == canonical(*got[:2])
    # a Fortran array is the grid with x along axis 0: the same vertices, and the same surface
    # (quads of the table, planar in the reference cube, may be split along the other diagonal: a
    # fan from the smallest (z, y, x) corner; at interpolated positions that moves the surface a little)
    np.testing.assert_array_equal(np.unique(ref[0], axis=0), np.unique(got[0], axis=0))
    assert len(ref[1]) == len(got[1])
    assert abs(signed_volume(*ref[:2]) - signed_volume(*got[:2])) < 1e-2 * abs(signed_volume(*ref[:2]))


def got_same_layout(view):
    v = view if view.flags.c_contiguous or view.flags.f_contiguous else np.ascontiguousarray(view)
    return v.flags.c_contiguous


def test_contiguous_input_is_not_copied():
    vol = smooth_field((64, 64, 64), seed=2)  # 2 MiB of float64
    for a in (vol, np.asfortranarray(vol)):
        tracemalloc.start()
        snapmc.marching_cubes(a, 0.3)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert peak < vol.nbytes / 4, f"{peak} bytes allocated through NumPy for a {vol.nbytes}-byte volume"
    tracemalloc.start()  # the check can fail: a strided view is copied, and it shows
    snapmc.marching_cubes(vol[:, :, ::2], 0.3)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak >= vol.nbytes / 2


# ---- arguments


def test_level_default_and_list(fuel):
    a = snapmc.marching_cubes(fuel)
    b = snapmc.marching_cubes(fuel, 0.5 * (int(fuel.min()) + int(fuel.max())))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    several = snapmc.marching_cubes(fuel, [30.5, 80.5])
    assert isinstance(several, list) and len(several) == 2
    for lv, r in zip([30.5, 80.5], several):
        for x, y in zip(r, snapmc.marching_cubes(fuel, lv)):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(snapmc.marching_cubes(fuel, np.float32(80.5))[0], several[1][0])
    # a one-element array is one level (scikit-image takes float(level)); a list of one is a list
    np.testing.assert_array_equal(snapmc.marching_cubes(fuel, np.array([80.5]))[0], several[1][0])
    assert len(snapmc.marching_cubes(fuel, [80.5])) == 1
    assert len(snapmc.marching_cubes(fuel, np.array([30.5, 80.5]))) == 2


def test_default_level_ignores_nan():
    vol = smooth_field((12, 13, 14), seed=5)
    vol[3, 4, 5] = np.nan
    vol[0, 0, 0] = np.inf
    finite = vol[np.isfinite(vol)]
    a = snapmc.marching_cubes(vol)
    b = snapmc.marching_cubes(vol, 0.5 * (finite.min() + finite.max()))
    np.testing.assert_array_equal(a[0], b[0])
    assert np.isfinite(a[0]).all()


def test_spacing_scales_the_vertices(fuel):
    v1 = snapmc.marching_cubes(fuel, 80.5)[0]
    v2, f2, _, _ = snapmc.marching_cubes(fuel, 80.5, spacing=(0.5, 2.0, 3.0))
    assert v2.dtype == np.float64
    np.testing.assert_allclose(v2, v1 * np.array([0.5, 2.0, 3.0]), rtol=1e-6, atol=1e-4)


def test_gradient_direction_flips_the_faces(fuel):
    d = snapmc.marching_cubes(fuel, 80.5, gradient_direction="descent")
    a = snapmc.marching_cubes(fuel, 80.5, gradient_direction="ascent")
    np.testing.assert_array_equal(d[0], a[0])
    np.testing.assert_array_equal(d[1], a[1][:, [0, 2, 1]])
    np.testing.assert_array_equal(d[2], a[2])  # normals point to the lower values either way
    # fuel's object is brighter than its exterior: 'descent' gives a negative signed volume, as
    # scikit-image's left-hand rule does
    assert signed_volume(*d[:2]) < 0 < signed_volume(*a[:2])


def test_step_size_is_the_subsampled_volume(fuel):
    for s in (2, 3, 5):
        a = snapmc.marching_cubes(fuel, 80.5, step_size=s)
        b = snapmc.marching_cubes(np.ascontiguousarray(fuel[::s, ::s, ::s]), 80.5, spacing=(s, s, s))
        np.testing.assert_allclose(a[0], b[0], atol=1e-5)
        np.testing.assert_array_equal(a[1], b[1])
    with pytest.raises(RuntimeError, match="No surface"):
        snapmc.marching_cubes(fuel, 80.5, step_size=64)  # no cell left


def test_allow_degenerate_false(fuel):
    v, f, n, val = snapmc.marching_cubes(fuel, 80, method="classic")
    assert degenerate_count(v, f) > 0
    v2, f2, n2, val2 = snapmc.marching_cubes(fuel, 80, method="classic", allow_degenerate=False)
    assert f2.dtype == np.int64 and v2.dtype == np.float32
    a, b, c = v2[f2[:, 0]], v2[f2[:, 1]], v2[f2[:, 2]]
    assert not ((a == b).all(1) | (a == c).all(1) | (b == c).all(1)).any()
    assert len(v2) < len(v) and len(n2) == len(v2) == len(val2)
    assert f2.max() < len(v2)
    # the extended table has nothing to remove
    e = snapmc.marching_cubes(fuel, 80)
    e2 = snapmc.marching_cubes(fuel, 80, allow_degenerate=False)
    np.testing.assert_array_equal(e[0], e2[0])
    np.testing.assert_array_equal(e[1], e2[1])


def test_methods_and_tables(fuel, tmp_path):
    ext = snapmc.marching_cubes(fuel, 80)
    for x, y in zip(ext, snapmc.marching_cubes(fuel, 80, method="lewiner")):
        np.testing.assert_array_equal(x, y)
    cls = snapmc.marching_cubes(fuel, 80, method="classic")
    for x, y in zip(cls, snapmc.marching_cubes(fuel, 80, method="lorensen")):
        np.testing.assert_array_equal(x, y)
    assert len(cls[1]) != len(ext[1])
    snapmc.isotable("cube").write_xit(tmp_path / "cube.xit")
    for x, y in zip(ext, snapmc.marching_cubes(fuel, 80, method=snapmc.read_xit(tmp_path / "cube.xit"))):
        np.testing.assert_array_equal(x, y)
    # a table oriented toward '+' gives the same surface, wound and with normals as asked
    for order in ("C", "F"):
        vol = np.asarray(fuel, order=order)
        for direction in ("descent", "ascent"):
            a = snapmc.marching_cubes(vol, 80, gradient_direction=direction)
            b = snapmc.marching_cubes(vol, 80, gradient_direction=direction,
                                      method=snapmc.isotable("cube", orientation="positive"))
            np.testing.assert_array_equal(a[0], b[0])
            assert canonical(*a[:2]) == canonical(*b[:2])
            np.testing.assert_array_equal(a[2], b[2])


def test_mask_semantics():
    vol = smooth_field((14, 15, 16), seed=8)
    full = snapmc.marching_cubes(vol, 0.3)
    ones = snapmc.marching_cubes(vol, 0.3, mask=np.ones(vol.shape, dtype=bool))
    for x, y in zip(full, ones):
        np.testing.assert_array_equal(x, y)
    as_int = snapmc.marching_cubes(vol, 0.3, mask=np.ones(vol.shape, dtype=np.int32))
    np.testing.assert_array_equal(full[0], as_int[0])
    with pytest.raises(RuntimeError, match="No surface"):
        snapmc.marching_cubes(vol, 0.3, mask=np.zeros(vol.shape, dtype=bool))
    # a cell is meshed where the mask holds at its upper corner: a mask true only on index 0
    # along axis 0 keeps no cell
    m = np.zeros(vol.shape, dtype=bool)
    m[0] = True
    with pytest.raises(RuntimeError):
        snapmc.marching_cubes(vol, 0.3, mask=m)
    m = np.zeros(vol.shape, dtype=bool)
    m[1:] = True
    np.testing.assert_array_equal(snapmc.marching_cubes(vol, 0.3, mask=m)[0], full[0])
    # a Fortran-ordered mask with a C-ordered volume (copied into the volume's layout)
    half = np.zeros(vol.shape, dtype=bool)
    half[:, :8] = True
    a = snapmc.marching_cubes(vol, 0.3, mask=half)
    b = snapmc.marching_cubes(vol, 0.3, mask=np.asfortranarray(half))
    np.testing.assert_array_equal(a[0], b[0])
    assert 0 < len(a[0]) < len(full[0])


def test_snap_and_manifold():
    ml = raw_volume("ml8")
    v, f, n, val = snapmc.marching_cubes(ml, 128, snap=0.3)
    q = snapmc.quality(v, f)
    assert q["degenerate_triangles"] == 0 and q["min_angle_deg"] > 12.7
    assert q["non_manifold_edges"] > 0
    vm, fm, nm, valm = snapmc.marching_cubes(ml, 128, snap=0.3, manifold=True)
    qm = snapmc.quality(vm, fm)
    assert qm["non_manifold_edges"] == 0 and qm["non_manifold_vertices"] == 0
    assert len(nm) == len(vm) == len(valm)


def trilinear(f, spacing, p):
    """The trilinear interpolant of array f (axes 0, 1, 2, unit origin 0) at points p (n, 3)."""
    x = p / np.asarray(spacing)
    i = np.clip(np.floor(x).astype(int), 0, np.array(f.shape) - 2)
    t = x - i
    out = np.zeros(len(p))
    for c in range(8):
        d = np.array([(c >> k) & 1 for k in range(3)])
        w = np.prod(np.where(d, t, 1 - t), axis=1)
        out += w * f[i[:, 0] + d[0], i[:, 1] + d[1], i[:, 2] + d[2]]
    return out


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_improve_reaches_the_target_on_the_interpolant(seed):
    """improve=True: every triangle at 20 degrees or more, every vertex on the data's trilinear
    interpolant (the pass's invariant; a simple oracle here), a manifold; the vertices it did not
    move keep their normals and values."""
    f = smooth_field((30, 28, 26), seed)
    level = 0.35 * f.max()
    sp = (1.0, 1.0, 1.5)  # anisotropic, and float64 vertices
    v, fa, n, val = snapmc.marching_cubes(f, level, spacing=sp, snap=0.3, manifold=True, improve=True)
    q = snapmc.quality(v, fa)
    assert q["min_angle_deg"] >= 20.0 - 1e-9
    assert q["degenerate_triangles"] == 0 and q["non_manifold_edges"] == 0 and q["non_manifold_vertices"] == 0
    assert np.abs(trilinear(f, sp, v) - level).max() <= 1e-9 * np.abs(f).max()
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
    v0, f0, n0, val0 = snapmc.marching_cubes(f, level, spacing=sp, snap=0.3, manifold=True)
    assert snapmc.quality(v0, f0)["min_angle_deg"] < 20.0  # so the pass had work to do
    before = {tuple(p): i for i, p in enumerate(v0)}
    kept = [(i, before[tuple(p)]) for i, p in enumerate(v) if tuple(p) in before]
    assert 0 < len(kept) < len(v)
    a, b = np.array(kept).T
    np.testing.assert_array_equal(n[a], n0[b])
    np.testing.assert_array_equal(val[a], val0[b])
    moved = np.setdiff1d(np.arange(len(v)), a)
    assert_normals_follow_the_gradient(f, sp, v[moved], n[moved])


def thin_pieces(seed):
    """A smooth field with small, thin bumps beside a big one: at the level, pieces a voxel or
    less across, which SnapMC (gamma 0.3) snaps away."""
    rng = np.random.default_rng(seed)
    x = np.stack(np.meshgrid(*[np.arange(n, dtype=float) for n in (32, 30, 28)], indexing="ij"), -1)
    f = np.exp(-((x - (16, 15, 14)) ** 2).sum(-1) / (2 * 6.0 ** 2))
    for _ in range(40):
        c, s = rng.uniform(2, 26, 3), rng.uniform(0.5, 1.0)
        f += rng.uniform(0.45, 0.6) * np.exp(-((x - c) ** 2).sum(-1) / (2 * s * s))
    return f


@pytest.mark.parametrize("seed", [1, 2])
def test_keep_components_keeps_the_unsnapped_surface_within_a_voxel(seed):
    """keep_components=True (snapmc mesh --keep-components): SnapMC alone drops the thin pieces
    (the unsnapped surface far from its output); with it the unsnapped surface is within one
    voxel of the output, also after the quality pass, which still reaches 20 degrees or says so;
    the output stays a manifold without degenerate triangles."""
    f = thin_pieces(seed)
    level = 0.4
    uv, uf, _, _ = snapmc.marching_cubes(f, level)
    sv, sf, _, _ = snapmc.marching_cubes(f, level, snap=0.3, manifold=True)
    assert snapmc.quality(sv, sf, ref=(uv, uf))["reference"]["from_reference"]["hausdorff"] > 1.5  # pieces lost
    out = {}
    for improve in (False, True):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            kv, kf, _, kval = out[improve] = snapmc.marching_cubes(f, level, snap=0.3, manifold=True,
                                                                   keep_components=True, improve=improve)
        q = snapmc.quality(kv, kf, ref=(uv, uf))
        assert q["reference"]["from_reference"]["hausdorff"] <= 1.0
        assert q["degenerate_triangles"] == 0 and q["non_manifold_edges"] == 0 and q["non_manifold_vertices"] == 0
        assert q["min_angle_deg"] >= 12.7  # the paper's bound at gamma 0.3
        if improve:
            assert q["min_angle_deg"] >= 20.0 - 1e-9 or any("still below" in str(x.message) for x in w)
    # the vertices the pass did not move keep their values (the unsnapped surface the pass is
    # handed is meshed separately and must not touch this mesh's vertex keys)
    before = {tuple(p): x for p, x in zip(out[False][0], out[False][3])}
    kept = [(x, before[tuple(p)]) for p, x in zip(out[True][0], out[True][3]) if tuple(p) in before]
    assert len(kept) > len(out[True][0]) // 2
    np.testing.assert_array_equal(*np.array(kept).T)


def trilinear_gradient(f, spacing, p):
    """The gradient of the trilinear interpolant at points p, inside the cell floor(p) picks."""
    x = p / np.asarray(spacing)
    i = np.clip(np.floor(x).astype(int), 0, np.array(f.shape) - 2)
    t = x - i
    g = np.zeros((len(p), 3))
    for c in range(8):
        d = np.array([(c >> k) & 1 for k in range(3)])
        val = f[i[:, 0] + d[0], i[:, 1] + d[1], i[:, 2] + d[2]]
        for a in range(3):
            w = np.prod([np.where(d[k], t[:, k], 1 - t[:, k]) if k != a else (1.0 if d[k] else -1.0) * np.ones(len(p))
                         for k in range(3)], axis=0)
            g[:, a] += w * val / spacing[a]
    return g


def assert_normals_follow_the_gradient(f, spacing, points, normals):
    """Unit normals along the interpolant's gradient toward the lower values (away from grid
    planes, where the gradient jumps and either cell's is right)."""
    x = points / np.asarray(spacing)
    inside = (np.abs(x - np.round(x)) > 1e-7).all(axis=1)
    assert inside.sum() > 0
    g = trilinear_gradient(f, spacing, points[inside])
    g /= np.linalg.norm(g, axis=1)[:, None]
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    assert (np.einsum("ij,ij->i", normals[inside], -g) > 1 - 1e-5).all()


def test_improve_normals_on_a_fast_varying_volume():
    """Marschner-Lobb (uint8, sampled near its Nyquist rate): the gradient turns within a cell, so
    a moved vertex's normal must take its side from where the vertex was, not where it is."""
    ml = raw_volume("ml8").astype(np.float64)
    sp = (1.0, 1.0, 1.0 + 1e-12)  # float64 vertices
    checked = 0
    for snap in (0.2, 0.3, 0.5):
        for level in (60.5, 100.5, 128.0):
            v0, _, _, _ = snapmc.marching_cubes(ml, level, spacing=sp, snap=snap, manifold=True)
            v, fa, n, _ = snapmc.marching_cubes(ml, level, spacing=sp, snap=snap, manifold=True, improve=True)
            old = {tuple(p) for p in v0}
            moved = np.array([tuple(p) not in old for p in v])
            if moved.any():
                assert_normals_follow_the_gradient(ml, sp, v[moved], n[moved])
                checked += moved.sum()
    assert checked > 1000


def test_improve_warns_when_it_falls_short():
    f = smooth_field((20, 20, 20), 3)
    with pytest.warns(RuntimeWarning, match="still below 59 deg"):
        snapmc.marching_cubes(f, 0.35 * f.max(), snap=0.3, manifold=True, improve=True, target_angle=59)


def test_threads_do_not_change_the_result(fuel):
    a = snapmc.marching_cubes(fuel, 80, snap=0.2, threads=1)
    for t in (2, 3, None):
        for x, y in zip(a, snapmc.marching_cubes(fuel, 80, snap=0.2, threads=t)):
            np.testing.assert_array_equal(x, y)


def test_same_as_the_cli(cli, tmp_path):
    """read_volume's (x, y, z) array with 'ascent' (faces toward '-') is what `snapmc mesh` writes."""
    src = data("volumes", "marschner_lobb_41x41x41_uint8.nhdr")
    vol, spacing, origin = snapmc.read_volume(src)
    for extra, kw in [([], {}), (["--snap", "0.3"], {"snap": 0.3}), (["--classic"], {"method": "classic"}),
                      (["--snap", "0.25", "--manifold"], {"snap": 0.25, "manifold": True}),
                      (["--snap", "0.3", "--manifold", "--improve"], {"snap": 0.3, "manifold": True, "improve": True}),
                      (["--snap", "0.3", "--keep-components"], {"snap": 0.3, "keep_components": True}),
                      (["--snap", "0.3", "--manifold", "--keep-components", "--improve"],
                       {"snap": 0.3, "manifold": True, "keep_components": True, "improve": True})]:
        out = tmp_path / "m.ply"
        run_cli(cli, "mesh", src, "--iso", "128", "-o", out, *extra)
        cv, cf, _ = snapmc.read_surface(out)
        v, f, _, _ = snapmc.marching_cubes(vol, 128, spacing=spacing, gradient_direction="ascent", **kw)
        np.testing.assert_array_equal(f, cf)
        if not kw.get("keep_components") or not kw.get("improve"):
            # (marching_cubes has no origin; with the fidelity guard a few of the pass's
            # floating-point decisions, where a vertex goes, differ between the shifted and
            # unshifted coordinates)
            np.testing.assert_allclose(v + np.array(origin), cv, atol=1e-6)
        # the compiled core in double gives the CLI's coordinates exactly
        r = _snapmc.mesh_array(vol, 128.0, spacing=spacing, origin=origin, table=kw.get("method", "extended"),
                               snap=kw.get("snap", 0.0), manifold=kw.get("manifold", False),
                               keep_components=kw.get("keep_components", False), improve=kw.get("improve", False))
        np.testing.assert_array_equal(r["points"], cv)


# ---- the bad-argument matrix: every one a ValueError with a message, never a crash


@pytest.mark.parametrize("args,kwargs,match", [
    (([1, 2, 3],), {}, "3D numpy array"),
    ((np.zeros((4, 4)),), {}, "3D numpy array"),
    ((np.zeros((1, 4, 4)),), {}, "at least 2x2x2"),
    ((np.zeros((3, 3, 3), dtype=complex),), {}, "real number"),
    ((np.zeros((3, 3, 3), dtype=object),), {}, "real number"),
    ((np.arange(27.0).reshape(3, 3, 3), 100.0), {}, "within volume data range"),
    ((np.arange(27.0).reshape(3, 3, 3), -1.0), {}, "within volume data range"),
    ((np.arange(27.0).reshape(3, 3, 3), float("nan")), {}, "finite"),
    ((np.arange(27.0).reshape(3, 3, 3), "3"), {}, "real number"),
    ((np.arange(27.0).reshape(3, 3, 3), []), {}, "empty"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"spacing": (1, 1)}, "three floats"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"spacing": (1, -1, 1)}, "positive"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"spacing": "abc"}, "three floats"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"gradient_direction": "up"}, "gradient_direction"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"step_size": 0}, "step_size"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"method": "mc33"}, "method"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"method": 3}, "method"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"mask": np.ones((3, 3, 2), bool)}, "same shape"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"snap": 0.6}, "snap"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"snap": -0.1}, "snap"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"snap": 0.2, "method": "classic"}, "extended"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"threads": 0}, "threads"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"threads": -2}, "threads"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"threads": True}, "threads"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"threads": 1.5}, "threads"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"target_angle": 25}, "improve=True"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"improve": True, "target_angle": 60}, "target_angle"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"improve": True, "target_angle": 0}, "target_angle"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"improve": True, "target_angle": float("nan")}, "target_angle"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"improve": True, "mask": np.ones((3, 3, 3), bool)}, "mask"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"keep_components": True}, "snap > 0"),
    ((np.arange(27.0).reshape(3, 3, 3), 3.5), {"keep_components": True, "snap": 0.3, "mask": np.ones((3, 3, 3), bool)},
     "mask"),
])
def test_bad_arguments(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        snapmc.marching_cubes(*args, **kwargs)


def test_non_cube_table_is_refused():
    with pytest.raises(ValueError, match="cube"):
        snapmc.marching_cubes(np.arange(27.0).reshape(3, 3, 3), 3.5, method=snapmc.isotable("tetrahedron"))


def test_all_nan_volume():
    with pytest.raises(ValueError, match="no finite value"):
        snapmc.marching_cubes(np.full((3, 3, 3), np.nan))


def test_core_argument_checks():
    vol = np.arange(27.0).reshape(3, 3, 3)
    for kw, match in [({"points_dtype": "float16"}, "points_dtype"), ({"faces_toward": "up"}, "faces_toward"),
                      ({"threads": -1}, "threads"), ({"table": "mc33"}, "table"),
                      ({"cell_mask": np.ones((3, 3, 3), np.uint8)}, "one entry per cell")]:
        with pytest.raises(ValueError, match=match):
            _snapmc.mesh_array(vol, 3.5, **kw)
    with pytest.raises(ValueError, match="contiguous"):
        _snapmc.mesh_array(vol[:, ::2], 3.5)
    with pytest.raises(ValueError, match="snap"):
        _snapmc.mesh_array(vol, 3.5, snap=0.7)
    with pytest.raises(ValueError, match="finite"):
        _snapmc.mesh_array(vol, float("inf"))
