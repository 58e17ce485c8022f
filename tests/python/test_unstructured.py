"""snapmc.contour on unstructured meshes: meshio in and out, plain VTK arrays, read_mesh, the
same vertices, triangles and orientation as `snapmc mesh FILE` for the same input."""

import numpy as np
import pytest

import snapmc
from conftest import cli, data, run_cli, signed_volume  # noqa: F401

MIXED = data("formats_legacy", "mixed41.msh")      # 8 hexahedra, 4 pyramids, 69 tetrahedra
MIXED_O2 = data("formats_legacy", "mixed41_o2.msh")  # the same, second order
WEDGES = data("formats_legacy", "field41.msh")      # 28 wedges with a node field 'xyz'


def radius_field(points):
    c = points.mean(axis=0)
    return np.linalg.norm(points - c, axis=1)


@pytest.fixture(scope="module")
def meshio():
    return pytest.importorskip("meshio", reason="meshio (python3-meshio) is not installed")


@pytest.fixture()
def mixed_vtu(meshio, tmp_path):
    """mixed41.msh with a point field 'r' (distance to the centre) and 'w' (a tilted plane), as a
    .vtu written by meshio (the input both the CLI and Python read)."""
    g = snapmc.read_mesh(MIXED)
    m = snapmc.grid_to_meshio(g)
    p = np.asarray(m.points)
    m.point_data = {"w": p @ np.array([0.3, -0.5, 0.8]), "r": radius_field(p)}
    path = tmp_path / "mixed.vtu"
    m.write(path)
    return path


def cli_surface(cli, tmp_path, src, *args):
    out = tmp_path / "cli.ply"
    run_cli(cli, "mesh", src, "-o", out, *args)
    v, f, _ = snapmc.read_surface(out)
    return v, f


@pytest.mark.parametrize("field,level,extra", [("r", 0.55, []), ("w", 0.05, []), ("r", 0.5, ["--snap", "0.3"]),
                                                ("r", 0.45, ["--snap", "0.2", "--manifold"]),
                                                ("r", 0.5, ["--snap", "0.3", "--manifold", "--improve"])])
def test_meshio_read_mesh_and_arrays_equal_the_cli(meshio, cli, tmp_path, mixed_vtu, field, level, extra):
    cv, cf = cli_surface(cli, tmp_path, mixed_vtu, "--iso", level, "--field", field, *extra)
    kw = {}
    if "--snap" in extra:
        kw["snap"] = float(extra[extra.index("--snap") + 1])
    kw["manifold"] = "--manifold" in extra
    kw["improve"] = "--improve" in extra
    m = meshio.read(mixed_vtu)
    results = {
        "meshio": snapmc.contour(m, level, field=field, **kw),
        "read_mesh": snapmc.contour(snapmc.read_mesh(mixed_vtu), level, field=field, **kw),
    }
    types, offsets, conn = vtk_arrays(m)
    results["arrays"] = snapmc.contour((m.points, types, offsets, conn), level, field=m.point_data[field], **kw)
    for name, (v, f) in results.items():
        assert v.dtype == np.float64 and f.dtype == np.int32
        np.testing.assert_array_equal(v, cv, err_msg=name)  # the same vertices in the same order
        np.testing.assert_array_equal(f, cf, err_msg=name)  # the same triangles, the same orientation


def vtk_arrays(m):
    """A meshio mesh as VTK cell types, offsets (from 0) and connectivity."""
    from meshio._vtk_common import meshio_to_vtk_type

    types = np.concatenate([np.full(len(b.data), meshio_to_vtk_type[b.type]) for b in m.cells])
    sizes = np.concatenate([np.full(len(b.data), b.data.shape[1]) for b in m.cells])
    conn = np.concatenate([b.data.reshape(-1) for b in m.cells])
    return types, np.concatenate([[0], np.cumsum(sizes)]), conn


def test_end_offsets_as_in_a_vtu_file(meshio, mixed_vtu):
    m = meshio.read(mixed_vtu)
    types, offsets, conn = vtk_arrays(m)
    a = snapmc.contour((m.points, types, offsets, conn), 0.5, field=m.point_data["r"])
    b = snapmc.contour((m.points, types, offsets[1:], conn), 0.5, field=m.point_data["r"])
    np.testing.assert_array_equal(a[1], b[1])


