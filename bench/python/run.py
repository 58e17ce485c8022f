#!/usr/bin/env python3
"""snapmc.marching_cubes against skimage.measure.marching_cubes: time and memory.

Volumes: bonsai 256^3 (uint8, from ../shared/data/volumes) and a generated 512^3 float32 field
(three metaballs and a ripple; no ties). Times, as bench/grid/run.sh takes them:

* warm: in one process, the best of --repeat calls of each function, alternating (both see the
  same machine load), with glibc's mmap threshold pinned for both (MALLOC_MMAP_THRESHOLD_ ...),
  so repeats reuse pages instead of paying fresh ones (~10 us per 4 KiB here);
* cold: one call in a fresh process per function (the volume loaded, modules imported), page
  faults included.

Memory, in those fresh processes: the peak resident memory above what the loaded volume already
takes (VmHWM) and the bytes NumPy allocated during the call (tracemalloc): a copy of the input
would show as at least the volume's size in both.

Then, on the shared volumes: agreement with scikit-image at isovalues without ties (every snapmc
vertex one of scikit-image's, every scikit-image vertex on a grid edge one of snapmc's; enclosed
volumes), and degenerate (zero-area) triangles at integer isovalues, where values tie.

usage: bench/python/run.py [--build BUILD] [--data DATA] [--threads 2] [--repeat 5] [--size 512]
                           [--only bonsai|generated] [--no-speed] [--no-agreement]
The snapmc package is taken from BUILD/python (default: build/python beside this repository).
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def generated(n):
    """A smooth float32 field on n^3 points, made slab by slab (peak memory ~ the volume)."""
    import numpy as np

    vol = np.empty((n, n, n), dtype=np.float32)
    y, x = np.mgrid[0:n, 0:n].astype(np.float32) / n
    balls = [(0.35, 0.40, 0.45, 0.20), (0.65, 0.55, 0.50, 0.17), (0.50, 0.30, 0.70, 0.12)]
    for k in range(n):
        z = np.float32(k / n)
        f = np.zeros((n, n), dtype=np.float32)
        for cz, cy, cx, r in balls:
            f += r * r / ((z - cz) ** 2 + (y - cy) ** 2 + (x - cx) ** 2 + 1e-4)
        vol[k] = f + 0.05 * np.sin(40 * x) * np.cos(37 * y)
    return vol, 1.0


def load(name, data, size):
    import numpy as np

    if name == "bonsai":
        path = os.path.join(data, "volumes", "bonsai", "bonsai_256x256x256_uint8.raw")
        if not os.path.isfile(path):
            raise SystemExit(f"bench/python: {path} is missing (the shared volumes, see ../shared/data/MANIFEST.md); "
                             "use --data or --only generated")
        return np.fromfile(path, dtype=np.uint8).reshape(256, 256, 256), 30.5
    return generated(size)


def call(lib, vol, level, threads):
    if lib == "snapmc":
        import snapmc
        return snapmc.marching_cubes(vol, level, threads=threads)
    from skimage import measure
    return measure.marching_cubes(vol, level)


def vm_hwm():
    """This process's peak resident memory in bytes (VmHWM: per address space, unlike ru_maxrss,
    which Linux carries over from the forking parent across exec)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def memory_child(args):
    """In a fresh process: peak RSS and NumPy allocations of one call, above the loaded volume."""
    import tracemalloc

    vol, level = load(args.child_volume, args.data, args.size)
    base = vm_hwm()
    tracemalloc.start()
    t0 = time.perf_counter()
    v, f, _, _ = call(args.child_lib, vol, level, args.threads)
    secs = time.perf_counter() - t0
    _, numpy_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak = vm_hwm()
    print(json.dumps({"extra_rss": peak - base, "numpy_peak": numpy_peak, "volume_bytes": vol.nbytes,
                      "vertices": len(v), "triangles": len(f), "cold_s": secs}))


def env_with_package(build):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([os.path.join(build, "python"), env.get("PYTHONPATH", "")])
    return env


