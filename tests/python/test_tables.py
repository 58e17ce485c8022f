"""snapmc.isotable / read_xit against the CLI's `snapmc table gen` .xit files, the table's entries,
verify(), user cells, and the errors."""

import numpy as np
import pytest

import snapmc
from conftest import cli, data, run_cli  # noqa: F401

SMALL = ["cube", "tetrahedron", "pyramid", "bipyramid", "wedge", "octahedron"]


def test_cell_names():
    assert snapmc.cell_names() == ["cube", "tetrahedron", "pyramid", "bipyramid", "wedge", "octahedron",
                                   "pentagonal-prism", "hexagonal-prism"]
    assert snapmc.CELL_NAMES == tuple(snapmc.cell_names())


@pytest.mark.parametrize("cell", SMALL)
@pytest.mark.parametrize("labels,orient", [("ternary", "neg"), ("binary", "neg"), ("ternary", "pos")])
def test_write_xit_equals_the_cli(cli, tmp_path, cell, labels, orient):
    t = snapmc.isotable(cell, labels=labels, orientation={"neg": "negative", "pos": "positive"}[orient])
    mine, theirs = tmp_path / "py.xit", tmp_path / "cli.xit"
    t.write_xit(mine)
    run_cli(cli, "table", "gen", "--cell", cell, "--labels", labels, "--orient", orient, "-o", theirs)
    assert mine.read_bytes() == theirs.read_bytes()
    assert snapmc.read_xit(theirs) == t
    assert snapmc.read_xit(str(theirs)) == t


def test_cube_entries():
    t = snapmc.isotable("cube")
    assert (t.cell_name, t.labels, t.orientation) == ("cube", "ternary", "negative")
    assert t.num_entries == len(t) == 3**8
    assert len(t.triangles) == 14512  # the README's figure
    assert len(t.iso_vertices) == 8 + 12
    assert t.iso_vertices[:8] == [("vertex", i) for i in range(8)]
    assert t.iso_vertices[8:] == [("edge", e) for e in range(12)]
    np.testing.assert_array_equal(t.cell_vertices, [[2 * (i & 1), 2 * ((i >> 1) & 1), 2 * (i >> 2)] for i in range(8)])
    assert t.cell_edges.shape == (12, 2) and len(t.cell_facets) == 6
    offs = t.offsets
    assert offs[0] == 0 and offs[-1] == len(t.triangles) and (np.diff(offs) >= 0).all()
    assert t.entry(0).shape == (0, 3)            # all '-'
    assert t.entry(3**8 - 1).shape == (0, 3)     # all '+'
    assert t.entry_labels(0) == "--------" and t.entry_labels(3**8 - 1) == "++++++++"
    # one '+' corner, the others '-': the classic corner triangle over that corner's three edges
    e = 2  # vertex 0 '+'
    assert t.entry_labels(e) == "+-------"
    tri = t.entry(e)
    assert tri.shape == (1, 3)
    edges = {t.iso_vertices[i][1] for i in tri[0]}
    assert all(0 in tuple(t.cell_edges[k]) for k in edges)
    np.testing.assert_array_equal(t.triangles[offs[e]:offs[e + 1]], tri)


def test_binary_table_numbering():
    t = snapmc.isotable("cube", labels="binary")
    assert t.num_entries == 256 and len(t.triangles) == 836
    assert t.iso_vertices == [("edge", e) for e in range(12)]
    assert t.entry_labels(1) == "+-------"


def test_verify_passes_and_can_fail(tmp_path):
    t = snapmc.isotable("pyramid")
    r = t.verify(threads=2)
    assert r["ok"] and r["failing_entries"] == 0 and r["entries_checked"] == 243 and r["issues"] == []
    # a table with one triangle turned over fails the orientation check
    path = tmp_path / "pyr.xit"
    t.write_xit(path)
    text = path.read_text()
    e = next(i for i in range(t.num_entries) if len(t.entry(i)) == 1)
    a, b, c = t.entry(e)[0]
    lines = text.splitlines()
    # entries are written in order as <s> elements: find entry e's line by its triangle
    needle = f"{a} {b} {c}"
    idx = [i for i, l in enumerate(lines) if needle in l]
    assert idx, "entry not found in the .xit text"
    lines[idx[0]] = lines[idx[0]].replace(needle, f"{a} {c} {b}", 1)
    path.write_text("\n".join(lines) + "\n")
    bad = snapmc.read_xit(path).verify()
    assert not bad["ok"] and bad["failing_entries"] >= 1
    assert {i["check"] for i in bad["issues"]} & {"orientation", "closed", "facet"}
    assert all(set(i) == {"entry", "labels", "check", "message"} for i in bad["issues"])


