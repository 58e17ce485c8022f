#!/usr/bin/env python3
"""Big volumes: streamed and MPI meshing, their memory and their speed.

Generates (once, plane by plane) a 2048 x 2048 x 1024 uint8 volume (4 GiB; bench_big_volume: a
drifting gyroid with a tube and a blob) and a 512 x 512 x 256 one of the same field that fits in
memory, then measures with SnapMC 0.3:

  - the small volume in memory and streamed (--slab 32): time per voxel, byte-identical output;
  - the big volume streamed under --memory-limit (default 768M): peak RSS, time per voxel;
  - the big volume under `mpirun -n 2` (and -n 1): the speed-up per process, byte-identical.

Peak RSS is the child's own (os.wait4), so it counts the process and nothing else. Prints one
table. Usage: bench/big/run.py [--build build] [--dir /var/tmp/snapmc_big] [--memory-limit 768M]
"""
import argparse
import filecmp
import os
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from measure import run  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--build", default="build")
ap.add_argument("--dir", default="/var/tmp/snapmc_big")
ap.add_argument("--memory-limit", default="768M")
ap.add_argument("--big", default="2048x2048x1024")
ap.add_argument("--small", default="512x512x256")
ap.add_argument("--no-mpi", action="store_true")
ap.add_argument("--keep-outputs", action="store_true", help="keep the big outputs (several GB)")
args = ap.parse_args()
snapmc = os.path.join(args.build, "cli", "snapmc")
gen = os.path.join(args.build, "bench", "big", "bench_big_volume")
os.makedirs(args.dir, exist_ok=True)


def volume(dims):
    path = os.path.join(args.dir, "gyroid_%s_uint8.nhdr" % dims)
    if not os.path.exists(path):
        nx, ny, nz = dims.split("x")
        print("generating %s ..." % path, flush=True)
        subprocess.check_call([gen, nx, ny, nz, path])
    n = 1
    for d in dims.split("x"):
        n *= int(d)
    return path, n


mesh = [snapmc, "mesh", "--iso", "128", "--snap", "0.3"]
rows = []
small, n_small = volume(args.small)
big, n_big = volume(args.big)
out = lambda name: os.path.join(args.dir, name)

t, rss = run(mesh + [small, "-o", out("small_mem.ply")])
rows.append(("small in memory", args.small, t, 1e9 * t / n_small, rss, ""))
t_mem = t
t, rss = run(mesh + [small, "--slab", "32", "-o", out("small_stream.ply")])
same = filecmp.cmp(out("small_mem.ply"), out("small_stream.ply"), shallow=False)
rows.append(("small streamed --slab 32", args.small, t, 1e9 * t / n_small, rss, "identical" if same else "DIFFERS"))
t, rss = run(mesh + [big, "--memory-limit", args.memory_limit, "--stats-json", out("big.json"), "-o", out("big_stream.ply")])
t_big = t
size = os.path.getsize(out("big_stream.ply"))
rows.append(("big streamed --memory-limit " + args.memory_limit, args.big, t, 1e9 * t / n_big, rss,
             "output %.2f GB" % (size / 1e9)))
if not args.no_mpi and shutil.which("mpirun"):
    # --bind-to none: OpenMPI binds each process to one core by default, and snapmc then uses one
    # thread per process; unbound, each takes its share of the cores (2 / P here)
    mpirun = ["mpirun", "--oversubscribe", "--bind-to", "none"] + (["--allow-run-as-root"] if os.getuid() == 0 else [])
    times = {}
    for p in (1, 2):
        t, rss = run(mpirun + ["-n", str(p)] + mesh + [big, "--memory-limit", args.memory_limit, "--stats-json", out("mpi%d.json" % p),
                                                       "-o", out("big_mpi%d.ply" % p)])
        times[p] = t
        same = filecmp.cmp(out("big_stream.ply"), out("big_mpi%d.ply" % p), shallow=False)
        rows.append(("big mpirun -n %d" % p, args.big, t, 1e9 * t / n_big, rss,
                     ("identical" if same else "DIFFERS") + ("" if p == 1 else ", speed-up %.2fx over -n 1" % (times[1] / t))))
        if not args.keep_outputs:
            os.remove(out("big_mpi%d.ply" % p))
if not args.keep_outputs:
    os.remove(out("big_stream.ply"))

print("\n| run | grid | time s | ns / voxel | peak RSS MiB | note |")
print("| --- | --- | ---: | ---: | ---: | --- |")
for r in rows:
    print("| %s | %s | %.2f | %.2f | %.0f | %s |" % r)
print("\nstreamed big / in-memory small, per voxel: %.2f" % ((t_big / n_big) / (t_mem / n_small)))
