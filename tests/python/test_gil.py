"""The GIL is released while meshing: another Python thread runs meanwhile, and two volumes mesh
in two Python threads at once with the results of one after the other."""

import threading
import time

import numpy as np
import pytest

import snapmc
from conftest import smooth_field


@pytest.fixture(scope="module")
def big():
    return smooth_field((150, 150, 150), seed=11, blobs=40)  # long enough a call to watch


def test_other_threads_run_during_meshing(big):
    stop = threading.Event()
    ticks = []

    def count():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 1000 == 0:
                ticks.append(time.perf_counter())

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    calls = []
    for _ in range(3):
        t0 = time.perf_counter()
        snapmc.marching_cubes(big, 0.3, snap=0.2, manifold=True, threads=1)
        calls.append((t0, time.perf_counter()))
    stop.set()
    t.join()
    # the counting thread ticked inside every call, all along it (not only at its ends): with the
    # GIL held it could not run at all until the call returned
    for t0, t1 in calls:
        inside = [x for x in ticks if t0 < x < t1]
        assert len(inside) > 10, f"the other thread ticked {len(inside)} times in a {t1 - t0:.3f} s call"
        gaps = np.diff([t0] + inside + [t1])
        assert gaps.max() < 0.5 * (t1 - t0)


def test_two_threads_mesh_two_volumes(big):
    other = np.asfortranarray(smooth_field((120, 130, 110), seed=12, blobs=30))
    jobs = [(big, dict(level=0.3, snap=0.25)), (other, dict(level=0.2, manifold=True, snap=0.3)),
            (big.astype(np.float32), dict(level=0.25, method="classic")), (other, dict(level=0.4))]
    expected = [snapmc.marching_cubes(v, **kw) for v, kw in jobs]
    results = [None] * len(jobs)
    errors = []

    def work(i):
        try:
            v, kw = jobs[i]
            results[i] = snapmc.marching_cubes(v, threads=1, **kw)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    for rounds in range(2):
        threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert not errors
        for r, e in zip(results, expected):
            for a, b in zip(r, e):
                np.testing.assert_array_equal(a, b)


def test_threads_for_contour_and_tables():
    out = []
    t = threading.Thread(target=lambda: out.append(snapmc.isotable("octahedron", threads=1)))
    t.start()
    local = snapmc.isotable("octahedron", threads=1)
    t.join()
    assert out[0] == local
