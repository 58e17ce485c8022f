#!/usr/bin/env python3
"""Manifold repair on every shared volume: `snapmc mesh --snap g --manifold` for g = 0.1 ... 0.5,
checked with `snapmc quality`. The second run keeps the pillows (`--manifold --keep-pillows`):
no non-manifold edge or vertex, no inconsistently oriented edge, and the same triangle count and
min/max angles as without --manifold. The third is `--manifold` as users get it, pillows dropped
(closed zero-volume pieces of reverse-twin pairs, the only duplicates ungluing leaves, see
repair/pillows.hpp): no duplicate may remain and nothing else may change. Prints one row per run and the time
--manifold adds. A run fails on any non-manifold edge or vertex, inconsistent edge, changed
count or angle, or a duplicate left after the pillows are dropped.

usage: bench/paper/manifold_sweep.py [--build BUILD] [--data DATA_DIR] [--only NAME]
"""
import argparse, glob, json, os, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ISO = {"aneurism": 100, "bonsai": 30, "engine": 100, "fuel": 80, "silicium": 130.5, "marschner_lobb_41x41x41_uint8": 100,
       "marschner_lobb_41x41x41_float32": 0.5, "skull_cgal": 2.9, "nucleon": 100, "neghip": 100, "hydrogen_orbital": 0.1,
       "headsq": 1000}


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "..", "shared", "data", "volumes"))
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    snapmc = os.path.join(a.build, "cli", "snapmc")
    tmp = tempfile.mkdtemp(prefix="snapmc_manifold_")
    bad = 0
    print("| volume | iso | γ | triangles | non-manifold edges before → after | duplicates before → after | after: nm vertices / inconsistent / boundary | angles equal | --drop-pillows: removed / duplicates / boundary | mesh s | +manifold s |")
    print("|---|---:|---:|---:|---|---|---|---|---|---:|---:|")
    for nhdr in sorted(glob.glob(os.path.join(a.data, "*", "*.nhdr"))):
        stem = os.path.basename(nhdr)[:-5]
        key = next((k for k in ISO if stem.startswith(k)), None)
        if key is None or (a.only and a.only not in stem):
            continue
        iso = ISO[key]
        for g in (0.1, 0.2, 0.3, 0.4, 0.5):
            o1, o2 = os.path.join(tmp, "a.ply"), os.path.join(tmp, "b.ply")
            run([snapmc, "mesh", nhdr, "--iso", str(iso), "--snap", str(g), "-o", o1, "--stats-json", o1 + ".json"])
            run([snapmc, "mesh", nhdr, "--iso", str(iso), "--snap", str(g), "--manifold", "--keep-pillows", "-o", o2, "--stats-json", o2 + ".json"])
            o3 = os.path.join(tmp, "c.ply")
            run([snapmc, "mesh", nhdr, "--iso", str(iso), "--snap", str(g), "--manifold", "-o", o3,
                 "--stats-json", o3 + ".json"])
            s1, s2, s3 = (json.load(open(o + ".json")) for o in (o1, o2, o3))
            q = json.loads(run([snapmc, "quality", o1, o2, "--json"]))["meshes"]
            q3 = json.loads(run([snapmc, "quality", o3, "--json"]))["meshes"][0]["quality"]
            q1, q2 = q[0]["quality"], q[1]["quality"]
            same = (q1["triangles"] == q2["triangles"] and q1["min_angle_deg"] == q2["min_angle_deg"]
                    and q1["max_angle_deg"] == q2["max_angle_deg"])
            okm = (q2["non_manifold_edges"] == 0 and q2["non_manifold_vertices"] == 0 and q2["inconsistent_edges"] == 0)
            removed = s3["pillow_triangles_removed"]
            okp = (q3["duplicate_triangles"] == 0 and q3["non_manifold_edges"] == 0 and q3["non_manifold_vertices"] == 0
                   and q3["boundary_edges"] == q2["boundary_edges"] and q3["triangles"] + removed == q2["triangles"]
                   and removed == q2["duplicate_triangles"])
            okm = okm and okp
            bad += 0 if (same and okm) else 1
            print(f"| {stem} | {iso} | {g} | {q2['triangles']:,} | {q1['non_manifold_edges']} → {q2['non_manifold_edges']} | "
                  f"{q1['duplicate_triangles']} → {q2['duplicate_triangles']} | {q2['non_manifold_vertices']} / "
                  f"{q2['inconsistent_edges']} / {q2['boundary_edges']} | {'yes' if same else 'NO'} | "
                  f"{removed} / {q3['duplicate_triangles']} / {q3['boundary_edges']} | {s1['mesh_s']:.3f} | "
                  f"{s2['manifold_s']:.3f} |{'' if okm else ' FAIL'}")
    print(f"\n{bad} failing runs")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
