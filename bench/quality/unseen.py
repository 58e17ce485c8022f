#!/usr/bin/env python3
"""The quality pass on volumes it was never tuned on: generated, seeded, judged by the issue's marks.

Each volume is a sum of 6-20 Gaussian bumps of random sign, centre and width on a random grid
(40-71 points a side) plus a little white noise, stored as uint8, float32 or int16 (every fourth
one with an anisotropic z spacing of 0.6, 1.7 or 2.5), at a random isovalue: thin parts, pinches,
ties (integer types) and surfaces cut by the box, the cases that stop a quality pass. For each:

  snapmc mesh VOL --iso V --snap 0.3 --manifold            --distances --stats-json A
  snapmc mesh VOL --iso V --snap 0.3 --manifold --improve  --distances --stats-json B

and one row: triangles, min angle before -> after, the Hausdorff distances to and from the
unsnapped extended-MC surface (grid units of the smallest spacing) of both, the triangles left
below 20 degrees, and the verdict against the marks: min angle >= 20, no degenerate, duplicate or
non-manifold, both distances at most SnapMC's own + 0.1.

With --keep-components both runs add --keep-components, and the marks are that flag's: the
unsnapped surface within one grid unit of the output (H from unsnapped <= 1) before and after the
pass, min angle >= 20 after it, no degenerate, duplicate or non-manifold triangle.

usage: bench/quality/unseen.py [--build BUILD] [--seed S] [--count N] [--out DIR] [--keep-components]
Needs NumPy (Debian python3-numpy).
"""
import argparse, json, os, subprocess, sys, tempfile

import numpy as np


def generate(rng, i, out):
    n = [int(x) for x in rng.integers(40, 72, 3)]
    z, y, x = np.meshgrid(*[np.arange(k) for k in n[::-1]], indexing="ij")
    f = np.zeros(n[::-1])
    for _ in range(int(rng.integers(6, 20))):
        c = [rng.uniform(0, k) for k in n]
        s = rng.uniform(1.5, 8)
        f += rng.uniform(-1, 1) * np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) / (2 * s * s))
    f += 0.05 * rng.standard_normal(f.shape)
    kind = ["uint8", "float32", "int16"][i % 3]
    if kind == "uint8":
        a = np.clip((f - f.min()) / (f.max() - f.min()) * 255, 0, 255).astype(np.uint8)
        iso = float(int(rng.integers(60, 200))) + (0.5 if i % 2 else 0)
    elif kind == "int16":
        a = (f * 2000).astype(np.int16)
        iso = float(int(rng.integers(-300, 300)))
    else:
        a = f.astype(np.float32)
        iso = float(rng.uniform(-0.3, 0.3))
    sp = [1.0, 1.0, 1.0] if i % 4 else [1.0, 1.0, float(rng.choice([0.6, 1.7, 2.5]))]
    name = f"v{i}_{kind}"
    a.tofile(os.path.join(out, name + ".raw"))
    with open(os.path.join(out, name + ".nhdr"), "w") as h:
        h.write(f"NRRD0004\ntype: {kind}\ndimension: 3\nsizes: {n[0]} {n[1]} {n[2]}\n"
                f"spacings: {sp[0]} {sp[1]} {sp[2]}\nendian: little\nencoding: raw\ndata file: {name}.raw\n")
    return name, iso, sp


def mesh(snapmc, src, iso, extra, work):
    js = os.path.join(work, "stats.json")
    cmd = [snapmc, "mesh", src, "--iso", repr(iso), "--snap", "0.3", "--manifold", "--distances",
           "--stats-json", js, "-o", os.path.join(work, "out.ply")] + extra
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")
    with open(js) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--count", type=int, default=8)
    ap.add_argument("--out", help="keep the volumes in this folder (default: a temporary one)")
    ap.add_argument("--keep-components", action="store_true", help="judge --keep-components (see above)")
    a = ap.parse_args()
    snapmc = os.path.join(a.build, "cli", "snapmc")
    if not os.access(snapmc, os.X_OK):
        sys.exit(f"unseen.py: no snapmc at {snapmc} (build it, or give --build)")
    work = a.out or tempfile.mkdtemp(prefix="snapmc_unseen_")
    os.makedirs(work, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    print(f"seed {a.seed}, {a.count} volumes in {work}{', --keep-components' if a.keep_components else ''}\n")
    print("| volume | spacing | iso | triangles | min angle SnapMC → improve | < 20° left | "
          "H to unsnapped | H from unsnapped | verdict |")
    print("|---|---|---:|---:|---|---:|---|---|---|")
    passed = 0
    for i in range(a.count):
        name, iso, sp = generate(rng, i, work)
        src = os.path.join(work, name + ".nhdr")
        keep = ["--keep-components"] if a.keep_components else []
        s, b = mesh(snapmc, src, iso, keep, work), mesh(snapmc, src, iso, keep + ["--improve"], work)
        ok = (b["min_angle_deg"] >= 20 and b["degenerate_triangles"] == 0 and b["duplicate_triangles"] == 0
              and b["non_manifold_edges"] == 0)
        if a.keep_components:
            ok = ok and s["hausdorff_from_unsnapped"] <= 1 and b["hausdorff_from_unsnapped"] <= 1
        else:
            ok = (ok and b["hausdorff_to_unsnapped"] <= s["hausdorff_to_unsnapped"] + 0.1
                  and b["hausdorff_from_unsnapped"] <= s["hausdorff_from_unsnapped"] + 0.1)
        passed += ok
        print(f"| {name} | {sp[0]:g}, {sp[1]:g}, {sp[2]:g} | {iso:.6g} | {b['triangles']:,} | "
              f"{s['min_angle_deg']:.2f}° → {b['min_angle_deg']:.2f}° | {b['improve_remaining_below_target']} | "
              f"{s['hausdorff_to_unsnapped']:.3f} → {b['hausdorff_to_unsnapped']:.3f} | "
              f"{s['hausdorff_from_unsnapped']:.3f} → {b['hausdorff_from_unsnapped']:.3f} | "
              f"{'meets the marks' if ok else 'short'} |")
    print(f"\n{passed} of {a.count} meet every mark.")


if __name__ == "__main__":
    main()
