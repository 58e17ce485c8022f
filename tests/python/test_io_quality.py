"""read_volume for every volume format the CLI reads, surfaces in and out, quality() against
`snapmc quality --json`, and the errors (bad file, bad argument) as Python exceptions."""

import glob
import json
import os
import shutil

import numpy as np
import pytest

import snapmc
from conftest import cli, data, raw_volume, run_cli  # noqa: F401

FUEL = data("volumes", "fuel_64x64x64_uint8.nhdr")


def test_read_volume_nrrd_is_the_raw_data_without_a_copy():
    a, spacing, origin = snapmc.read_volume(FUEL)
    assert a.dtype == np.uint8 and a.shape == (64, 64, 64) and a.flags.f_contiguous
    assert not a.flags.owndata  # the library's own buffer
    np.testing.assert_array_equal(a.T, raw_volume("fuel"))  # a[x, y, z]; .T is (z, y, x)
    assert spacing == (1.0, 1.0, 1.0) and origin == (0.0, 0.0, 0.0)
    m, sp, org = snapmc.read_volume(data("volumes", "marschner_lobb_41x41x41_float32.nhdr"))
    assert m.dtype == np.float32 and sp == (0.05, 0.05, 0.05) and org == (-1.0, -1.0, -1.0)


def test_read_volume_raw_options(tmp_path):
    src = data("volumes", "silicium_98x34x34_uint8.raw")
    a, _, _ = snapmc.read_volume(src)  # dims and type from the name
    assert a.shape == (98, 34, 34)
    raw = np.fromfile(src, dtype=np.uint8)
    odd = tmp_path / "volume.raw"
    (raw.astype(">u2")).tofile(odd)
    b, sp, org = snapmc.read_volume(odd, dims=(98, 34, 34), dtype="uint16", endian="big", spacing=(1, 2, 3),
                                    origin=(4, 5, 6))
    assert b.dtype == np.uint16 and sp == (1.0, 2.0, 3.0) and org == (4.0, 5.0, 6.0)
    np.testing.assert_array_equal(b, a.astype(np.uint16))
    c, _, _ = snapmc.read_volume(odd, dims=(98, 34, 34), dtype=np.dtype(">u2").newbyteorder("="), endian="big")
    np.testing.assert_array_equal(c, b)
    with pytest.raises(snapmc.FormatError, match="dims|type"):
        snapmc.read_volume(odd)  # nothing to infer dims and type from
    with pytest.raises(ValueError, match="dtype"):
        snapmc.read_volume(odd, dims=(98, 34, 34), dtype="uint12")


@pytest.mark.parametrize("src", sorted(glob.glob(data("formats_xml", "*.vti"))) + [FUEL])
def test_every_volume_format_meshes_as_the_cli(cli, tmp_path, src):
    a, spacing, origin = snapmc.read_volume(src)
    finite = a[np.isfinite(a)] if a.dtype.kind == "f" else a
    level = 0.5 * (float(finite.min()) + float(finite.max())) + 0.25
    out = tmp_path / "m.ply"
    run_cli(cli, "mesh", src, "--iso", repr(level), "-o", out)
    cv, cf, _ = snapmc.read_surface(out)
    v, f, _, _ = snapmc.marching_cubes(a, level, spacing=spacing, gradient_direction="ascent")
    np.testing.assert_allclose(v + np.array(origin), cv, rtol=1e-6, atol=1e-5)
    np.testing.assert_array_equal(f, cf)


def test_vtk_legacy_structured_points(cli, tmp_path):
    vol = raw_volume("silicium")  # (z, y, x)
    path = tmp_path / "si.vtk"
    with open(path, "w") as fh:
        fh.write("# vtk DataFile Version 3.0\nsilicium\nASCII\nDATASET STRUCTURED_POINTS\n")
        fh.write("DIMENSIONS 98 34 34\nSPACING 1 1.5 2\nORIGIN 1 2 3\nPOINT_DATA %d\n" % vol.size)
        fh.write("SCALARS density unsigned_char 1\nLOOKUP_TABLE default\n")
        fh.write(" ".join(map(str, vol.reshape(-1))) + "\n")
    a, sp, org = snapmc.read_volume(path, field="density")
    np.testing.assert_array_equal(a.T, vol)
    assert sp == (1.0, 1.5, 2.0) and org == (1.0, 2.0, 3.0)
    with pytest.raises(snapmc.FormatError, match="nope"):
        snapmc.read_volume(path, field="nope")


