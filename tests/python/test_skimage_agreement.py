"""snapmc.marching_cubes against scikit-image's own marching_cubes (Debian's 0.19): vertex sets,
orientation, enclosed volume, normals, values, dtypes, analytic shapes; and the ties where the
extended table makes no degenerate triangle and scikit-image makes many."""

import numpy as np
import pytest

import snapmc
from conftest import (area, degenerate_count, nearest, on_grid_edge, raw_volume, signed_volume,
                      smooth_field)

measure = pytest.importorskip("skimage.measure", reason="scikit-image (python3-skimage) is not installed")

# (volume, isovalue without ties, spacing): the repository's volumes and smooth random fields
CASES = [
    ("fuel", 80.5, (1.0, 1.0, 1.0)),
    ("fuel", 30.5, (0.7, 1.3, 2.1)),
    ("silicium", 130.5, (1.0, 1.0, 1.0)),
    ("silicium", 60.5, (2.0, 1.0, 0.5)),
    ("ml8", 100.5, (0.05, 0.05, 0.05)),
    ("ml32", 0.5, (1.0, 1.0, 1.0)),
    ("smooth1", 0.3, (1.0, 1.0, 1.0)),
    ("smooth2", 0.45, (1.5, 0.75, 1.0)),
    ("smooth3", 0.2, (1.0, 1.0, 1.0)),
]


def volume_of(name):
    if name.startswith("smooth"):
        return smooth_field((37, 41, 29), seed=int(name[-1]))
    return raw_volume(name)


