#!/usr/bin/env python3
"""Writes a partitioned tetrahedral mesh whose pieces stress the MPI halo: `snap.pvtu` and
`snap/snap_<k>.vtu` (and the same without global cell ids, `snap_noids.pvtu`) in OUT_DIR.

The mesh: a jittered grid of cubes, 6 tetrahedra each (Kuhn split), with values from a small
palette just off and exactly on the isovalues 1.0 and 1.5, so most points near the surface snap
and many faces are flat: with one layer of ghost cells, a ghost cell's outer point (no own cell
has it) decides duplicate pairs across pieces, and only its owner can label it. Pieces are
blocks of cubes, ghosts are every cell sharing a point with an own cell, points in each piece
in shuffled order. Written as ParaView writes pieces: PointData GlobalIds="GlobalPointIds",
CellData vtkGhostType (1 = ghost copy), GlobalCellIds; ASCII arrays. Standard library only.

Usage: make_partitioned.py OUT_DIR
"""
import os
import random
import sys

out = sys.argv[1]
N = 10          # points per axis
BLOCK = 3       # cubes per piece block along each axis
rng = random.Random(12)

pid = lambda i, j, k: i + N * (j + N * k)
points = []
for k in range(N):
    for j in range(N):
        for i in range(N):
            inner = all(0 < c < N - 1 for c in (i, j, k))
            jit = [rng.uniform(-0.25, 0.25) if inner else 0.0 for _ in range(3)]
            points.append((i + jit[0], j + jit[1], k + jit[2]))
palette = [0.0, 0.9, 1.0, 1.0, 1.1, 1.4, 1.5, 1.5, 1.6, 3.0]
values = [palette[rng.randrange(10)] for _ in points]

# Kuhn split: 6 tetrahedra around the diagonal 0-7 of each cube (conforming across cubes)
paths = [(1, 2, 4), (1, 4, 2), (2, 1, 4), (2, 4, 1), (4, 1, 2), (4, 2, 1)]
cells, piece_of = [], []
nb = (N - 1 + BLOCK - 1) // BLOCK
for k in range(N - 1):
    for j in range(N - 1):
        for i in range(N - 1):
            corner = lambda b: pid(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2 & 1))
            block = (i // BLOCK) + nb * ((j // BLOCK) + nb * (k // BLOCK))
            for a, b, c in paths:
                cells.append((corner(0), corner(a), corner(a | b), corner(7)))
                piece_of.append(block % 5)
PIECES = 5

cells_at = [[] for _ in points]
for c, cell in enumerate(cells):
    for p in cell:
        cells_at[p].append(c)


def piece(k):
    own = [c for c in range(len(cells)) if piece_of[c] == k]
    own_points = {p for c in own for p in cells[c]}
    ghost = sorted({c for p in own_points for c in cells_at[p] if piece_of[c] != k})
    rng.shuffle(ghost)
    order = [(c, 0) for c in own]
    for c in ghost:  # ghosts spliced in at random places, own cells in order
        order.insert(rng.randrange(len(order) + 1), (c, 1))
    local = sorted({p for c, _ in order for p in cells[c]})
    rng.shuffle(local)
    return order, local


def write_piece(path, order, local, with_ids):
    at = {p: i for i, p in enumerate(local)}
    with open(path, "w") as f:
        f.write('<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">\n<UnstructuredGrid>\n')
        f.write('<Piece NumberOfPoints="%d" NumberOfCells="%d">\n' % (len(local), len(order)))
        f.write('<PointData Scalars="f" GlobalIds="GlobalPointIds">\n')
        f.write('<DataArray type="Float64" Name="f" format="ascii">%s</DataArray>\n' % " ".join(repr(values[p]) for p in local))
        f.write('<DataArray type="Int64" Name="GlobalPointIds" format="ascii">%s</DataArray>\n' % " ".join(map(str, local)))
        f.write('</PointData>\n<CellData%s>\n' % (' GlobalIds="GlobalCellIds"' if with_ids else ""))
        f.write('<DataArray type="UInt8" Name="vtkGhostType" format="ascii">%s</DataArray>\n' % " ".join(str(g) for _, g in order))
        if with_ids:
            f.write('<DataArray type="Int64" Name="GlobalCellIds" format="ascii">%s</DataArray>\n' % " ".join(str(c) for c, _ in order))
        f.write('</CellData>\n<Points>\n<DataArray type="Float64" NumberOfComponents="3" format="ascii">')
        f.write(" ".join("%r %r %r" % points[p] for p in local))
        f.write('</DataArray>\n</Points>\n<Cells>\n<DataArray type="Int64" Name="connectivity" format="ascii">')
        f.write(" ".join(str(at[p]) for c, _ in order for p in cells[c]))
        f.write('</DataArray>\n<DataArray type="Int64" Name="offsets" format="ascii">')
        f.write(" ".join(str(4 * (i + 1)) for i in range(len(order))))
        f.write('</DataArray>\n<DataArray type="UInt8" Name="types" format="ascii">')
        f.write(" ".join("10" for _ in order))
        f.write('</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n')


def write_index(path, names, with_ids):
    with open(path, "w") as f:
        f.write('<VTKFile type="PUnstructuredGrid" version="1.0" byte_order="LittleEndian">\n')
        f.write('<PUnstructuredGrid GhostLevel="1">\n<PPointData Scalars="f" GlobalIds="GlobalPointIds">\n')
        f.write('<PDataArray type="Float64" Name="f"/>\n<PDataArray type="Int64" Name="GlobalPointIds"/>\n</PPointData>\n')
        f.write('<PCellData%s>\n<PDataArray type="UInt8" Name="vtkGhostType"/>\n' % (' GlobalIds="GlobalCellIds"' if with_ids else ""))
        if with_ids:
            f.write('<PDataArray type="Int64" Name="GlobalCellIds"/>\n')
        f.write('</PCellData>\n<PPoints><PDataArray type="Float64" NumberOfComponents="3"/></PPoints>\n')
        for n in names:
            f.write('<Piece Source="%s"/>\n' % n)
        f.write('</PUnstructuredGrid>\n</VTKFile>\n')


for name, with_ids in (("snap", True), ("snap_noids", False)):
    os.makedirs(os.path.join(out, name), exist_ok=True)
    names = []
    for k in range(PIECES):
        order, local = piece(k)
        names.append("%s/%s_%d.vtu" % (name, name, k))
        write_piece(os.path.join(out, names[-1]), order, local, with_ids)
    write_index(os.path.join(out, name + ".pvtu"), names, with_ids)
