#!/usr/bin/env python3
"""Reproduce the SnapMC paper's Tables 2, 3 and 4 with the `snapmc` CLI on the shared volumes.

Table 2: triangle counts and meshing times (file I/O excluded: the CLI's `mesh_s`) of classic
Marching Cubes, the extended table and SnapMC gamma = 0.3 at the paper's isovalues.
Table 4: SnapMC 0.3 quality (grid units) and the directed Hausdorff distance from the SnapMC
surface to the Marching Cubes surface, both extracted at isovalue + 0.01 as the paper does.
Table 3: the same figures for gamma = 0.1 ... 0.4, with mean and RMS distances.

usage: bench/paper/run.py [--build BUILD] [--data DATA_DIR] [--only NAME] [--tables 2,3,4]
"""
import argparse, json, os, re, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
VOLUMES = [  # name, file, isovalue (paper), spacing unit
    ("aneurism", "aneurism/aneurism_256x256x256_uint8.nhdr", 100),
    ("bonsai", "bonsai/bonsai_256x256x256_uint8.nhdr", 30),
    ("engine", "engine/engine_256x256x128_uint8.nhdr", 100),
    ("fuel", "fuel/fuel_64x64x64_uint8.nhdr", 80),
    ("silicium", "silicium/silicium_98x34x34_uint8.nhdr", 130.5),
    ("marschner-lobb", "marschner_lobb/marschner_lobb_41x41x41_uint8.nhdr", 100),
]


def spacing_of(nhdr):
    for line in open(nhdr):
        m = re.match(r"spacings:\s*(.*)", line)
        if m:
            return min(float(x) for x in m.group(1).split())
    return 1.0


def mesh(snapmc, src, iso, out, extra):
    js = out + ".json"
    subprocess.run([snapmc, "mesh", src, "--iso", repr(iso), "-o", out, "--stats-json", js, "--threads", "2"] + extra,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(js) as f:
        return json.load(f)


def distance(snapmc, a, ref, unit):
    r = subprocess.run([snapmc, "quality", a, "--ref", ref, "--json", "--unit", repr(unit)], check=True,
                       capture_output=True, text=True)
    d = json.loads(r.stdout)["meshes"][0]["reference"]["to_reference"]
    return d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "..", "shared", "data", "volumes"))
    ap.add_argument("--only", default="")
    ap.add_argument("--tables", default="2,4,3")
    a = ap.parse_args()
    snapmc = os.path.join(a.build, "cli", "snapmc")
    if not os.access(snapmc, os.X_OK):
        sys.exit(f"run.py: {snapmc} is not built")
    tables = a.tables.split(",")
    vols = [v for v in VOLUMES if not a.only or v[0] == a.only]
    tmp = tempfile.mkdtemp(prefix="snapmc_paper_")
    present = []
    for name, rel, iso in vols:
        path = os.path.join(a.data, rel)
        if not os.path.exists(path):
            print(f"run.py: {path} missing: {name} skipped", file=sys.stderr)
            continue
        present.append((name, path, iso, spacing_of(path)))

    if "2" in tables:
        print("\nTable 2: triangles and meshing time (s, 2 threads, no file I/O)\n")
        print("| volume | isovalue | classic MC | time | extended | time | SnapMC 0.3 | time | reduction |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for name, path, iso, unit in present:
            o = os.path.join(tmp, name + ".ply")
            c = mesh(snapmc, path, iso, o, ["--classic"])
            e = mesh(snapmc, path, iso, o, [])
            s = mesh(snapmc, path, iso, o, ["--snap", "0.3"])
            red = 100.0 * (1 - s["triangles"] / c["triangles"]) if c["triangles"] else 0
            print(f"| {name} | {iso} | {c['triangles']:,} | {c['mesh_s']:.3f} | {e['triangles']:,} | {e['mesh_s']:.3f} | "
                  f"{s['triangles']:,} | {s['mesh_s']:.3f} | {red:.0f} % |")

    def quality_rows(gammas, with_mean):
        for name, path, iso, unit in present:
            mc = os.path.join(tmp, name + "_mc.ply")
            mesh(snapmc, path, iso + 0.01, mc, [])
            for g in gammas:
                o = os.path.join(tmp, f"{name}_{g}.ply")
                q = mesh(snapmc, path, iso, o, ["--snap", str(g)])
                o2 = os.path.join(tmp, f"{name}_{g}_d.ply")
                mesh(snapmc, path, iso + 0.01, o2, ["--snap", str(g)])
                d = distance(snapmc, o2, mc, unit)
                row = (f"| {name} | {iso} | {g} | {q['min_edge_length']:.3f} | {q['min_area']:.3f} | {q['min_angle_deg']:.2f} | "
                       f"{q['max_angle_deg']:.2f} | {q['min_radius_ratio']:.2f} | {q['degenerate_triangles']} | {d['hausdorff']:.2f}")
                if with_mean:
                    row += f" | {d['mean']:.3f} | {d['rms']:.3f}"
                print(row + " |")

    if "4" in tables:
        print("\nTable 4: SnapMC gamma = 0.3 quality (grid units); directed Hausdorff SnapMC -> MC at isovalue + 0.01\n")
        print("| volume | isovalue | gamma | min edge | min area | min angle | max angle | min radius ratio | degenerate | Hausdorff |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        quality_rows([0.3], False)
    if "3" in tables:
        print("\nTable 3: quality and directed distances (SnapMC -> MC, isovalue + 0.01) for gamma = 0.1 ... 0.4\n")
        print("| volume | isovalue | gamma | min edge | min area | min angle | max angle | min radius ratio | degenerate | Hausdorff | mean | RMS |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        quality_rows([0.1, 0.2, 0.3, 0.4], True)


if __name__ == "__main__":
    main()
