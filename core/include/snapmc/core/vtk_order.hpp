#pragma once
/// \file vtk_order.hpp
/// Vertex-order maps between file conventions (VTK, Gmsh) and snapmc's reference cells.
/// Used at the format boundary only: algorithms see reference order.
///
/// Reference orders (see catalogue.hpp):
///  - cube: vertex i at bit coordinates (i&1, (i>>1)&1, (i>>2)&1)  == VTK_VOXEL (11) order.
///    VTK_HEXAHEDRON (12) and Gmsh hexahedra list the corners cyclically per face:
///    reference vertex i = VTK vertex kHexFromVtk[i].
///  - tetrahedron, pyramid (base cycle 0-3, apex 4), wedge (triangle 0,1,2 under 3,4,5),
///    pentagonal prism, hexagonal prism: same as VTK and Gmsh. The VTK and Gmsh wedges have
///    opposite base orientations; both are the same combinatorial cell and the mesher detects a
///    mirrored cell by the sign of its volume and flips its triangles.

#include <array>
#include <cstdint>

namespace snapmc::cells {

inline constexpr std::array<int, 8> kHexFromVtk = {0, 1, 3, 2, 4, 5, 7, 6};  // self-inverse

/// VTK cell type ids used by snapmc.
enum VtkCellType : std::uint8_t {
  kVtkEmpty = 0, kVtkVertex = 1, kVtkPolyVertex = 2, kVtkLine = 3, kVtkPolyLine = 4,
  kVtkTriangle = 5, kVtkTriangleStrip = 6, kVtkPolygon = 7, kVtkPixel = 8, kVtkQuad = 9,
  kVtkTetra = 10, kVtkVoxel = 11, kVtkHexahedron = 12, kVtkWedge = 13, kVtkPyramid = 14,
  kVtkPentagonalPrism = 15, kVtkHexagonalPrism = 16,
  kVtkQuadraticEdge = 21, kVtkQuadraticTriangle = 22, kVtkQuadraticQuad = 23,
  kVtkQuadraticTetra = 24, kVtkQuadraticHexahedron = 25, kVtkQuadraticWedge = 26,
  kVtkQuadraticPyramid = 27, kVtkBiquadraticQuad = 28, kVtkTriquadraticHexahedron = 29,
  kVtkQuadraticLinearQuad = 30, kVtkQuadraticLinearWedge = 31, kVtkBiquadraticQuadraticWedge = 32,
  kVtkBiquadraticQuadraticHexahedron = 33, kVtkBiquadraticTriangle = 34,
  kVtkPolyhedron = 42,
};

}  // namespace snapmc::cells
