"""Shared fixtures of the snapmc Python tests: the data folder, the CLI, small volumes and the
geometric checks the comparisons with scikit-image use."""

import os
import shutil
import subprocess

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.environ.get("SNAPMC_TEST_DATA", os.path.join(HERE, "..", "data"))


def data(*parts):
    return os.path.join(DATA, *parts)


@pytest.fixture(scope="session")
def cli():
    """The `snapmc` executable CTest passes (SNAPMC_CLI), else the build tree's, else PATH's."""
    exe = os.environ.get("SNAPMC_CLI") or os.path.join(HERE, "..", "..", "build", "cli", "snapmc")
    if not os.path.isfile(exe):
        exe = shutil.which("snapmc")
    if not exe:
        pytest.skip("the snapmc CLI is not built (set SNAPMC_CLI)")
    return exe


def run_cli(cli, *args):
    r = subprocess.run([cli, *map(str, args)], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"snapmc {' '.join(map(str, args))} failed: {r.stderr}")
    return r.stdout


def raw_volume(name):
    """A tests/data volume as a C-ordered (z, y, x) array, as a scikit-image user loads it."""
    fname = {"fuel": "fuel_64x64x64_uint8", "silicium": "silicium_98x34x34_uint8",
             "ml8": "marschner_lobb_41x41x41_uint8", "ml32": "marschner_lobb_41x41x41_float32"}[name]
    dims = [int(d) for d in fname.split("_")[-2].split("x")]
    dtype = np.uint8 if fname.endswith("uint8") else np.float32
    return np.fromfile(data("volumes", fname + ".raw"), dtype=dtype).reshape(dims[::-1])


def smooth_field(shape, seed, blobs=5):
    """A smooth random field (a sum of Gaussians), float64, C order."""
    rng = np.random.default_rng(seed)
    idx = np.indices(shape).astype(np.float64)
    f = np.zeros(shape)
    for _ in range(blobs):
        c = rng.uniform(0, 1, 3) * (np.array(shape) - 1)
        r = rng.uniform(2, 5)
        w = 1.0 if rng.uniform() < 0.75 else -0.6
        f += w * np.exp(-sum((idx[a] - c[a]) ** 2 for a in range(3)) / r**2)
    return f


def signed_volume(verts, faces):
    v = np.asarray(verts, dtype=np.float64)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def area(verts, faces):
    v = np.asarray(verts, dtype=np.float64)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def nearest(from_pts, to_pts):
    """Distance from each of from_pts to the nearest of to_pts (scipy's k-d tree)."""
    from scipy.spatial import cKDTree

    d, i = cKDTree(np.asarray(to_pts, dtype=np.float64)).query(np.asarray(from_pts, dtype=np.float64))
    return d, i


def on_grid_edge(verts, spacing=(1, 1, 1), tol=1e-5):
    """Which vertices lie on a grid edge: at least two index coordinates are integers."""
    idx = np.asarray(verts, dtype=np.float64) / np.asarray(spacing)
    return (np.abs(idx - np.round(idx)) < tol).sum(axis=1) >= 2


def degenerate_count(verts, faces):
    """Triangles with a repeated corner position or zero area (what ties make classic MC emit)."""
    v = np.asarray(verts, dtype=np.float64)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    return int((np.linalg.norm(np.cross(b - a, c - a), axis=1) == 0).sum())
