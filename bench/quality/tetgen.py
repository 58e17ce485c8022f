#!/usr/bin/env python3
"""The quality pass on tetgen meshes it was never tuned on: seeded curved and non-convex parts,
tetrahedralised by tetgen, judged by the issue's marks for tetrahedral meshes.

Each seed makes three parts: a torus (curved, non-convex, a hole), an L-shaped block with a
notch (flat faces, a concave edge: CAD-like) and a blob (the unsnapped isosurface of a few
Gaussian bumps: organic, concave in places); each is tetrahedralised three ways:

  tetgen -pq1.414a<V>  tetgen's quality bound (radius-edge) and a volume bound: slivers remain
  tetgen -pa<V>        the volume bound only: slivers and flat tets throughout
  tetgen -p            no Steiner points at all: every tet spans the part (the extreme case)

and three point fields on it (distance from a random centre, a gyroid of random phase, a random
linear function), each contoured at its 25 / 50 / 75 % quantile, so most surfaces are cut by the
part's boundary. For each case:

  snapmc mesh M.vtu --field F --iso V                                   (the unsnapped surface)
  snapmc mesh M.vtu --field F --iso V --snap 0.3 --manifold --improve   --stats-json S

and one row: triangles, min angle before -> after, triangles left below 20 degrees, and H/h: the
directed Hausdorff distance to and from the unsnapped surface, each sample's distance divided
by the local mean edge length h there (the mean length of the tet edges at the 8 mesh points
nearest to the sample: one point's own edges jump by 2x between neighbours in a graded mesh),
for SnapMC alone and after the pass. Marks: min angle >= 15, no
degenerate, duplicate or non-manifold triangle, H/h to the unsnapped surface <= 0.5.

usage: bench/quality/tetgen.py [--build BUILD] [--seed S] [--kinds pq,pa,p] [--out DIR]
Needs tetgen (Debian tetgen), NumPy, SciPy and meshio (python3-numpy, python3-scipy,
python3-meshio); run it with /usr/bin/python3.
"""
import argparse, json, os, shutil, subprocess, sys, tempfile

import meshio
import numpy as np
from scipy.spatial import cKDTree


# ---- parts (closed surfaces as OFF) ------------------------------------------------------------

def write_off(path, V, F):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(V)} {len(F)} 0\n")
        f.writelines(f"{v[0]:.17g} {v[1]:.17g} {v[2]:.17g}\n" for v in V)
        f.writelines(f"{len(t)} " + " ".join(map(str, t)) + "\n" for t in F)


def torus(rng, path):
    R, r = 3.0, rng.uniform(0.9, 1.4)
    nu, nv = int(rng.integers(36, 56)), int(rng.integers(14, 22))
    u = 2 * np.pi * np.arange(nu) / nu
    v = 2 * np.pi * np.arange(nv) / nv
    V = [((R + r * np.cos(b)) * np.cos(a), (R + r * np.cos(b)) * np.sin(a), r * np.sin(b)) for a in u for b in v]
    F = []
    for i in range(nu):
        for j in range(nv):
            a, b = i * nv + j, ((i + 1) % nu) * nv + j
            c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
            F += [(a, b, c), (a, c, d)]
    write_off(path, V, F)


def lblock(rng, path):
    a, b = rng.uniform(1.5, 2.5), rng.uniform(1.5, 2.5)
    xy = [(0, 0), (6, 0), (6, a), (b, a), (b, 5), (0, 5)]
    n, h = len(xy), rng.uniform(2, 4)
    V = [(x, y, 0.0) for x, y in xy] + [(x, y, h) for x, y in xy]
    F = [tuple(reversed(range(n))), tuple(range(n, 2 * n))] + [(i, (i + 1) % n, n + (i + 1) % n, n + i) for i in range(n)]
    write_off(path, V, F)


def blob(rng, path, snapmc, work):
    n = 20
    z, y, x = np.meshgrid(*[np.arange(n)] * 3, indexing="ij")
    f = np.zeros((n, n, n))
    for _ in range(int(rng.integers(3, 6))):
        c = rng.uniform(6, 14, 3)
        s = rng.uniform(1.8, 3.2)
        f += np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) / (2 * s * s))
    raw = os.path.join(work, "blob.raw")
    f.astype(np.float32).tofile(raw)
    subprocess.run([snapmc, "mesh", raw, "--dims", "20", "20", "20", "--type", "float32", "--iso", "0.3123", "-o", path],
                   check=True, capture_output=True)


# ---- tetgen -> .vtu with fields -----------------------------------------------------------------