def test_volume_errors(tmp_path):
    with pytest.raises(snapmc.FormatError) as e:
        snapmc.read_volume(tmp_path / "missing.nhdr")
    assert isinstance(e.value, OSError) and isinstance(e.value, ValueError)
    assert "missing.nhdr" in str(e.value)
    with pytest.raises(snapmc.FormatError, match="extension"):
        snapmc.read_volume(tmp_path / "volume.xyz")
    bad = tmp_path / "bad.nhdr"
    bad.write_text("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4\nencoding: raw\ndata file: x.raw\n")
    with pytest.raises(snapmc.FormatError, match="bad.nhdr"):
        snapmc.read_volume(bad)
    short = tmp_path / "short_4x4x4_uint8.raw"
    short.write_bytes(b"\0" * 10)
    with pytest.raises(snapmc.FormatError, match="short"):
        snapmc.read_volume(short)


@pytest.mark.parametrize("ext", [".ply", ".off", ".obj", ".stl", ".vtp"])
def test_surface_round_trip(tmp_path, ext):
    v, f, n, _ = snapmc.marching_cubes(raw_volume("silicium"), 130.5)
    v = v.astype(np.float64)
    path = tmp_path / ("s" + ext)
    snapmc.write_surface(path, v, f, normals=n)
    rv, rf, rn = snapmc.read_surface(path)
    assert rf.dtype == np.int32 and rv.dtype == np.float64
    if ext == ".stl":  # STL stores triangles; points merged back by exact coordinates
        assert len(rf) == len(f)
        np.testing.assert_allclose(np.sort(rv, axis=0), np.sort(v, axis=0), atol=1e-5)
        return
    np.testing.assert_allclose(rv, v, atol=1e-5)
    np.testing.assert_array_equal(rf, f)
    if ext in (".ply", ".vtp", ".obj"):
        assert rn is not None
        np.testing.assert_allclose(rn, n, atol=1e-5)
    snapmc.write_surface(path, v, f, ascii=True)
    np.testing.assert_array_equal(snapmc.read_surface(path)[1], f)


def test_surface_errors(tmp_path):
    v = np.zeros((3, 3))
    with pytest.raises(snapmc.FormatError, match="extension|format"):
        snapmc.write_surface(tmp_path / "s.xyz", v, [[0, 1, 2]])
    with pytest.raises(ValueError, match="outside"):
        snapmc.write_surface(tmp_path / "s.ply", v, [[0, 1, 3]])
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        snapmc.write_surface(tmp_path / "s.ply", np.zeros((3, 2)), [[0, 1, 2]])
    with pytest.raises(ValueError, match="normals"):
        snapmc.write_surface(tmp_path / "s.ply", v, [[0, 1, 2]], normals=np.zeros((2, 3)))
    with pytest.raises(snapmc.FormatError):
        snapmc.read_surface(tmp_path / "none.ply")
    (tmp_path / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    with pytest.raises(snapmc.FormatError, match="bad.off"):
        snapmc.read_surface(tmp_path / "bad.off")
    assert not os.path.exists(tmp_path / "s.ply")  # nothing half-written


def flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, prefix + k + "."))
        else:
            out[prefix + k] = v
    return out


