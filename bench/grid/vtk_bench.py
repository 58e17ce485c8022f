"""Times VTK's vtkFlyingEdges3D and vtkMarchingCubes on the benchmark volumes (run with
/usr/bin/python3, which has Debian's python3-vtk9). Prints `volume mode threads seconds
triangles points` lines like bench_grid. Normals, gradients and scalars are off, as in ours."""
import os
import sys
import time

import vtk

ENTRIES = [
    ("aneurism", "aneurism/aneurism_256x256x256_uint8.raw", (256, 256, 256), "uint8", 100.5),
    ("bonsai", "bonsai/bonsai_256x256x256_uint8.raw", (256, 256, 256), "uint8", 30.5),
    ("engine", "engine/engine_256x256x128_uint8.raw", (256, 256, 128), "uint8", 100.5),
    ("fuel", "fuel/fuel_64x64x64_uint8.raw", (64, 64, 64), "uint8", 80.0),
    ("silicium", "silicium/silicium_98x34x34_uint8.raw", (98, 34, 34), "uint8", 60.5),
    ("marschner_lobb", "marschner_lobb/marschner_lobb_41x41x41_float32.raw", (41, 41, 41), "float32", 0.5),
]


def image(path, dims, dtype):
    r = vtk.vtkImageReader()
    r.SetFileName(path)
    r.SetFileDimensionality(3)
    r.SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1)
    r.SetDataByteOrderToLittleEndian()
    if dtype == "uint8":
        r.SetDataScalarTypeToUnsignedChar()
    else:
        r.SetDataScalarTypeToFloat()
    r.Update()
    img = vtk.vtkImageData()
    img.DeepCopy(r.GetOutput())
    return img


def run(flt, img, iso, repeat):
    flt.SetInputData(img)
    flt.SetValue(0, iso)
    flt.ComputeNormalsOff()
    flt.ComputeScalarsOff()
    if hasattr(flt, "ComputeGradientsOff"):
        flt.ComputeGradientsOff()
    best = 1e30
    for _ in range(repeat):
        flt.Modified()
        t0 = time.perf_counter()
        flt.Update()
        best = min(best, time.perf_counter() - t0)
    out = flt.GetOutput()
    return best, out.GetNumberOfCells(), out.GetNumberOfPoints()


def cold(data, name):
    """One vtkFlyingEdges3D Update (2 threads) in a fresh process: what a one-shot tool pays,
    fresh output pages included. Prints `volume vtkFlyingEdges3D-cold 2 seconds tris points`."""
    for n, rel, dims, dtype, iso in ENTRIES:
        if n != name:
            continue
        img = image(os.path.join(data, rel), dims, dtype)
        vtk.vtkSMPTools.Initialize(2)
        t, tris, pts = run(vtk.vtkFlyingEdges3D(), img, iso, 1)
        print(f"{name} vtkFlyingEdges3D-cold 2 {t:.6f} {tris} {pts}", flush=True)


def main():
    data = sys.argv[1]
    if len(sys.argv) > 3 and sys.argv[2] == "--cold":
        cold(data, sys.argv[3])
        return
    repeat = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    only = sys.argv[3] if len(sys.argv) > 3 else ""
    for name, rel, dims, dtype, iso in ENTRIES:
        if only and only != name:
            continue
        path = os.path.join(data, rel)
        if not os.path.exists(path):
            print(f"{name} MISSING {path}", flush=True)
            continue
        img = image(path, dims, dtype)
        for threads in (1, 2):
            vtk.vtkSMPTools.Initialize(threads)
            t, tris, pts = run(vtk.vtkFlyingEdges3D(), img, iso, repeat)
            print(f"{name} vtkFlyingEdges3D {threads} {t:.6f} {tris} {pts}", flush=True)
        t, tris, pts = run(vtk.vtkMarchingCubes(), img, iso, repeat)
        print(f"{name} vtkMarchingCubes 1 {t:.6f} {tris} {pts}", flush=True)


if __name__ == "__main__":
    main()
