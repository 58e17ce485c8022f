"""The README's Python examples run as written (from a scratch directory, the repository's
tests/data in place of the relative paths); the ParaView one under pvpython."""

import os
import re
import shutil
import subprocess
import sys

import pytest

import snapmc
from conftest import DATA, HERE

README = os.path.join(HERE, "..", "..", "README.md")


def python_blocks():
    text = open(README, encoding="utf-8").read()
    section = text[text.index("\n## Python\n"):]
    section = section[: section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


BLOCKS = python_blocks()


def test_the_section_has_its_examples():
    assert len(BLOCKS) >= 5
    joined = "\n".join(BLOCKS)
    for needle in ("marching_cubes", "contour", "to_meshio", "isotable", "read_xit", "read_volume", "quality",
                   "SnapMCContour"):
        assert needle in joined


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_example_runs(i, tmp_path):
    code = BLOCKS[i].replace('"tests/data/', '"' + DATA.rstrip("/") + "/")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(snapmc.__file__)), env.get("PYTHONPATH", "")])
    if "pvpython" in code:
        exe = shutil.which("pvpython")
        if not exe:
            pytest.skip("ParaView is not installed (Debian: apt-get install paraview python3-paraview)")
        cmd = [exe, "--force-offscreen-rendering", "-c", code]
    else:
        if "import meshio" in code:
            pytest.importorskip("meshio", reason="meshio (python3-meshio) is not installed")
        cmd = [sys.executable, "-c", code]
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=240)
    assert r.returncode == 0, f"README example {i} failed:\n{code}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