def test_orientation_faces_the_lower_side(mixed_vtu):
    v, f = snapmc.contour(snapmc.read_mesh(mixed_vtu), 0.5, field="r")
    assert signed_volume(v, f) < 0  # r grows outward: triangles face inward, toward r < 0.5


def test_default_field_is_the_first_scalar_one(meshio, mixed_vtu):
    m = meshio.read(mixed_vtu)
    first = next(iter(m.point_data))
    a = snapmc.contour(m, 0.05)
    b = snapmc.contour(m, 0.05, field=first)
    np.testing.assert_array_equal(a[1], b[1])


def test_quadratic_cells_by_their_corners(meshio):
    lin = snapmc.read_mesh(MIXED)
    quad = snapmc.read_mesh(MIXED_O2)
    assert quad.num_cells == lin.num_cells and quad.num_points > lin.num_points
    for g in (lin, quad):
        assert set(np.unique(np.asarray(g.cell_types))) == {10, 12, 14}
    # meshio's quadratic blocks (tetra10, hexahedron20) reduce to the same cells
    m = snapmc.grid_to_meshio(lin)
    p = np.asarray(m.points)
    extra, blocks = [], []
    for b in m.cells:
        if b.type == "tetra":
            e = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
            mids = len(p) + len(extra) + np.arange(6 * len(b.data)).reshape(-1, 6)  # new points
            for cell in b.data:
                extra.extend((p[cell[i]] + p[cell[j]]) / 2 for i, j in e)
            blocks.append(("tetra10", np.hstack([b.data, mids])))
        else:
            blocks.append((b.type, b.data))
    pts = np.vstack([p, np.array(extra)])
    field = radius_field(pts)
    mq = meshio.Mesh(pts, blocks, point_data={"r": field})
    ml = meshio.Mesh(p, [(b.type, b.data) for b in m.cells], point_data={"r": field[: len(p)]})
    a, b = snapmc.contour(mq, 0.5, field="r"), snapmc.contour(ml, 0.5, field="r")
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_contour_improve():
    """improve=True: the quality pass on the tetrahedra's linear interpolant (here 16.4 -> 20.7
    degrees); its arguments checked as marching_cubes checks them."""
    g = snapmc.read_mesh(MIXED)
    r = radius_field(np.asarray(g.points))
    v0, f0 = snapmc.contour(g, 0.5, field=r, snap=0.3, manifold=True)
    v, f = snapmc.contour(g, 0.5, field=r, snap=0.3, manifold=True, improve=True)
    q0, q = snapmc.quality(v0, f0), snapmc.quality(v, f)
    assert q0["min_angle_deg"] < 20 <= q["min_angle_deg"]
    assert q["degenerate_triangles"] == 0 and q["non_manifold_edges"] == 0
    for kw, match in [({"target_angle": 25}, "improve=True"), ({"improve": True, "target_angle": 70}, "target_angle")]:
        with pytest.raises(ValueError, match=match):
            snapmc.contour(g, 0.5, field=r, **kw)
    # a field given again under a name the grid has replaces it: the mesher and the pass see the same
    g2 = g.with_field("f", 3 * r).with_field("f", r)
    assert list(g2.point_data).count("f") == 1
    vf, ff = snapmc.contour(g2, 0.5, field="f", snap=0.3, manifold=True, improve=True)
    np.testing.assert_array_equal(vf, v)
    np.testing.assert_array_equal(ff, f)


def test_gmsh_wedges_with_their_field(cli, tmp_path):
    cv, cf = cli_surface(cli, tmp_path, WEDGES, "--iso", 50.5)
    v, f = snapmc.contour(snapmc.read_mesh(WEDGES), 50.5)
    np.testing.assert_array_equal(v, cv)
    np.testing.assert_array_equal(f, cf)


def test_lower_dimensional_cells_are_skipped(meshio, mixed_vtu):
    m = meshio.read(mixed_vtu)
    tris = meshio.CellBlock("triangle", np.array([[0, 1, 2], [1, 2, 3]]))
    with_tris = meshio.Mesh(m.points, list(m.cells) + [tris], point_data=m.point_data)
    a, b = snapmc.contour(m, 0.5, field="r"), snapmc.contour(with_tris, 0.5, field="r")
    np.testing.assert_array_equal(a[1], b[1])


