#pragma once
// The steps of make_manifold (manifold.cpp drives them) and the state they share. Each step is
// one file of repair/src/manifold/:
//   corner_table.cpp  vertex → corner table (CSR, every list in corner order), index validation
//   fans.cpp          phase A (every vertex: the common one at once, the others by union-find
//                     or waiting), phase B (the vertices that waited for the pairing), fans_of
//   edge_pairing.cpp  the special edges in edge order; sort around each unglued edge, settle the
//                     coincident groups, match; the partner exchange of step 4
//   output.cpp        numbering of the split vertices' fans, the output mesh, `separate`
//   check.cpp         step 4: the bad output edges and the repairs, until nothing changes
// Everything parallel writes disjoint slots or is combined in a fixed order, so the output does
// not depend on the thread count.

#include <array>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include <snapmc/core/huge_pages.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/repair/manifold.hpp>

namespace snapmc::repair::detail {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// A triangle around an unglued edge.
struct Item {
  std::uint32_t t;
  std::uint32_t w;     // third vertex
  bool forward;        // uses the edge from the smaller to the larger index
  std::uint8_t half;   // 0: angle in [0, pi), 1: [pi, 2pi) from the reference triangle
};

enum class EdgeState : std::uint8_t { Determined, Ambiguous, Inconsistent };

using Pair = std::pair<std::uint32_t, std::uint32_t>;  // (forward t, backward t)

// One edge with ≥ 3 triangles. Its items, group ends and pairs live in flat arrays at [off, off+k).
struct Work {
  std::uint32_t u = 0, v = 0;
  std::uint32_t off = 0, k = 0;
  std::uint32_t ngroups = 0, npairs = 0;
  EdgeState state = EdgeState::Determined;
  bool flipped = false;
};

// An edge that step 4 must check: ≥ 3 triangles (work != kNone) or 2 in the same direction.
// Its half-edges, in corner order, are special_h[off, off+k).
struct Special {
  std::uint32_t u, v, off, k, work;
};

struct Flat {
  std::vector<Item> items;
  std::vector<std::uint32_t> group_end;  // end index (relative) of each group of coincident triangles
  std::vector<Pair> pairs;
  Item* it(const Work& w) { return items.data() + w.off; }
  std::uint32_t* ge(const Work& w) { return group_end.data() + w.off; }
  Pair* pr(const Work& w) { return pairs.data() + w.off; }
};

// A half-edge at a vertex.
struct Entry {
  std::uint32_t w;  // the other vertex of the edge
  std::uint32_t h;  // the half-edge
  std::uint32_t i;  // index of the corner in the vertex's corner list
};

// Per-thread scratch, reused: no heap allocation per edge or per vertex on the hot path.
struct Scratch {
  std::vector<Item> f, b;
  std::vector<int> nf, nb, incoming;
  std::vector<std::uint8_t> used;
  std::vector<std::size_t> stack;
  std::vector<std::uint32_t> root;
  std::vector<Entry> ent;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // (output edge, half-edge)
};

inline Scratch& scratch() {
  static thread_local Scratch s;
  return s;
}

// What phase A records per thread.
struct SpecRec {
  std::uint32_t u, v, off, k;  // a special edge {u, v > u}; its half-edges are hs[off, off + k)
};
struct SplitRec {
  std::uint32_t v, off;  // the roots of its corners are roots[off, off + degree)
};
struct Local {
  std::vector<SpecRec> recs;
  std::vector<std::uint32_t> hs;
  std::vector<SplitRec> split;
  std::vector<std::uint32_t> roots;
  std::vector<std::uint32_t> pending;    // vertices waiting for the pairing, with their
  std::vector<std::uint32_t> pend_eoff;  // gathered half-edges (pend_ent) and corner lists (pend_L)
  std::vector<std::uint32_t> pend_loff;
  std::vector<Entry> pend_ent;
  std::vector<std::uint32_t> pend_L;
};

// Index of what phase A kept for a waiting vertex (the data stays in the thread-local stores).
struct Pend {
  std::uint32_t v;
  const Entry* ent;
  std::uint32_t ne;
  const std::uint32_t* L;
};

// An appended fan (a copy of vertex v), numbered in order of its smallest corner.
struct Appended {
  std::uint32_t corner, v, slot;  // slot: the fan's root in `roots`
  bool operator<(const Appended& o) const { return corner < o.corner; }
};

// The mesh is make_manifold's own (taken by value): P and T are its arrays, read as the input
// until output_mesh moves them into the result, rewritten at the overridden corners.
struct State {
  State(SurfaceMesh& in, ManifoldResult& r)
      : mesh(in), P(in.points), T(in.triangles), np(P.size()), nt(T.size()), nc(3 * nt), res(r) {}

