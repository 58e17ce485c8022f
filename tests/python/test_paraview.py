"""The "SnapMC Contour" ParaView plugin: loaded headless by pvpython and pvbatch (Debian's
ParaView 5.11) and applied to a volume and an unstructured grid read by ParaView's readers, the
outputs compared with snapmc.marching_cubes / contour (paraview_driver.py); and the same filter
class in a plain VTK pipeline (vtkmodules only)."""

import importlib.util
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

import snapmc
import snapmc.paraview
from conftest import DATA, HERE


def run_driver(exe, tmp_path, *flags):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(snapmc.__file__)), env.get("PYTHONPATH", "")])
    r = subprocess.run([exe, *flags, os.path.join(HERE, "paraview_driver.py"), DATA, str(tmp_path)],
                       capture_output=True, text=True, env=env, timeout=240)
    lines = [l for l in r.stdout.splitlines() if l.startswith("SNAPMC_PARAVIEW_REPORT ")]
    assert r.returncode == 0 and lines, f"{exe} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    report = json.loads(lines[-1].split(" ", 1)[1])
    bad = [c for c in report["checks"] if not c["ok"]]
    assert not bad, bad
    assert len(report["checks"]) >= 17
    return report


def test_plugin_in_pvpython(tmp_path):
    exe = shutil.which("pvpython")
    if not exe:
        pytest.skip("ParaView is not installed (Debian: apt-get install paraview python3-paraview)")
    run_driver(exe, tmp_path, "--force-offscreen-rendering")


def test_plugin_in_pvbatch(tmp_path):
    exe = shutil.which("pvbatch")
    if not exe:
        pytest.skip("ParaView is not installed (Debian: apt-get install paraview python3-paraview)")
    run_driver(exe, tmp_path)


def load_plugin_module():
    pytest.importorskip("vtkmodules", reason="VTK's Python modules (python3-vtk9 or ParaView) are not installed")
    spec = importlib.util.spec_from_file_location("SnapMCContour_plain", snapmc.paraview.plugin_path())
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_plugin_class_in_a_plain_vtk_pipeline():
    mod = load_plugin_module()
    from vtk_data import appended, image_data, polydata_arrays

    vol, spacing, origin = snapmc.read_volume(os.path.join(DATA, "volumes", "fuel_64x64x64_uint8.nhdr"))
    img = image_data(vol, spacing, origin, "fuel")
    f = mod.SnapMCContour()
    f.SetInputDataObject(img)
    f.SetInputArrayToProcess(0, 0, 0, 0, "fuel")
    f.SetIsovalues([80.0, 200.0])
    f.SetGamma(0.3)
    f.Update()
    out = f.GetOutputDataObject(0)
    pts, tris, iso = polydata_arrays(out)
    ev, ef = appended([80.0, 200.0], lambda lv: snapmc.marching_cubes(vol, lv, spacing=spacing,
                                                                        gradient_direction="ascent", snap=0.3))
    np.testing.assert_allclose(pts, ev + np.array(origin), atol=1e-5)
    np.testing.assert_array_equal(tris, ef)
    assert out.GetPointData().GetNormals().GetNumberOfTuples() == len(pts)
    n80 = len(snapmc.marching_cubes(vol, 80.0, snap=0.3)[0])
    assert (iso[:n80] == 80).all() and (iso[n80:] == 200).all()


def test_plugin_functions_refuse_what_they_cannot_do():
    mod = load_plugin_module()
    from vtkmodules.util import numpy_support
    from vtkmodules.vtkCommonDataModel import vtkImageData

    img = vtkImageData()
    img.SetDimensions(3, 3, 3)
    a = numpy_support.numpy_to_vtk(np.zeros((27, 3)), deep=1)
    a.SetName("vec")
    img.GetPointData().AddArray(a)
    with pytest.raises(ValueError, match="components"):
        mod.contour_image(img, a, [0.5])
    flat = vtkImageData()
    flat.SetDimensions(3, 3, 1)
    with pytest.raises(ValueError, match="no cells"):
        mod.contour_image(flat, a, [0.5])