def read_tetgen(base):
    def rows(path):
        with open(path) as f:
            return [l.split() for l in f if l.strip() and not l.lstrip().startswith("#")]
    N, E = rows(base + ".node"), rows(base + ".ele")
    n, m = int(N[0][0]), int(E[0][0])
    first = int(N[1][0])
    P = np.array([[float(x) for x in r[1:4]] for r in N[1:1 + n]])
    T = np.array([[int(x) - first for x in r[1:5]] for r in E[1:1 + m]])
    return P, T


def fields(rng, P):
    lo, hi = P.min(0), P.max(0)
    c = rng.uniform(lo, hi)
    d = P - c
    k = 2 * np.pi / ((hi - lo).max() / rng.uniform(1.5, 3))
    ph = rng.uniform(0, 2 * np.pi, 3)
    g = (np.sin(k * d[:, 0] + ph[0]) * np.cos(k * d[:, 1] + ph[1]) + np.sin(k * d[:, 1] + ph[1]) * np.cos(k * d[:, 2] + ph[2]) +
         np.sin(k * d[:, 2] + ph[2]) * np.cos(k * d[:, 0] + ph[0]))
    w = rng.normal(size=3)
    return {"radius": np.sqrt((d ** 2).sum(1)), "gyroid": g, "plane": d @ (w / np.linalg.norm(w))}


def tetrahedralise(off, flags, out, rng):
    r = subprocess.run(["tetgen", flags + "Q", off], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"tetgen {flags} {off}: {r.stdout[-500:]} {r.stderr[-500:]}")
    base = off[:-4] + ".1"
    P, T = read_tetgen(base)
    for ext in (".node", ".ele", ".face", ".edge"):
        if os.path.exists(base + ext):
            os.remove(base + ext)
    meshio.write(out, meshio.Mesh(P, [("tetra", T)], point_data=fields(rng, P)), compression="zlib")
    return P, T


# ---- distances relative to the local edge length -------------------------------------------------

