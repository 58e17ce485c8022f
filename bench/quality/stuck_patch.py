#!/usr/bin/env python3
"""Draws, as SVG, the neighbourhood of the worst triangle a surface still has below an angle.

For the README's "where the pass stops" figure. The figure is about one point: the worst
triangle's vertex that has copies (the manifold repair's copies where sheets touch), else its
first corner. One panel per copy: the triangles around it and one ring more, seen along that
sheet's own normal; triangles below the angle red (with their smallest angle), the copy's own
triangles blue, vertices with copies circled, boundary edges thick. A title's '|' breaks a line.

usage: bench/quality/stuck_patch.py SURFACE.obj OUT.svg [--below DEG] [--title TEXT]
(`snapmc mesh ... -o SURFACE.obj` writes the OBJ.)
"""
import argparse, math, sys
from collections import Counter, defaultdict


def load_obj(path):
    pts, tris = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                pts.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith("f "):
                tris.append(tuple(int(x.split("/")[0]) - 1 for x in line.split()[1:4]))
    return pts, tris


def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def norm(a): return math.sqrt(dot(a, a))


def min_angle(p, t):
    a, b, c = (p[i] for i in t)
    best = 180.0
    for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
        u, v = sub(y, x), sub(z, x)
        best = min(best, math.degrees(math.atan2(norm(cross(u, v)), dot(u, v))))
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("surface")
    ap.add_argument("svg")
    ap.add_argument("--below", type=float, default=20.0)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    P, T = load_obj(a.surface)
    angles = [min_angle(P, t) for t in T]
    worst = min(range(len(T)), key=lambda i: angles[i])
    if angles[worst] >= a.below:
        sys.exit(f"stuck_patch.py: no triangle below {a.below} degrees in {a.surface}")
    star = defaultdict(list)
    for i, t in enumerate(T):
        for v in t:
            star[v].append(i)
    edges = Counter(tuple(sorted((t[k], t[(k + 1) % 3]))) for t in T for k in range(3))
    at_pos = defaultdict(list)
    for v in range(len(P)):
        at_pos[P[v]].append(v)
    # The vertex the figure is about: the worst triangle's vertex with copies, if any (one panel
    # per copy: each sheet seen along its own normal), else its corner at the smallest angle.
    centre = next((v for v in T[worst] if len(at_pos[P[v]]) > 1), None)
    group = at_pos[P[centre]] if centre is not None else [T[worst][0]]
    panels = []
    for c in group:
        patch = set(star[c])
        patch |= {i for v in {v for i in patch for v in T[i]} for i in star[v]}
        panels.append((c, patch))
    size, pad = 420, 28
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size * len(panels)}" height="{size + 56}" font-family="sans-serif">',
           '<rect width="100%" height="100%" fill="white"/>']
    for k, line in enumerate(a.title.split("|")):
        out.append(f'<text x="{pad}" y="{size + 18 + 16 * k}" font-size="13">{line.strip()}</text>')
    for j, (c, patch) in enumerate(panels):
        ring = {v for i in patch for v in T[i]}
        n = [0.0, 0.0, 0.0]
        for i in star[c]:
            w = cross(sub(P[T[i][1]], P[T[i][0]]), sub(P[T[i][2]], P[T[i][0]]))
            n = [n[k] + w[k] for k in range(3)]
        n = [x / (norm(n) or 1) for x in n]
        e = (1, 0, 0) if abs(n[0]) < 0.9 else (0, 1, 0)
        u = cross(n, e); u = [x / norm(u) for x in u]
        w = cross(n, u)
        xy = {v: (dot(P[v], u), dot(P[v], w)) for v in ring}
        xs, ys = [p[0] for p in xy.values()], [p[1] for p in xy.values()]
        sc = (size - 2 * pad) / max(max(xs) - min(xs), max(ys) - min(ys), 1e-12)
        def at(v): return (j * size + pad + (xy[v][0] - min(xs)) * sc, size - pad - (xy[v][1] - min(ys)) * sc)
        out.append(f'<text x="{j * size + pad}" y="18" font-size="12">sheet {j + 1} (copy {j + 1} of the point: big ring)</text>')
        for i in sorted(patch, key=lambda i: (angles[i] < a.below, c in T[i])):
            pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in (at(v) for v in T[i]))
            bad = angles[i] < a.below
            fill = "#f4a3a3" if bad else ("#d9e4f5" if c in T[i] else "#f3f5f8")
            out.append(f'<polygon points="{pts}" fill="{fill}" stroke="#556" stroke-width="1"/>')
            if bad:
                cx = sum(at(v)[0] for v in T[i]) / 3
                cy = sum(at(v)[1] for v in T[i]) / 3
                out.append(f'<text x="{cx:.1f}" y="{cy:.1f}" font-size="11" text-anchor="middle">{angles[i]:.1f}°</text>')
        for i in patch:
            for k in range(3):
                ed = tuple(sorted((T[i][k], T[i][(k + 1) % 3])))
                if edges[ed] == 1:
                    (x1, y1), (x2, y2) = at(ed[0]), at(ed[1])
                    out.append(f'<line x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}" stroke="black" stroke-width="3"/>')
        for v in ring:
            if len(at_pos[P[v]]) > 1:
                x, y = at(v)
                out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{7 if v == c else 4}" fill="none" stroke="#2a5bd7" stroke-width="2"/>')
    out.append("</svg>")
    with open(a.svg, "w") as f:
        f.write("\n".join(out) + "\n")
    print(f"{a.svg}: worst triangle {worst} ({angles[worst]:.2f}°), {len(panels)} panel(s); "
          f"{sum(1 for x in angles if x < a.below)} below {a.below:g}° in all")


if __name__ == "__main__":
    main()