def test_levels_list(mixed_vtu):
    g = snapmc.read_mesh(mixed_vtu)
    several = snapmc.contour(g, [0.4, 0.6], field="r")
    assert len(several) == 2
    np.testing.assert_array_equal(several[1][1], snapmc.contour(g, 0.6, field="r")[1])


def test_field_as_values_on_a_read_mesh(mixed_vtu):
    g = snapmc.read_mesh(mixed_vtu)
    a = snapmc.contour(g, 0.5, field="r")
    b = snapmc.contour(g, 0.5, field=np.asarray(g.point_data["r"]) * 2.0 - 0.5)
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)


def test_to_meshio_round_trip(meshio, mixed_vtu, tmp_path):
    v, f = snapmc.contour(snapmc.read_mesh(mixed_vtu), 0.5, field="r")
    out = tmp_path / "surface.vtu"
    snapmc.to_meshio(v, f, point_data={"z": v[:, 2]}).write(out)
    back = meshio.read(out)
    np.testing.assert_array_equal(back.points, v)
    np.testing.assert_array_equal(back.cells_dict["triangle"], f)
    np.testing.assert_array_equal(back.point_data["z"], v[:, 2])
    # a grid through meshio and back contours the same
    g = snapmc.read_mesh(mixed_vtu)
    again = snapmc.contour(snapmc.grid_to_meshio(g), 0.5, field="r")
    np.testing.assert_array_equal(again[1], f)


def test_grid_views_are_read_only(mixed_vtu):
    g = snapmc.read_mesh(mixed_vtu)
    assert g.points.shape == (g.num_points, 3) and not g.points.flags.writeable
    assert len(g.offsets) == g.num_cells + 1 and g.connectivity.dtype == np.int64
    with pytest.raises(ValueError):
        g.points[0, 0] = 1.0


def test_errors(meshio, mixed_vtu, tmp_path):
    m = meshio.read(mixed_vtu)
    with pytest.raises(ValueError, match="no point field named 'nope'"):
        snapmc.contour(m, 0.5, field="nope")
    with pytest.raises(ValueError, match="field=array"):
        snapmc.contour(vtk_arrays(m) + (m.points,), 0.5)
    types, offsets, conn = vtk_arrays(m)
    with pytest.raises(ValueError, match="field=array"):
        snapmc.contour((m.points, types, offsets, conn), 0.5)
    with pytest.raises(ValueError, match="one per point"):
        snapmc.contour((m.points, types, offsets, conn), 0.5, field=np.zeros(3))
    with pytest.raises(snapmc.FormatError, match="offsets"):
        snapmc.contour((m.points, types, offsets[:-3], conn), 0.5, field=m.point_data["r"])
    bad = conn.copy()
    bad[5] = 10**6
    with pytest.raises(snapmc.FormatError, match="out of range"):
        snapmc.contour((m.points, types, offsets, bad), 0.5, field=m.point_data["r"])
    with pytest.raises(snapmc.FormatError, match="points"):
        t2 = types.copy()
        t2[0] = 10 if t2[0] != 10 else 12  # a cell's ids announced as another type
        snapmc.contour((m.points, t2, offsets, conn), 0.5, field=m.point_data["r"])
    with pytest.raises(RuntimeError, match="No surface"):
        snapmc.contour(m, 99.0, field="r")
    with pytest.raises(ValueError, match="snap"):
        snapmc.contour(m, 0.5, field="r", snap=0.9)
    with pytest.raises(ValueError, match="meshio.Mesh"):
        snapmc.contour("mesh.vtu", 0.5)
    with pytest.raises(snapmc.FormatError) as e:
        snapmc.read_mesh(tmp_path / "missing.vtu")
    assert isinstance(e.value, OSError) and isinstance(e.value, ValueError)
    (tmp_path / "broken.vtu").write_text("<VTKFile type='UnstructuredGrid'><oops")
    with pytest.raises(snapmc.FormatError, match="broken.vtu"):
        snapmc.read_mesh(tmp_path / "broken.vtu")
    poly = meshio.Mesh(m.points, [meshio.CellBlock("polyhedron", [[[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]])])
    with pytest.raises(ValueError, match="polyhedron"):
        snapmc.contour(poly, 0.5, field=m.point_data["r"])