def test_user_cell_equals_cell_file(cli, tmp_path):
    src = data("cells", "irregular.txt")
    rows = []
    for line in open(src):
        line = line.split("#")[0].split()
        if line:
            rows.append([float(x) for x in line])
    t = snapmc.isotable(vertices=rows, name="irregular")
    out = tmp_path / "cli.xit"
    run_cli(cli, "table", "gen", "--cell-file", src, "-o", out)
    mine = tmp_path / "py.xit"
    t.write_xit(mine)
    assert mine.read_bytes() == out.read_bytes()
    assert t.verify()["ok"]
    # the same cell from strings and from a NumPy array
    assert snapmc.isotable(vertices=np.array(rows), name="irregular") == t
    assert snapmc.isotable(vertices=[[repr(x) for x in r] for r in rows], name="irregular") == t
    # decimals are exact: 0.1 is 1/10, so the doubled coordinates are integers
    u = snapmc.isotable(vertices=[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]])
    np.testing.assert_array_equal(u.cell_vertices, [[0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0, 2]])


def test_marching_cubes_with_a_table_from_the_cli(cli, tmp_path):
    out = tmp_path / "cube.xit"
    run_cli(cli, "table", "gen", "--cell", "cube", "-o", out)
    vol = np.random.default_rng(0).integers(0, 4, size=(9, 8, 7)).astype(np.uint8)
    a = snapmc.marching_cubes(vol, 2, method=snapmc.read_xit(out))
    b = snapmc.marching_cubes(vol, 2)
    np.testing.assert_array_equal(a[1], b[1])


def test_ijk_files_read_and_verify_as_the_cli(cli):
    src = data("formats_xit", "ijk_simplex_base3.xit")  # a partial hand-made table: most entries fail
    t = snapmc.read_xit(src)
    assert t.num_entries == 81 and t.labels == "ternary" and t.cell_name == "tetrahedron"
    r = t.verify()
    import subprocess
    out = subprocess.run([cli, "table", "verify", src], capture_output=True, text=True)
    assert out.returncode == 3
    assert f"verification FAILED: {r['failing_entries']} of {r['entries_checked']} entries" in out.stderr
    first = r["issues"][0]
    assert f"entry {first['entry']} {first['labels']} [{first['check']}] {first['message']}" in out.stderr


def test_errors(tmp_path):
    with pytest.raises(ValueError, match="cube"):
        snapmc.isotable("dodecahedron")
    with pytest.raises(ValueError, match="labels"):
        snapmc.isotable("cube", labels="quaternary")
    with pytest.raises(ValueError, match="orientation"):
        snapmc.isotable("cube", orientation="up")
    with pytest.raises(ValueError, match="coplanar|collinear"):
        snapmc.isotable(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    with pytest.raises(ValueError, match="duplicate"):
        snapmc.isotable(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]])
    with pytest.raises(ValueError, match="not a number"):
        snapmc.isotable(vertices=[["0", "0", "0"], ["1", "x", "0"], ["0", "1", "0"], ["0", "0", "1"]])
    with pytest.raises(ValueError, match="not a number"):
        snapmc.isotable(vertices=[[0, 0, 0], [float("nan"), 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        snapmc.isotable(vertices=[[0, 0], [1, 0]])
    with pytest.raises(ValueError, match="12"):
        snapmc.isotable(vertices=[[x, y, x * x + y * y] for x in range(4) for y in range(4)][:13])
    t = snapmc.isotable("tetrahedron")
    with pytest.raises(IndexError):
        t.entry(81)
    with pytest.raises(IndexError):
        t.entry_labels(-1)
    with pytest.raises(snapmc.FormatError):
        snapmc.read_xit(tmp_path / "missing.xit")
    (tmp_path / "bad.xit").write_text("<?xml version='1.0'?><isotable><s>1 2</s>")
    with pytest.raises(snapmc.FormatError, match="bad.xit"):
        snapmc.read_xit(tmp_path / "bad.xit")
    with pytest.raises(snapmc.FormatError):
        t.write_xit(tmp_path / "no" / "such" / "dir" / "t.xit")
