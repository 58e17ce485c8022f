#pragma once
// The grid mesher's passes, in the order the driver (grid_mesher.cpp) runs them. Each is parallel
// over z-slabs and writes only per-row slots, so the output does not depend on the thread count.
// The T-templated ones are instantiated in their .cpp for SNAPMC_GRID_VALUE_TYPES.

#include <snapmc/core/surface_mesh.hpp>

#include "grid/state.hpp"
#include "grid/values.hpp"

namespace snapmc::mesher::grid {

/// Pass 1 (labels.cpp): sizes s.F and s.rows, labels every vertex, summarises every row.
template <class T>
void label_pass(State& s, const Field<T>& f);

/// Pass 2 (snap.cpp): SnapMC, decisions from the original values into a bitset, then applied to
/// s.F and s.rows. Returns the number of vertices it decided to snap (keep_components may keep
/// some of them strict: s.protected_vertices).
template <class T>
u64 snap_pass(State& s, const Field<T>& f);

/// Pass 2b (components.cpp, with keep_components): sizes s.protect; moves from `snapbits` to
/// s.protect every vertex of a strict '+' or '-' component whose vertices all snap, and a few
/// snapping vertices that join the pieces a component would otherwise split into; counts them in s.
template <class T>
void protect_components(State& s, const Field<T>& f, std::vector<u64>& snapbits);

/// keep_components (components.cpp): gives the snapped vertex o its original label back (adding it
/// to s.protect), with a shortest path of snapped vertices of its sign joining it to the strict
/// rest of its component, so the component does not split.
template <class T>
void protect_connected(State& s, const Field<T>& f, i64 o);

/// After pass 3, with keep_components (keep.cpp): one round of the rules that keep the unsnapped
/// surface near the output (snapped vertices no triangle uses, '=' vertices snapping left unused,
/// crossings snapping moved too far, flat duplicate pairs); returns how many vertices it changed.
/// The driver re-runs pass 3 while a round changes any.
template <class T>
u64 keep_round(State& s, const Field<T>& f);

/// Pass 3 (count.cpp): per cell row the triangles (s.tcount) and the '=' corners they use
/// (s.used), then per vertex row the iso-vertices (s.vcount). Fills the cell counters of `st`.
void count_pass(State& s, GridMeshStats& st);

/// Prefix sums over rows in (k, j) order (count.cpp): s.vbase, s.tbase. Throws std::length_error
/// past 2^32 - 1 vertices.
[[nodiscard]] Totals prefix_sums(State& s);

/// Pass 4 (write.cpp): sizes the mesh's arrays and writes the triangles at their rows' offsets.
void write_pass(const State& s, const Totals& totals, SurfaceMesh& mesh);

/// Pass 5 (positions.cpp): the position (and key, if asked for) of every iso-vertex.
template <class T>
void position_pass(const State& s, const Field<T>& f, SurfaceMesh& mesh);

/// Pass 6 (normals.cpp): normals from the central-difference gradient.
template <class T>
void normal_pass(const State& s, const Field<T>& f, SurfaceMesh& mesh);

/// With a cell mask (compact.cpp): removes the vertices no triangle uses (the crossings only
/// masked-out cells touch), keeping the others' order; renumbers the triangles, and compacts the
/// normals and the keys (if given) alike.
void drop_unused_vertices(SurfaceMesh& mesh, std::vector<u64>* keys);

}  // namespace snapmc::mesher::grid