  SurfaceMesh& mesh;
  const std::vector<Point3>& P;
  const std::vector<std::array<std::uint32_t, 3>>& T;
  const std::size_t np, nt, nc;
  ManifoldResult& res;

  // corner table: the corners of vertex v are vc[voff[v], voff[v + 1]), ascending
  memory::Buffer<std::uint32_t> voff, vc;
  // the special edges, sorted by (u, v), and the unglued ones among them (also sorted)
  std::vector<Special> specials;
  std::vector<std::uint32_t> special_h;
  std::vector<Work> work;
  Flat fl;
  std::vector<std::uint8_t> cut;  // detached corners; allocated on the first detach
  // fans: phase A's per-thread records (`pend` points into them)
  tbb::enumerable_thread_specific<Local> locals;
  std::vector<Pend> pend;  // ascending by vertex
  // split vertices, ascending, with the roots of their corners in one store
  std::vector<SplitRec> split;
  std::vector<std::uint32_t> roots;
  // numbering
  std::vector<Appended> appended;        // ascending by smallest corner
  std::vector<std::uint32_t> fan_index;  // output index of the fan rooted at roots[slot]
  std::vector<std::uint64_t> split_bits;  // bit v: v is in `split` (set by number_split)
  std::vector<std::uint32_t> split_rank;  // split vertices below word w's: split[split_rank[w]] is its first

  std::uint32_t degree(std::uint32_t v) const { return voff[v + 1] - voff[v]; }
  std::uint32_t vertex_of(std::uint32_t c) const { return T[c / 3][c % 3]; }
  bool is_cut(std::uint32_t c) const { return !cut.empty() && cut[c] != 0; }
  bool is_split(std::uint32_t v) const { return (split_bits[v >> 6] >> (v & 63)) & 1; }
  // The output vertex of corner c: its input vertex unless that is split (then split_corner_out).
  std::uint32_t out_c(std::uint32_t c) const {
    const std::uint32_t v = vertex_of(c);
    return is_split(v) ? split_corner_out(c, v) : v;
  }
  std::uint32_t split_corner_out(std::uint32_t c, std::uint32_t v) const;
  bool degenerate(std::uint32_t t) const {
    const auto& x = T[t];
    return x[0] == x[1] || x[1] == x[2] || x[0] == x[2];
  }
};

inline std::uint32_t next_corner(std::uint32_t c) { return 3 * (c / 3) + (c % 3 + 1) % 3; }

// ---- corner_table.cpp
// Builds voff/vc; validates the indices (std::invalid_argument) and counts degenerate triangles.
void build_corner_table(State& st);

// ---- fans.cpp
// Phase A over every vertex: the simple ones are settled, the others record their special edges
// and their fans if split, or wait (with what they gathered) for the pairing.
void fans_phase_a(State& st);
// Phase B: the fans of the waiting vertices, then `split` and `roots` from all records.
void fans_phase_b(State& st);
// The fans around v with the current pairing and cuts into s.root; returns their number.
std::uint32_t fans_of(const State& st, std::uint32_t v, Scratch& s);

// ---- edge_pairing.cpp
// The special edges in edge order (independent of how phase A was split), the unglued ones as work.
void collect_specials(State& st);
// Sorts the triangles around every unglued edge, orders the coincident groups, matches.
void pair_edges(State& st);
// Matches the triangles around ew in their current order (non-crossing, across the back sides).
void match_edge(Work& ew, Flat& fl);
// Orders every coincident group of ew alternately, starting with the given direction.
void order_groups(Work& ew, Flat& fl, bool forward_first);
// Exchanges the partners of two pairs of ew whose triangles all lie among the half-edges
// [first, last) (one output edge); false when fewer than two such pairs exist.
bool swap_pairs(Work& ew, Flat& fl, const std::uint32_t* first, const std::uint32_t* last);
// The unglued edge {a, b}, or nullptr.
const Work* find_work(const State& st, std::uint32_t a, std::uint32_t b);

// ---- output.cpp
// Numbers the fans of the split vertices: the fan of a vertex's smallest corner keeps its index,
// the others are appended in order of their smallest corner (as a scan over all corners would).
// State::out_c answers from that numbering; the output triangles get it in output_mesh.
void number_split(State& st);
// The output, made of the input's arrays: triangles rewritten at the renumbered corners, points
// (and normals, source_point) with the appended copies; moves split copies by `separate`.
void output_mesh(State& st, double separate);

// ---- check.cpp
// Step 4: repairs the bad output edges until there are none.
void check_and_fix(State& st);

}  // namespace snapmc::repair::detail
