// make_manifold: pair triangles around every over-used edge by exact angular order, then split
// vertices into fans. See manifold.hpp for the rule.
//
// How it runs. The output is exactly that of the straightforward method (sort all half-edges,
// union-find over all corners, renumber, re-sort all output half-edges to check, and repeat the
// whole thing after every change; tests/repair/reference_manifold.cpp is that method, and
// tests/repair/manifold_oracle_test.cpp compares the two byte for byte), but the whole mesh is
// only touched a few times (each step is a file of manifold/, see manifold/internal.hpp):
//  - a vertex → corner table (CSR, built in parallel, every list in corner order) replaces the
//    global half-edge sort: the edges at a vertex are found in its own list;
//  - phase A, per vertex in parallel: the common vertex (every edge at it has exactly two
//    triangles in opposite directions, chaining all its corners into one cycle) is recognised by
//    a branch-free test and has one fan. Any other vertex groups its half-edges by edge, records
//    its "special" edges (≥ 3 triangles, or 2 in the same direction; found at the smaller end)
//    and, unless one of them is unglued (≥ 3), computes its fans by a local union-find;
//  - the unglued edges are sorted and matched (parallel); phase B computes the fans of the
//    vertices that waited for that, from the half-edges phase A kept;
//  - numbering: the fan holding a vertex's smallest corner keeps the index, every other fan is
//    appended in order of its smallest corner, exactly as a scan over all corners numbers them.
//    Only split vertices take part;
//  - the check of step 4: an output edge's triangles all come from one input edge, and only a
//    special edge can yield a bad output edge, so only those are checked — after the first
//    round only those that were bad or touch a vertex whose fans were redone (an edge's grouping
//    depends only on the fans at its two ends). After a change only the fans of the vertices of
//    changed edges (and of detached corners) are redone.
// Everything parallel writes disjoint slots or is combined in a fixed order, so the output does
// not depend on the thread count.
#include <snapmc/repair/manifold.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "manifold/internal.hpp"

namespace snapmc::repair {

ManifoldResult make_manifold(SurfaceMesh&& in, const ManifoldOptions& options) {
  if (in.points.size() > std::numeric_limits<std::uint32_t>::max() / 2 ||
      3 * in.triangles.size() > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("make_manifold: mesh too large (32-bit indices)");
  if (!std::isfinite(options.separate) || options.separate < 0)
    throw std::invalid_argument("make_manifold: separate must be a finite distance >= 0");
  ManifoldResult res;
  detail::State st(in, res);
  detail::build_corner_table(st);  // throws for an index out of range
  // phase A: every vertex; the special edges it found, in edge order; steps 1-2 at the unglued
  // ones; phase B: the fans of the vertices that waited for them
  detail::fans_phase_a(st);
  detail::collect_specials(st);
  detail::pair_edges(st);
  detail::fans_phase_b(st);
  // step 3 and the check of step 4 on the output triangles
  detail::number_split(st);
  detail::check_and_fix(st);
  detail::output_mesh(st, options.separate);
  return res;
}

ManifoldResult make_manifold(const SurfaceMesh& in, const ManifoldOptions& options) {
  return make_manifold(SurfaceMesh(in), options);
}

}  // namespace snapmc::repair