def test_quality_equals_the_cli(cli, tmp_path):
    v, f, _, _ = snapmc.marching_cubes(raw_volume("fuel"), 80, snap=0.3, gradient_direction="ascent")
    mesh = tmp_path / "m.ply"
    snapmc.write_surface(mesh, v, f)
    ref_v, ref_f, _, _ = snapmc.marching_cubes(raw_volume("fuel"), 80.01, gradient_direction="ascent")
    ref = tmp_path / "ref.ply"
    snapmc.write_surface(ref, ref_v, ref_f)
    cli_json = json.loads(run_cli(cli, "quality", mesh, "--json", "--ref", ref, "--unit", "0.5"))["meshes"][0]
    q = snapmc.quality(v, f, ref=(ref_v, ref_f), unit=0.5)
    expected = dict(cli_json["quality"], reference={k: x for k, x in cli_json["reference"].items() if k != "file"})
    assert set(q) == set(expected)
    a, b = flat(q), flat(expected)
    assert set(a) == set(b)
    for k in a:
        if isinstance(b[k], float):
            assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-12), k
        else:
            assert a[k] == b[k], k
    assert q["degenerate_triangles"] == 0 and q["min_angle_deg"] > 12.7
    # a reference given as a file gives the same distances
    assert snapmc.quality(v, f, ref=ref, unit=0.5)["reference"] == q["reference"]
    # without ref: the "quality" object alone
    assert set(snapmc.quality(v, f)) == set(cli_json["quality"])


def test_quality_errors():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    with pytest.raises(ValueError, match="outside"):
        snapmc.quality(v, [[0, 1, 5]])
    with pytest.raises(ValueError, match="unit"):
        snapmc.quality(v, [[0, 1, 2]], unit=0)
    with pytest.raises(ValueError, match="finite"):
        snapmc.quality(np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), [[0, 1, 2]], ref=(v, [[0, 1, 2]]))
    with pytest.raises(ValueError, match="degenerate|triangle"):
        snapmc.quality(v, [[0, 1, 2]], ref=(v, [[0, 1, 1]]))
    q = snapmc.quality(v, [[0, 1, 2]])
    assert q["triangles"] == 1 and q["boundary_edges"] == 3 and q["min_angle_deg"] == pytest.approx(45)


def test_version_and_exports():
    assert snapmc.__version__ and all(hasattr(snapmc, n) for n in snapmc.__all__)
    for name in snapmc.__all__:
        obj = getattr(snapmc, name)
        if callable(obj) and not isinstance(obj, type):
            assert obj.__doc__ and len(obj.__doc__) > 40, f"{name} has no docstring"
    assert issubclass(snapmc.FormatError, OSError) and issubclass(snapmc.FormatError, ValueError)


def test_installed_layout(tmp_path):
    """`cmake --install` puts the package where python3 finds it (a prefix of our own here)."""
    build = os.path.join(os.path.dirname(snapmc.__file__), "..", "..")
    cmake = shutil.which("cmake")
    if not cmake or not os.path.isfile(os.path.join(build, "cmake_install.cmake")):
        pytest.skip("not run from a CMake build tree")
    import subprocess
    import sys
    prefix = tmp_path / "prefix"
    r = subprocess.run([cmake, "--install", build, "--prefix", str(prefix), "--component", "Unspecified"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    site = glob.glob(str(prefix / "lib" / "python3*" / "*-packages"))
    assert len(site) == 1
    import site as site_module
    relative = os.path.relpath(site[0], prefix)
    if "dist-packages" in relative:  # Debian: the default prefix /usr/local lands on python3's own path
        assert os.path.join("/usr/local", relative) in site_module.getsitepackages()
    assert os.path.isfile(prefix / "share" / "snapmc" / "paraview" / "SnapMCContour.py")
    env = dict(os.environ, PYTHONPATH=site[0])
    code = ("import snapmc, snapmc.paraview, numpy; print(snapmc.__file__); print(snapmc.paraview.plugin_path()); "
            "snapmc.marching_cubes(numpy.arange(8.).reshape(2,2,2), 3.5)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    package, plugin = r.stdout.split()
    assert package.startswith(site[0])
    assert os.path.samefile(plugin, prefix / "share" / "snapmc" / "paraview" / "SnapMCContour.py")
