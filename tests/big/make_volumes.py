#!/usr/bin/env python3
"""Writes the test volumes of the streamed and MPI identity checks into a folder, in every format
and encoding the streams read: NRRD raw and gzip (uint8, uint16 big-endian, float32), VTK legacy
binary, VTI appended raw, and a raw file named by its dims. Standard library only (no NumPy), so
it runs under any python3.

Usage: make_volumes.py DATA_DIR OUT_DIR
"""
import gzip
import math
import os
import struct
import sys

data, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)


def nhdr(name, type_, dims, encoding, data_file, endian="little", spacing=(1, 1, 1)):
    with open(os.path.join(out, name), "w") as f:
        f.write("NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nspacings: %g %g %g\n" % ((type_,) + dims + spacing))
        f.write("endian: %s\nencoding: %s\ndata file: %s\n" % (endian, encoding, data_file))


# fuel (64^3 uint8) as it is, gzip-compressed, and as uint16 big-endian with ties kept (x * 257)
fuel = open(os.path.join(data, "volumes", "fuel_64x64x64_uint8.raw"), "rb").read()
d64 = (64, 64, 64)
with open(os.path.join(out, "fuel.raw.gz"), "wb") as f:
    f.write(gzip.compress(fuel, 6))
nhdr("fuel_gzip.nhdr", "uint8", d64, "gzip", "fuel.raw.gz")
with open(os.path.join(out, "fuel16be.raw"), "wb") as f:
    f.write(b"".join(struct.pack(">H", v * 257) for v in fuel))
nhdr("fuel16.nhdr", "uint16", d64, "raw", "fuel16be.raw", endian="big")

# a smooth float32 field on an odd, anisotropic grid: VTK legacy binary (big-endian) and VTI
nx, ny, nz = 23, 17, 29
vals = []
for k in range(nz):
    for j in range(ny):
        for i in range(nx):
            x, y, z = i / (nx - 1) - 0.5, j / (ny - 1) - 0.5, k / (nz - 1) - 0.5
            vals.append(math.sin(7 * x) * math.cos(5 * y) + math.sin(6 * z + 2 * x) + 0.5 * (x * x + y * y))
with open(os.path.join(out, "wave.vtk"), "wb") as f:
    f.write(b"# vtk DataFile Version 3.0\nwave\nBINARY\nDATASET STRUCTURED_POINTS\n")
    f.write(b"DIMENSIONS %d %d %d\nSPACING 1 0.5 2\nORIGIN 0 0 0\nPOINT_DATA %d\n" % (nx, ny, nz, len(vals)))
    f.write(b"SCALARS wave float 1\nLOOKUP_TABLE default\n")
    f.write(struct.pack(">%df" % len(vals), *vals))
    f.write(b"\n")
payload = struct.pack("<%df" % len(vals), *vals)
with open(os.path.join(out, "wave.vti"), "wb") as f:
    f.write(b'<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n')
    f.write(b'  <ImageData WholeExtent="0 %d 0 %d 0 %d" Origin="0 0 0" Spacing="1 0.5 2">\n' % (nx - 1, ny - 1, nz - 1))
    f.write(b'    <Piece Extent="0 %d 0 %d 0 %d">\n      <PointData Scalars="wave">\n' % (nx - 1, ny - 1, nz - 1))
    f.write(b'        <DataArray type="Float32" Name="wave" format="appended" offset="0"/>\n')
    f.write(b'      </PointData>\n    </Piece>\n  </ImageData>\n  <AppendedData encoding="raw">\n   _')
    f.write(struct.pack("<Q", len(payload)) + payload)
    f.write(b'\n  </AppendedData>\n</VTKFile>\n')
# a raw float32 file whose name gives dims and type
with open(os.path.join(out, "wave_%dx%dx%d_float32.raw" % (nx, ny, nz)), "wb") as f:
    f.write(payload)

# a flat '=' plane exactly on the seam of two processes (z = 15 of 31 planes: split_slabs puts the
# boundary of -n 2 there, and slabs of 3 or 5 planes too), and above it crossings that snap
flat = []
fx, fy, fz = 20, 19, 31
for k in range(fz):
    for j in range(fy):
        for i in range(fx):
            flat.append(1.0 if k == 15 else 0.5 if k < 15 else (0.97 if (i + j + k) % 2 else 1.6))
with open(os.path.join(out, "flat.raw"), "wb") as f:
    f.write(struct.pack("<%df" % len(flat), *flat))
nhdr("flat.nhdr", "float", (fx, fy, fz), "raw", "flat.raw")
