#pragma once
// The straightforward method that repair/manifold.hpp documents and make_manifold claims to
// equal: sort all half-edges (a std::map per edge), pair around each unglued edge, union-find over
// all corners, number by a scan over all corners, check all output edges, and redo everything
// after every change. No performance tricks; exact predicates from CGAL (not the library's own).
// Meant only as the oracle of manifold_oracle_test.cpp.
//
// It fixes the two choices the rule leaves open the way make_manifold makes them:
//  - the pairs of an edge are listed by their forward triangle in angular order from the third
//    vertex of the edge's smallest triangle, the pairs that reach their backward partner only by
//    going round past that direction last (this order picks the exchange of step 4 when more than
//    one is crossing-free);
//  - the repairs of step 4 are made in one pass over the bad output edges (in input-edge, then
//    output-edge order): first re-pairing ambiguous edges, or if none, exchanges, or if none,
//    detaching (after five detaching rounds at both corners of the half-edge), at most 202 rounds.
// Assumes no triangle with three distinct indices has collinear corners (a repeated index is fine).

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/repair/manifold.hpp>

namespace snapmc::testref {

[[nodiscard]] repair::ManifoldResult reference_manifold(const SurfaceMesh& in, const repair::ManifoldOptions& options = {});

}  // namespace snapmc::testref
