#!/usr/bin/env python3
"""What `--manifold --improve` costs against plain SnapMC, in the same run, as ratios.

For each volume, alternately (so a change in the host's load hits both alike), `--repeat` times:

  snapmc mesh VOL --iso V --snap 0.3                      --threads T --stats-json A -o A.ply
  snapmc mesh VOL --iso V --snap 0.3 --manifold           --threads T --stats-json M -o M.ply
  snapmc mesh VOL --iso V --snap 0.3 --manifold --improve --threads T --stats-json B -o B.ply

and one row of the best (smallest) of each figure over the repeats:

  SnapMC      mesh_s of A: loaded volume -> mesh in memory
  manifold, pillows, improve   the three steps' own seconds in B (manifold_s, pillows_s, improve_s)
  pipeline    mesh_s of B, the same span as A's
  ratio       pipeline / SnapMC (the issue's mark: <= 2)
  vs manifold pipeline / mesh_s of M (what the pass adds to the surface it runs on: SnapMC
              repaired, the input the issue has the pass run after)
  pass ratio  improve / SnapMC (the issue's mark: the pass costs at most SnapMC itself)
  command     whole-process wall clock of B / A (reading the volume and writing a binary PLY
              included: what `time snapmc mesh ...` shows a user)
  FE          vtkFlyingEdges3D's plain MC, one Update with 2 threads in a fresh Python process
              (bench/grid/vtk_bench.py --cold: the same one-shot conditions as mesh_s, fresh
              output pages included; at the volume's half-integer isovalue), best of the repeats,
              alternated with the runs above; empty without /usr/bin/python3's vtk module
  vs FE       pipeline / FE (the issue's mark: <= 2)

usage: bench/quality/speed.py [--build BUILD] [--data DIR] [--repeat N] [--threads T] [--only a,b]
"""
import argparse, json, os, subprocess, sys, tempfile, time

VOLUMES = {  # name: (nhdr under DATA, isovalue)
    "bonsai": ("bonsai/bonsai_256x256x256_uint8.nhdr", 30),
    "engine": ("engine/engine_256x256x128_uint8.nhdr", 100),
    "aneurism": ("aneurism/aneurism_256x256x256_uint8.nhdr", 100.5),
}


def run(cmd, js):
    t0 = time.perf_counter()
    r = subprocess.run(cmd + ["--stats-json", js], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")
    with open(js) as f:
        return json.load(f), wall


def flying_edges(here, data, name):
    """vtkFlyingEdges3D's cold Update time (s) on volume `name`, or None without VTK."""
    r = subprocess.run(["/usr/bin/python3", os.path.join(here, "..", "grid", "vtk_bench.py"), data, "--cold", name],
                       capture_output=True, text=True)
    parts = r.stdout.split()
    return float(parts[3]) if r.returncode == 0 and len(parts) >= 4 else None


def vtk_description():
    """`VTK <version>, SMP backend <name>` of /usr/bin/python3's vtk module, or None."""
    r = subprocess.run(["/usr/bin/python3", "-c", "import vtk; print(vtk.vtkVersion.GetVTKVersion(), "
                        "vtk.vtkSMPTools().GetBackend())"], capture_output=True, text=True)
    parts = r.stdout.split()
    return f"VTK {parts[0]}, SMP backend {parts[1]}" if r.returncode == 0 and len(parts) == 2 else None


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
    ap.add_argument("--data", default=os.path.join(here, "..", "..", "..", "shared", "data", "volumes"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", default="bonsai,engine")
    a = ap.parse_args()
    snapmc = os.path.join(a.build, "cli", "snapmc")
    names = [n for n in a.only.split(",") if n]
    for n in names:
        if n not in VOLUMES:
            sys.exit(f"speed.py: unknown volume '{n}' (known: {', '.join(VOLUMES)})")
    fe = vtk_description()
    print(f"`snapmc mesh --snap 0.3 --threads {a.threads}`, best of {a.repeat} alternated runs; FE: "
          f"{fe or 'no vtk module'} (always 2 threads asked)\n")
    print("| volume | SnapMC | manifold | pillows | improve | pipeline | ratio | vs manifold | pass ratio | command ratio "
          "| FE | vs FE |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    with tempfile.TemporaryDirectory() as work:
        for n in names:
            rel, iso = VOLUMES[n]
            src = os.path.join(a.data, rel)
            base = [snapmc, "mesh", src, "--iso", repr(iso), "--snap", "0.3", "--threads", str(a.threads)]
            best = {}
            keep = lambda k, v: best.__setitem__(k, min(v, best.get(k, float("inf"))))
            for _ in range(a.repeat):
                s, w = run(base + ["-o", os.path.join(work, "a.ply")], os.path.join(work, "a.json"))
                keep("snap", s["mesh_s"]), keep("snap_wall", w)
                s, w = run(base + ["--manifold", "-o", os.path.join(work, "m.ply")], os.path.join(work, "m.json"))
                keep("repaired", s["mesh_s"])
                s, w = run(base + ["--manifold", "--improve", "-o", os.path.join(work, "b.ply")],
                           os.path.join(work, "b.json"))
                for k in ("manifold_s", "pillows_s", "improve_s", "mesh_s"):
                    keep(k, s[k])
                keep("wall", w)
                fe = flying_edges(here, a.data, n)
                if fe is not None:
                    keep("fe", fe)
            print(f"| {n} | {best['snap']:.3f} s | {best['manifold_s']:.3f} s | {best['pillows_s']:.3f} s | "
                  f"{best['improve_s']:.3f} s | {best['mesh_s']:.3f} s | {best['mesh_s'] / best['snap']:.2f}× | "
                  f"{best['mesh_s'] / best['repaired']:.2f}× | "
                  f"{best['improve_s'] / best['snap']:.2f}× | {best['wall'] / best['snap_wall']:.2f}× | " +
                  (f"{best['fe']:.3f} s | {best['mesh_s'] / best['fe']:.2f}× |" if "fe" in best else " | |"))


if __name__ == "__main__":
    main()