@pytest.mark.parametrize("name,level,spacing", CASES)
@pytest.mark.parametrize("order", ["C", "F"])
def test_vertex_sets_orientation_and_volume(name, level, spacing, order):
    vol = np.asarray(volume_of(name), order=order)
    sv, sf, sn, sval = measure.marching_cubes(vol, level, spacing=spacing)
    mv, mf, mn, mval = snapmc.marching_cubes(vol, level, spacing=spacing)
    # the same shapes and dtypes
    for a, b in zip((sv, sf, sn, sval), (mv, mf, mn, mval)):
        assert a.dtype == b.dtype and a.ndim == b.ndim and a.shape[1:] == b.shape[1:]
    tol = 1e-4 * max(spacing)
    # every snapmc vertex is one of scikit-image's
    d, _ = nearest(mv, sv)
    assert d.max() < tol, f"snapmc vertex {d.argmax()} is {d.max()} from every scikit-image vertex"
    # every scikit-image vertex on a grid edge is one of snapmc's (Lewiner adds some inside cells)
    edge = on_grid_edge(sv, spacing)
    d2, _ = nearest(sv[edge], mv)
    assert d2.max() < tol
    assert len(mv) == edge.sum()  # one vertex per bipolar edge in both
    # the same orientation: enclosed volumes of the same sign, within a few percent
    vs, vm = signed_volume(sv, sf), signed_volume(mv, mf)
    assert np.sign(vs) == np.sign(vm) != 0
    assert abs(vm - vs) <= 0.03 * abs(vs)
    # normals from the gradient, toward the lower values; values: the local contrast
    d3, i3 = nearest(mv, sv)
    # (scikit-image's normals ignore the spacing, and on Marschner-Lobb, sampled near its Nyquist
    # rate, the two gradient estimates differ: both are 25-27 degrees off the analytic one there)
    if spacing == (1.0, 1.0, 1.0) and not name.startswith("ml"):
        dots = np.einsum("ij,ij->i", mn, sn[i3])
        assert dots.mean() > 0.95 and np.quantile(dots, 0.01) > 0.3
    np.testing.assert_allclose(mval, sval[i3], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("name,level", [("fuel", 80.5), ("silicium", 130.5), ("smooth1", 0.3)])
def test_classic_is_lorensen_at_generic_levels(name, level):
    vol = volume_of(name)
    sv, sf, _, _ = measure.marching_cubes(vol, level, method="lorensen")
    mv, mf, _, _ = snapmc.marching_cubes(vol, level, method="classic")
    assert len(sv) == len(mv)
    assert nearest(mv, sv)[0].max() < 1e-4 and nearest(sv, mv)[0].max() < 1e-4
    assert np.sign(signed_volume(sv, sf)) == np.sign(signed_volume(mv, mf))
    # plain Marching Cubes both: only the ambiguous faces' triangulation may differ
    assert abs(len(sf) - len(mf)) <= 0.05 * len(sf)


@pytest.mark.parametrize("direction", ["descent", "ascent"])
def test_gradient_direction_matches(direction):
    vol = smooth_field((30, 33, 35), seed=4)
    sv, sf, _, _ = measure.marching_cubes(vol, 0.3, gradient_direction=direction)
    mv, mf, _, _ = snapmc.marching_cubes(vol, 0.3, gradient_direction=direction)
    assert np.sign(signed_volume(sv, sf)) == np.sign(signed_volume(mv, mf))
    # per triangle: each snapmc face's normal agrees with the nearest scikit-image face's
    cs, cm = sv[sf].mean(axis=1), mv[mf].mean(axis=1)
    ns = np.cross(sv[sf[:, 1]] - sv[sf[:, 0]], sv[sf[:, 2]] - sv[sf[:, 0]])
    nm = np.cross(mv[mf[:, 1]] - mv[mf[:, 0]], mv[mf[:, 2]] - mv[mf[:, 0]])
    _, i = nearest(cm, cs)
    assert (np.einsum("ij,ij->i", nm, ns[i]) > 0).mean() > 0.97


def ellipsoid_area(a, b, c):
    """The exact surface area of an ellipsoid (a >= b >= c), by Legendre's elliptic integrals."""
    from scipy.special import ellipeinc, ellipkinc

    phi = np.arccos(c / a)
    m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    s = np.sin(phi)
    return 2 * np.pi * c * c + 2 * np.pi * a * b / s * (ellipeinc(phi, m) * s * s + ellipkinc(phi, m) * np.cos(phi) ** 2)


@pytest.mark.parametrize("spacing", [(1.0, 1.0, 1.0), (0.5, 0.8, 1.1)])
def test_ellipsoid_area_and_volume(spacing):
    a, b, c = 21.0, 15.0, 9.5  # world semi-axes along array axes 0, 1, 2
    shape = tuple(int(2 * r / s) + 6 for r, s in zip((a, b, c), spacing))
    idx = np.indices(shape).astype(np.float64)
    x = [(idx[k] - (shape[k] - 1) / 2) * spacing[k] for k in range(3)]
    f = (x[0] / a) ** 2 + (x[1] / b) ** 2 + (x[2] / c) ** 2  # < 1 inside
    mv, mf, _, _ = snapmc.marching_cubes(f, 1.0, spacing=spacing)
    sv, sf, _, _ = measure.marching_cubes(f, 1.0, spacing=spacing)
    exact_area, exact_volume = ellipsoid_area(a, b, c), 4 / 3 * np.pi * a * b * c
    assert abs(area(mv, mf) - exact_area) < 0.01 * exact_area
    assert abs(area(mv, mf) - measure.mesh_surface_area(sv, sf)) < 0.005 * exact_area
    assert abs(abs(signed_volume(mv, mf)) - exact_volume) < 0.01 * exact_volume
    # the field grows outward ('ascent' object): the same sign as scikit-image
    assert np.sign(signed_volume(mv, mf)) == np.sign(signed_volume(sv, sf))


@pytest.mark.parametrize("name,level", [("fuel", 80), ("silicium", 130), ("ml8", 128)])
def test_ties_extended_has_no_degenerate_triangles(name, level):
    vol = raw_volume(name)
    assert (vol == level).any()  # ties
    sv, sf, _, _ = measure.marching_cubes(vol, level)
    mv, mf, _, _ = snapmc.marching_cubes(vol, level)
    assert degenerate_count(sv, sf) > 100
    assert degenerate_count(mv, mf) == 0
    q = snapmc.quality(mv, mf)
    assert q["degenerate_triangles"] == 0 and q["collinear_triangles"] == 0
    # the classic table shows them, as scikit-image does
    cv, cf, _, _ = snapmc.marching_cubes(vol, level, method="classic")
    assert degenerate_count(cv, cf) > 100


@pytest.mark.parametrize("step", [2, 3])
def test_step_size_matches(step):
    vol = raw_volume("fuel")
    sv, sf, _, _ = measure.marching_cubes(vol, 80.5, step_size=step)
    mv, mf, _, _ = snapmc.marching_cubes(vol, 80.5, step_size=step)
    edge = on_grid_edge(sv / step)
    assert len(mv) == edge.sum()
    assert nearest(mv, sv)[0].max() < 1e-4 and nearest(sv[edge], mv)[0].max() < 1e-4


def test_mask_matches():
    vol = smooth_field((30, 34, 31), seed=7)
    mask = np.zeros(vol.shape, dtype=bool)
    mask[5:25, 3:20, 8:31] = True
    sv, sf, _, sval = measure.marching_cubes(vol, 0.3, mask=mask)
    mv, mf, _, mval = snapmc.marching_cubes(vol, 0.3, mask=mask)
    edge = on_grid_edge(sv)
    assert len(mv) == edge.sum()
    d, i = nearest(mv, sv)
    assert d.max() < 1e-4 and nearest(sv[edge], mv)[0].max() < 1e-4
    np.testing.assert_allclose(mval, sval[i], rtol=1e-5, atol=1e-6)  # masked-out cells do not count
    full = snapmc.marching_cubes(vol, 0.3)[0]
    assert len(mv) < len(full)


def test_allow_degenerate_false_matches_at_ties():
    vol = raw_volume("fuel")
    sv, sf, sn, sval = measure.marching_cubes(vol, 80, method="lorensen", allow_degenerate=False)
    mv, mf, mn, mval = snapmc.marching_cubes(vol, 80, method="classic", allow_degenerate=False)
    for a, b in zip((sv, sf, sn, sval), (mv, mf, mn, mval)):
        assert a.dtype == b.dtype
    assert degenerate_count(mv, mf) == 0 and degenerate_count(sv, sf) == 0
    # scikit-image counts a tie as below the level, snapmc's classic table as above: the two
    # surfaces differ at ties, but both enclose about the same volume
    assert abs(signed_volume(mv, mf) - signed_volume(sv, sf)) < 0.05 * abs(signed_volume(sv, sf))


@pytest.mark.parametrize("kwargs", [
    {}, {"spacing": (1, 2, 1)}, {"allow_degenerate": False}, {"spacing": (0.5, 1, 1), "allow_degenerate": False},
    {"step_size": 2}, {"method": "lorensen"}, {"gradient_direction": "ascent"},
])
def test_output_dtypes_as_scikit_image(kwargs):
    vol = raw_volume("silicium")
    s = measure.marching_cubes(vol, 100.5, **kwargs)
    m = snapmc.marching_cubes(vol, 100.5, **kwargs)
    assert [a.dtype for a in s] == [a.dtype for a in m]
    assert [a.shape[1:] for a in s] == [a.shape[1:] for a in m]


def test_default_level_as_scikit_image():
    vol = raw_volume("fuel")
    assert len(snapmc.marching_cubes(vol)[0]) == len(measure.marching_cubes(vol)[0])  # 127.5, no ties


def test_swapping_the_import_keeps_a_script_running():
    """A typical scikit-image script, run with either function."""
    def script(marching_cubes):
        vol = raw_volume("fuel").astype(np.float64)
        verts, faces, normals, values = marching_cubes(vol, 80.5, spacing=(1.0, 1.0, 2.0),
                                                       step_size=1, allow_degenerate=False,
                                                       method="lewiner")
        return (measure.mesh_surface_area(verts, faces), verts.dtype, faces.dtype, normals.shape[1:],
                values.dtype)

    a, b = script(measure.marching_cubes), script(snapmc.marching_cubes)
    assert abs(a[0] - b[0]) < 0.01 * a[0] and a[1:] == b[1:]


def test_undersampled_areas_converge():
    """Marschner-Lobb at 41^3 is sampled near its Nyquist rate: ambiguous cells are everywhere
    and the two resolutions (trilinear / convex hull) give areas 8 % apart; sampled finer, the
    surfaces agree (the documented difference is a matter of ambiguous cells only)."""
    fm, alpha = 6, 0.25
    areas = []
    for n in (41, 161):
        t = np.linspace(-1, 1, n)
        z, y, x = np.meshgrid(t, t, t, indexing="ij")
        r = np.sqrt(x * x + y * y)
        f = (1 - np.sin(np.pi * z / 2) + alpha * (1 + np.cos(2 * np.pi * fm * np.cos(np.pi * r / 2)))) / (2 * (1 + alpha))
        sp = (2 / (n - 1),) * 3
        a_sk = measure.mesh_surface_area(*measure.marching_cubes(f, 0.5, spacing=sp)[:2])
        a_mc = area(*snapmc.marching_cubes(f, 0.5, spacing=sp)[:2])
        areas.append(abs(a_mc - a_sk) / a_sk)
    assert areas[0] > 0.03 and areas[1] < 0.005