def mib(b):
    return f"{b / 2**20:,.0f} MiB"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "data")))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--only", choices=["bonsai", "generated"])
    ap.add_argument("--no-speed", action="store_true")
    ap.add_argument("--no-agreement", action="store_true")
    ap.add_argument("--child-lib", help=argparse.SUPPRESS)
    ap.add_argument("--child-volume", help=argparse.SUPPRESS)
    ap.add_argument("--child-speed", help=argparse.SUPPRESS)
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(args.build, "python"))
    if args.child_lib:
        return memory_child(args)
    if args.child_speed:
        args.child_volume = args.child_speed
        return speed_child(args)
    import numpy as np
    import skimage
    import snapmc

    print(f"snapmc {snapmc.__version__} ({os.path.dirname(snapmc.__file__)}), scikit-image {skimage.__version__}, "
          f"numpy {np.__version__}; snapmc threads={args.threads}, scikit-image single-threaded; "
          f"warm: best of {args.repeat}, alternating, malloc pinned; cold: one call in a fresh process; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    if not args.no_speed:
        speed(args)
    if not args.no_agreement:
        agreement(args)


PINNED = {"MALLOC_MMAP_THRESHOLD_": "33554432", "MALLOC_TRIM_THRESHOLD_": "4294967296", "MALLOC_TOP_PAD_": "0"}


def speed_child(args):
    """Warm times: best of --repeat alternating calls in this (pinned-malloc) process."""
    vol, level = load(args.child_volume, args.data, args.size)
    best = {"snapmc": float("inf"), "skimage": float("inf")}
    cpu = dict(best)
    counts = {}
    for _ in range(args.repeat):
        for lib in ("snapmc", "skimage"):
            t0, c0 = time.perf_counter(), time.process_time()
            v, f, _, _ = call(lib, vol, level, args.threads)
            best[lib] = min(best[lib], time.perf_counter() - t0)
            cpu[lib] = min(cpu[lib], time.process_time() - c0)
            counts[lib] = (len(v), len(f))
            del v, f
    print(json.dumps({"best": best, "cpu": cpu, "counts": counts, "volume_bytes": vol.nbytes, "level": level}))


def child(args, env, *flags):
    cmd = [sys.executable, __file__, *flags, "--data", args.data, "--size", str(args.size), "--threads",
           str(args.threads), "--build", args.build, "--repeat", str(args.repeat)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def speed(args):
    rows = []
    for name in ["bonsai", "generated"]:
        if args.only and name != args.only:
            continue
        warm = child(args, dict(env_with_package(args.build), **PINNED), "--child-speed", name)
        mem = {lib: child(args, env_with_package(args.build), "--child-lib", lib, "--child-volume", name)
               for lib in ("snapmc", "skimage")}
        label = (f"bonsai 256^3 uint8 @ {warm['level']}" if name == "bonsai"
                 else f"generated {args.size}^3 float32 @ {warm['level']}")
        rows.append((label, warm, mem))
    print(f"| volume | warm: snapmc | scikit-image | speed-up | CPU time: snapmc (all threads) / scikit-image "
          f"| cold: snapmc | scikit-image | speed-up | vertices / triangles: snapmc | scikit-image "
          f"| peak RSS above the volume: snapmc / scikit-image | NumPy allocations in the call: snapmc / scikit-image |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for label, warm, mem in rows:
        b, c, u = warm["best"], warm["counts"], warm["cpu"]
        cs, ck = mem["snapmc"]["cold_s"], mem["skimage"]["cold_s"]
        print(f"| {label} ({mib(warm['volume_bytes'])}) | {b['snapmc']:.3f} s | {b['skimage']:.3f} s | "
              f"**{b['skimage'] / b['snapmc']:.1f}x** | {u['snapmc']:.3f} s / {u['skimage']:.3f} s | "
              f"{cs:.3f} s | {ck:.3f} s | **{ck / cs:.1f}x** | "
              f"{c['snapmc'][0]:,} / {c['snapmc'][1]:,} | {c['skimage'][0]:,} / {c['skimage'][1]:,} | "
              f"{mib(mem['snapmc']['extra_rss'])} / {mib(mem['skimage']['extra_rss'])} | "
              f"{mib(mem['snapmc']['numpy_peak'])} / {mib(mem['skimage']['numpy_peak'])} |")
    print("\nA contiguous input is not copied by snapmc: its NumPy allocations during the call are only small\n"
          "bookkeeping (its outputs are C++ buffers handed to NumPy), and its peak RSS above the loaded volume\n"
          "stays below the volume's size; scikit-image converts a non-float32 volume to float32 first.")


SHARED = [  # name, file, isovalue without ties, integer isovalue (ties)
    ("aneurism", "aneurism/aneurism_256x256x256_uint8.raw", 100.5, 100),
    ("bonsai", "bonsai/bonsai_256x256x256_uint8.raw", 30.5, 30),
    ("engine", "engine/engine_256x256x128_uint8.raw", 100.5, 100),
    ("fuel", "fuel/fuel_64x64x64_uint8.raw", 80.5, 80),
    ("silicium", "silicium/silicium_98x34x34_uint8.raw", 130.5, 130),
    ("neghip", "neghip/neghip_cropped_64x64x64_uint8.raw", 100.5, 100),
    ("nucleon", "nucleon/nucleon_41x41x41_uint8.raw", 100.5, 100),
    ("marschner-lobb", "marschner_lobb/marschner_lobb_41x41x41_uint8.raw", 100.5, 128),
]


def raw(data, rel):
    import numpy as np

    path = os.path.join(data, "volumes", rel)
    if not os.path.isfile(path):
        return None
    dims = [int(d) for d in os.path.basename(rel).split("_")[-2].split("x")]
    return np.fromfile(path, dtype=np.uint8).reshape(dims[::-1])  # (z, y, x), as a scikit-image user loads it


def zero_area(v, f):
    import numpy as np

    v = np.asarray(v, dtype=np.float64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return int((np.linalg.norm(np.cross(b - a, c - a), axis=1) == 0).sum())


def signed_volume(v, f):
    import numpy as np

    v = np.asarray(v, dtype=np.float64)
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def agreement(args):
    import numpy as np
    from scipy.spatial import cKDTree
    from skimage import measure
    import snapmc

    print("\nAgreement with skimage.measure.marching_cubes (Lewiner) at isovalues without ties, spacing (1, 1, 1):\n")
    print("| volume | iso | snapmc vertices | scikit-image vertices (on grid edges / inside cells) | max distance snapmc -> sk "
          "| max distance sk (edges) -> snapmc | enclosed volume snapmc / sk |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    ties = []
    for name, rel, level, tie in SHARED:
        vol = raw(args.data, rel)
        if vol is None:
            print(f"| {name} | missing: {os.path.join(args.data, 'volumes', rel)} | | | | | |")
            continue
        sv, sf, _, _ = measure.marching_cubes(vol, level)
        mv, mf, _, _ = snapmc.marching_cubes(vol, level, threads=args.threads)
        idx = np.asarray(sv, dtype=np.float64)
        edge = (np.abs(idx - np.round(idx)) < 1e-5).sum(axis=1) >= 2
        d1 = cKDTree(sv).query(mv)[0].max()
        d2 = cKDTree(mv).query(sv[edge])[0].max()
        print(f"| {name} | {level} | {len(mv):,} | {len(sv):,} ({edge.sum():,} / {(~edge).sum():,}) | {d1:.2g} | {d2:.2g} "
              f"| {signed_volume(mv, mf) / signed_volume(sv, sf):.4f} |")
        row = [name, tie, zero_area(*measure.marching_cubes(vol, tie)[:2]),
               zero_area(*measure.marching_cubes(vol, tie, method="lorensen")[:2])]
        for kw in ({}, {"method": "classic"}, {"snap": 0.3}):
            v, f, _, _ = snapmc.marching_cubes(vol, tie, threads=args.threads, **kw)
            row.append(zero_area(v, f))
            if not kw:
                row.append(snapmc.quality(v, f)["degenerate_triangles"])
        ties.append(row)
    print("\nDegenerate (zero-area) triangles at integer isovalues (values equal to the isovalue: ties):\n")
    print("| volume | iso | sk lewiner | sk lorensen | snapmc extended (exact count) | snapmc classic | snapmc snap=0.3 |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, tie, sl, so, ext, exact, cls, snp in ties:
        print(f"| {name} | {tie} | {sl:,} | {so:,} | **{ext}** ({exact}) | {cls:,} | {snp} |")


if __name__ == "__main__":
    main()