def point_triangle_distance(p, a, b, c):
    """Distance from each p to triangle (a, b, c), row by row (Ericson 5.1.5, vectorised)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = p - b
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = p - c
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(all="ignore"):
        den = va + vb + vc
        q = a + ab * (vb / den)[:, None] + ac * (vc / den)[:, None]
        for m, val in (((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * (d1 / (d1 - d3))[:, None]),
                       ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * (d2 / (d2 - d6))[:, None]),
                       ((va <= 0) & (d4 >= d3) & (d5 >= d6), b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]),
                       ((d1 <= 0) & (d2 <= 0), a), ((d3 >= 0) & (d4 <= d3), b), ((d6 >= 0) & (d5 <= d6), c)):
            q[m] = val[m]
    return np.sqrt(((p - q) ** 2).sum(1))


def samples(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return np.vstack([V, (a + b + c) / 3, (a + b) / 2, (b + c) / 2, (c + a) / 2])


def distance_to(P, V, F, k=24):
    """Distance from each P to the surface (V, F): exact against the k triangles whose centroids
    are nearest (ample for surfaces this fine)."""
    cen = (V[F[:, 0]] + V[F[:, 1]] + V[F[:, 2]]) / 3
    k = min(k, len(F))
    _, idx = cKDTree(cen).query(P, k=k)
    idx = idx.reshape(len(P), -1)
    best = np.full(len(P), np.inf)
    for j in range(idx.shape[1]):
        t = F[idx[:, j]]
        best = np.minimum(best, point_triangle_distance(P, V[t[:, 0]], V[t[:, 1]], V[t[:, 2]]))
    return best


def local_lengths(P, T):
    E = np.vstack([T[:, [i, j]] for i in range(4) for j in range(i + 1, 4)])
    L = np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1)
    s, n = np.zeros(len(P)), np.zeros(len(P))
    for c in (0, 1):
        np.add.at(s, E[:, c], L)
        np.add.at(n, E[:, c], 1)
    return cKDTree(P), s / np.maximum(n, 1)


def relative_hausdorff(A, B, tree, h, k=8):
    """max over samples of A of (distance to B) / (local mean edge length at the sample); inf
    when only one of them is empty."""
    if len(A[1]) == 0 or len(B[1]) == 0:
        return 0.0 if len(A[1]) == len(B[1]) else float("inf")
    P = samples(*A)
    _, i = tree.query(P, k=min(k, len(h)))
    return float((distance_to(P, *B) / h[i.reshape(len(P), -1)].mean(1)).max())


# ---- the run -----------------------------------------------------------------------------------

def mesh(snapmc, vtu, field, iso, extra, out, js=None):
    cmd = [snapmc, "mesh", vtu, "--field", field, "--iso", repr(iso), "-o", out] + extra
    if js:
        cmd += ["--stats-json", js]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")
    m = meshio.read(out)
    tri = m.cells_dict.get("triangle", np.zeros((0, 3), int))
    return (m.points.astype(float), tri), (json.load(open(js)) if js else None)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kinds", default="pq,pa,p", help="tetgen runs: pq (-pq1.414a<V>), pa (-pa<V>), p (-p)")
    ap.add_argument("--out", help="keep the meshes and surfaces here")
    a = ap.parse_args()
    snapmc = os.path.join(a.build, "cli", "snapmc")
    if not os.access(snapmc, os.X_OK):
        sys.exit(f"tetgen.py: no snapmc at {snapmc} (build it, or give --build)")
    if not shutil.which("tetgen"):
        sys.exit("tetgen.py: needs tetgen on PATH (Debian: apt-get install tetgen)")
    kinds = [k for k in a.kinds.split(",") if k]
    for k in kinds:
        if k not in ("pq", "pa", "p"):
            sys.exit(f"tetgen.py: unknown kind '{k}' (known: pq, pa, p)")
    rng = np.random.default_rng(a.seed)
    work = a.out or tempfile.mkdtemp(prefix="snapmc_tetgen_")
    os.makedirs(work, exist_ok=True)
    print(f"seed {a.seed}: `snapmc mesh M --field F --iso V --snap 0.3 --manifold --improve` on tetgen meshes\n")
    print("| part | tetgen | tets | field, quantile | triangles | min angle SnapMC → improve | < 20° left "
          "| H/h to unsnapped SnapMC → improve | H/h from unsnapped SnapMC → improve | verdict |")
    print("|---|---|---:|---|---:|---|---:|---|---|---|")
    total = passed = 0
    try:
        for part in ("torus", "lblock", "blob"):
            off = os.path.join(work, f"{part}.off")
            {"torus": lambda: torus(rng, off), "lblock": lambda: lblock(rng, off),
             "blob": lambda: blob(rng, off, snapmc, work)}[part]()
            for kind in kinds:
                vol = {"torus": "0.02", "lblock": "0.05", "blob": "2"}[part]
                flags = {"pq": "-pq1.414a" + vol, "pa": "-pa" + vol, "p": "-p"}[kind]
                vtu = os.path.join(work, f"{part}_{kind}.vtu")
                P, T = tetrahedralise(off, flags, vtu, rng)
                tree, h = local_lengths(P, T)
                values = meshio.read(vtu).point_data
                for field in ("radius", "gyroid", "plane"):
                    v = values[field]
                    for q in (0.25, 0.5, 0.75):
                        iso = float(np.quantile(v, q))
                        U, _ = mesh(snapmc, vtu, field, iso, [], os.path.join(work, "u.ply"))
                        if len(U[1]) == 0:
                            continue  # (a quantile on a plateau of the field)
                        A, _ = mesh(snapmc, vtu, field, iso, ["--snap", "0.3", "--manifold"], os.path.join(work, "a.ply"))
                        B, s = mesh(snapmc, vtu, field, iso, ["--snap", "0.3", "--manifold", "--improve"],
                                    os.path.join(work, "b.ply"), os.path.join(work, "b.json"))
                        to = (relative_hausdorff(A, U, tree, h), relative_hausdorff(B, U, tree, h))
                        fr = (relative_hausdorff(U, A, tree, h), relative_hausdorff(U, B, tree, h))
                        short = []
                        if s["min_angle_deg"] < 15:
                            short.append("angle")
                        nmv = s.get("quality", {}).get("non_manifold_vertices", s.get("non_manifold_vertices", 0))
                        if s["degenerate_triangles"] or s["duplicate_triangles"] or s["non_manifold_edges"] or nmv:
                            short.append("invariants")
                        if to[1] > 0.5:
                            short.append("H/h" + (" (SnapMC's own)" if to[0] > 0.5 else ""))
                        total += 1
                        passed += not short
                        print(f"| {part} | {flags} | {len(T):,} | {field}, {q:.2f} | {s['triangles']:,} | "
                              f"{s['improve_min_angle_before_deg']:.2f}° → {s['min_angle_deg']:.2f}° | "
                              f"{s['improve_remaining_below_target']} | {to[0]:.3f} → {to[1]:.3f} | {fr[0]:.3f} → {fr[1]:.3f} | "
                              f"{'meets the marks' if not short else 'short: ' + ', '.join(short)} |", flush=True)
    finally:
        if not a.out:
            shutil.rmtree(work, ignore_errors=True)
    print(f"\n{passed} of {total} meet every mark.")


if __name__ == "__main__":
    main()
