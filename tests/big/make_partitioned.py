#!/usr/bin/env python3
"""Writes partitioned meshes whose pieces stress the MPI path, in OUT_DIR: `snap.pvtu` and
`snap/snap_<k>.vtu`, a tetrahedral mesh (and the same without global cell ids, `snap_noids`);
`poly`, the grid's cubes as VTK polyhedra (42, the catalogue cube); `poly_odd`, the same with one
polyhedron of a type outside the catalogue (a cube with a pyramid cap). Every piece
also has a point no cell uses (as exporters leave them).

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
palette = [0.0, 0.9, 1.0, 1.0, 1.1, 1.4, 1.5, 1.5, 1.6, 3.0]
PIECES = 5
# Kuhn split: 6 tetrahedra around the diagonal 0-7 of each cube (conforming across cubes)
paths = [(1, 2, 4), (1, 4, 2), (2, 1, 4), (2, 4, 1), (4, 1, 2), (4, 2, 1)]
CUBE_FACES = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]


def build(kind):
    """points, values, cells (point tuples), faces (per cell: None or its faces), piece of each cell"""
    points = []
    for k in range(N):
        for j in range(N):
            for i in range(N):
                inner = kind == "tets" and all(0 < c < N - 1 for c in (i, j, k))
                jit = [rng.uniform(-0.25, 0.25) if inner else 0.0 for _ in range(3)]
                points.append((i + jit[0], j + jit[1], k + jit[2]))
    values = [palette[rng.randrange(10)] for _ in points]
    cells, faces, piece_of = [], [], []
    nb = (N - 1 + BLOCK - 1) // BLOCK
    for k in range(N - 1):
        for j in range(N - 1):
            for i in range(N - 1):
                corner = lambda b: pid(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2 & 1))
                block = (i // BLOCK) + nb * ((j // BLOCK) + nb * (k // BLOCK))
                if kind == "tets":
                    for a, b, c in paths:
                        cells.append((corner(0), corner(a), corner(a | b), corner(7)))
                        faces.append(None)
                        piece_of.append(block % PIECES)
                    continue
                cube = tuple(corner(b) for b in range(8))
                f = [tuple(cube[v] for v in F) for F in CUBE_FACES]
                if kind == "poly_odd" and (i, j, k) == (4, 4, 4):  # a pyramid cap on the top face
                    points.append((i + 0.5, j + 0.5, k + 1.3))
                    values.append(1.6)
                    apex = len(points) - 1
                    t = f[1]
                    f[1:2] = [(t[q], t[(q + 1) % 4], apex) for q in range(4)]
                    cube = cube + (apex,)
                cells.append(cube)
                faces.append(f)
                piece_of.append(block % PIECES)
    return points, values, cells, faces, piece_of


def piece(k, cells, piece_of, cells_at):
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


def write_piece(path, mesh, order, local, with_ids, unused_id):
    points, values, cells, faces, _ = mesh
    local = local + [None]  # a point no cell uses, global id unused_id
    at = {p: i for i, p in enumerate(local)}
    gid = lambda p: unused_id if p is None else p
    xyz = lambda p: (-1.0, -1.0, -1.0) if p is None else points[p]
    val = lambda p: 7.0 if p is None else values[p]
    with open(path, "w") as f:
        f.write('<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">\n<UnstructuredGrid>\n')
        f.write('<Piece NumberOfPoints="%d" NumberOfCells="%d">\n' % (len(local), len(order)))
        f.write('<PointData Scalars="f" GlobalIds="GlobalPointIds">\n')
        f.write('<DataArray type="Float64" Name="f" format="ascii">%s</DataArray>\n' % " ".join(repr(val(p)) for p in local))
        f.write('<DataArray type="Int64" Name="GlobalPointIds" format="ascii">%s</DataArray>\n' % " ".join(str(gid(p)) for p in local))
        f.write('</PointData>\n<CellData%s>\n' % (' GlobalIds="GlobalCellIds"' if with_ids else ""))
        f.write('<DataArray type="UInt8" Name="vtkGhostType" format="ascii">%s</DataArray>\n' % " ".join(str(g) for _, g in order))
        if with_ids:
            f.write('<DataArray type="Int64" Name="GlobalCellIds" format="ascii">%s</DataArray>\n' % " ".join(str(c) for c, _ in order))
        f.write('</CellData>\n<Points>\n<DataArray type="Float64" NumberOfComponents="3" format="ascii">')
        f.write(" ".join("%r %r %r" % xyz(p) for p in local))
        f.write('</DataArray>\n</Points>\n<Cells>\n<DataArray type="Int64" Name="connectivity" format="ascii">')
        f.write(" ".join(str(at[p]) for c, _ in order for p in cells[c]))
        ends, e = [], 0
        for c, _ in order:
            e += len(cells[c])
            ends.append(e)
        f.write('</DataArray>\n<DataArray type="Int64" Name="offsets" format="ascii">')
        f.write(" ".join(map(str, ends)))
        f.write('</DataArray>\n<DataArray type="UInt8" Name="types" format="ascii">')
        f.write(" ".join("10" if faces[c] is None else "42" for c, _ in order))
        if any(faces[c] is not None for c, _ in order):
            stream, fends = [], []
            for c, _ in order:
                if faces[c] is None:
                    fends.append(-1)
                    continue
                stream.append(len(faces[c]))
                for face in faces[c]:
                    stream += [len(face)] + [at[p] for p in face]
                fends.append(len(stream))
            f.write('</DataArray>\n<DataArray type="Int64" Name="faces" format="ascii">')
            f.write(" ".join(map(str, stream)))
            f.write('</DataArray>\n<DataArray type="Int64" Name="faceoffsets" format="ascii">')
            f.write(" ".join(map(str, fends)))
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


meshes = {kind: build(kind) for kind in ("tets", "poly", "poly_odd")}
for name, kind, with_ids in (("snap", "tets", True), ("snap_noids", "tets", False), ("poly", "poly", True),
                             ("poly_odd", "poly_odd", True)):
    mesh = meshes[kind]
    cells, piece_of = mesh[2], mesh[4]
    cells_at = [[] for _ in mesh[0]]
    for c, cell in enumerate(cells):
        for p in cell:
            cells_at[p].append(c)
    os.makedirs(os.path.join(out, name), exist_ok=True)
    names = []
    for k in range(PIECES):
        order, local = piece(k, cells, piece_of, cells_at)
        names.append("%s/%s_%d.vtu" % (name, name, k))
        write_piece(os.path.join(out, names[-1]), mesh, order, local, with_ids, N ** 3 + 10 + k)
    write_index(os.path.join(out, name + ".pvtu"), names, with_ids)
