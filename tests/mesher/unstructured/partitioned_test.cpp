// Partitioned meshes (mesher/partitioned.hpp): pieces with global ids and one layer of ghost
// cells, merged whole or a few at a time as one process of an MPI run would, give the whole
// mesh's surface: the same triangles in the same order over the same global vertex keys, the same
// positions bit for bit, and statistics that add up.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include <snapmc/core/label.hpp>
#include <snapmc/mesher/partitioned.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>

#include "unstructured_test_util.hpp"

using namespace snapmc;
using mesher::UnstructuredMeshOptions;
using mesher::UnstructuredMeshStats;
using Dup = UnstructuredMeshOptions::Duplicates;

namespace {

using i64 = std::int64_t;

/// The cells' point ids, deduplicated.
std::vector<i64> cell_points(const UnstructuredGrid& g, std::size_t c) {
  std::vector<i64> p(g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]);
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  return p;
}

/// Piece k of `g`: the cells with piece_of[c] == k, plus every other cell that shares a point with
/// them (one layer of ghost cells, as ParaView's Ghost Cells Generator makes), cells interleaved
/// at random (own cells keep their order), points in random order, global ids = g's ids.
GridPiece make_piece(const UnstructuredGrid& g, const std::vector<int>& piece_of, int k, bool cell_ids, std::mt19937& rng) {
  const std::size_t C = g.num_cells();
  std::set<i64> own_points;
  std::vector<std::size_t> own, ghost;
  for (std::size_t c = 0; c < C; ++c)
    if (piece_of[c] == k) {
      own.push_back(c);
      for (i64 p : cell_points(g, c)) own_points.insert(p);
    }
  for (std::size_t c = 0; c < C; ++c) {
    if (piece_of[c] == k) continue;
    const auto pts = cell_points(g, c);
    if (std::any_of(pts.begin(), pts.end(), [&](i64 p) { return own_points.count(p) > 0; })) ghost.push_back(c);
  }
  std::shuffle(ghost.begin(), ghost.end(), rng);
  // own cells in order, ghosts spliced in at random places
  std::vector<std::pair<std::size_t, bool>> cells;
  for (std::size_t c : own) cells.push_back({c, false});
  for (std::size_t c : ghost) cells.insert(cells.begin() + static_cast<std::ptrdiff_t>(rng() % (cells.size() + 1)), {c, true});
  std::set<i64> used;
  for (const auto& [c, gh] : cells)
    for (i64 p : cell_points(g, c)) used.insert(p);
  std::vector<i64> local(used.begin(), used.end());
  std::shuffle(local.begin(), local.end(), rng);
  std::map<i64, i64> to_local;
  for (std::size_t i = 0; i < local.size(); ++i) to_local[local[i]] = static_cast<i64>(i);

  GridPiece piece;
  piece.source = "piece " + std::to_string(k);
  UnstructuredGrid& out = piece.grid;
  for (i64 p : local) out.points.push_back(g.points[static_cast<std::size_t>(p)]);
  for (const auto& f : g.point_fields) {
    PointField lf{f.name, f.components, {}};
    for (i64 p : local)
      for (int c = 0; c < f.components; ++c) lf.values.push_back(f.values[static_cast<std::size_t>(p * f.components + c)]);
    out.point_fields.push_back(std::move(lf));
  }
  piece.point_ids = local;
  out.offsets.push_back(0);
  for (const auto& [c, gh] : cells) {
    std::vector<i64> ids;
    for (i64 q = g.offsets[c]; q < g.offsets[c + 1]; ++q) ids.push_back(to_local[g.connectivity[static_cast<std::size_t>(q)]]);
    if (g.cell_types[c] == cells::kVtkPolyhedron) {
      std::vector<std::vector<i64>> faces;
      std::size_t q = static_cast<std::size_t>(g.face_offsets[c]);
      const i64 nf = g.faces[q++];
      for (i64 f = 0; f < nf; ++f) {
        std::vector<i64> face(static_cast<std::size_t>(g.faces[q++]));
        for (auto& id : face) id = to_local[g.faces[q++]];
        faces.push_back(face);
      }
      ut::add_polyhedron(out, ids, faces);
    } else {
      ut::add_cell(out, g.cell_types[c], ids);
    }
    piece.cell_ghost.push_back(gh ? kGhostDuplicateCell : 0);
    if (cell_ids) piece.cell_ids.push_back(static_cast<i64>(c));
  }
  return piece;
}

std::vector<GridPiece> make_pieces(const UnstructuredGrid& g, const std::vector<int>& piece_of, int n, bool cell_ids,
                                   unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<GridPiece> pieces;
  for (int k = 0; k < n; ++k) pieces.push_back(make_piece(g, piece_of, k, cell_ids, rng));
  return pieces;
}

/// A surface over global keys: each triangle's corners as (lo, hi) global point ids (lo == hi for a
/// mesh point), and each key's position.
struct KeyedSurface {
  std::vector<std::array<std::array<i64, 2>, 3>> triangles;
  std::map<std::array<i64, 2>, Point3> position;
};

void add_keyed(KeyedSurface& k, const SurfaceMesh& m, const std::vector<std::array<i64, 2>>& sources,
               const std::vector<i64>& gid) {
  std::vector<std::array<i64, 2>> key(sources.size());
  for (std::size_t v = 0; v < sources.size(); ++v) {
    key[v] = {gid[static_cast<std::size_t>(sources[v][0])], gid[static_cast<std::size_t>(sources[v][1])]};
    const auto [it, fresh] = k.position.emplace(key[v], m.points[v]);
    EXPECT_TRUE(fresh || it->second == m.points[v]) << "key " << key[v][0] << "-" << key[v][1] << " moved";
  }
  for (const auto& t : m.triangles) k.triangles.push_back({key[t[0]], key[t[1]], key[t[2]]});
}

UnstructuredMeshOptions options(double iso, double snap, Dup dup) {
  UnstructuredMeshOptions o;
  o.isovalue = iso;
  o.snap = snap;
  o.duplicates = dup;
  return o;
}

/// The statistics that must add up over processes.
std::vector<std::uint64_t> counts(const UnstructuredMeshStats& s) {
  std::vector<std::uint64_t> c = {s.cells_meshed,       s.mirrored_cells,    s.skipped_lower_dimensional,
                                  s.skipped_degenerate, s.skipped_inverted,  s.skipped_nonconvex,
                                  s.skipped_unsupported, s.skipped_nonfinite, s.edges,
                                  s.boundary_faces,     s.snapped_vertices,  s.triangles,
                                  s.boundary_triangles, s.duplicate_pairs};
  c.insert(c.end(), s.cells_by_type.begin(), s.cells_by_type.end());
  return c;
}

/// Meshes the pieces `groups` at a time (group r: pieces [bounds[r], bounds[r+1])), each group as
/// one MPI process would: merged, labelled, its ghost cells' outer points given the labels of the
/// whole mesh (what the processes owning them send), points counted by the first group whose own
/// cells have them. Checks the concatenation against `whole` (the all-pieces merge's surface).
void check_groups(const std::vector<GridPiece>& pieces, const std::vector<std::size_t>& bounds,
                  const UnstructuredMeshOptions& o, const KeyedSurface& whole, const UnstructuredMeshStats& whole_stats,
                  const std::map<i64, std::uint8_t>& whole_labels) {
  KeyedSurface got;
  std::vector<std::uint64_t> sum;
  std::set<i64> counted_before;
  for (std::size_t r = 0; r + 1 < bounds.size(); ++r) {
    const std::span<const GridPiece> mine(pieces.data() + bounds[r], bounds[r + 1] - bounds[r]);
    if (mine.empty()) continue;  // a process without pieces meshes nothing (mpi/ skips it)
    const mesher::MergedPieces part = mesher::merge_pieces(mine, false);
    auto po = o;
    po.emit_cells = part.own_cells;
    std::vector<std::array<i64, 2>> src;
    po.vertex_sources = &src;
    mesher::UnstructuredMesher m(part.grid, po);
    m.label();
    std::vector<std::uint8_t> in_own(part.grid.num_points(), 0);
    for (std::size_t c = 0; c < part.own_cells; ++c)
      for (i64 p : cell_points(part.grid, c)) in_own[static_cast<std::size_t>(p)] = 1;
    auto lab = m.labels();
    std::vector<std::uint8_t> counted(part.grid.num_points(), 0);
    for (std::size_t p = 0; p < lab.size(); ++p) {
      const i64 g = part.point_ids[p];
      if (!in_own[p]) {
        lab[p] = whole_labels.at(g);
      } else {
        EXPECT_EQ(lab[p], whole_labels.at(g)) << "group " << r << ": own point " << g << " labelled differently";
        if (counted_before.insert(g).second) counted[p] = 1;
      }
    }
    m.count_points(counted);
    UnstructuredMeshStats st;
    const SurfaceMesh s = m.extract(&st);
    add_keyed(got, s, src, part.point_ids);
    const auto c = counts(st);
    if (sum.empty()) sum.assign(c.size(), 0);
    for (std::size_t i = 0; i < c.size(); ++i) sum[i] += c[i];
  }
  ASSERT_EQ(got.triangles.size(), whole.triangles.size());
  EXPECT_TRUE(got.triangles == whole.triangles) << "triangles or their order differ";
  for (const auto& [key, p] : got.position) EXPECT_EQ(whole.position.at(key), p);
  EXPECT_EQ(sum, counts(whole_stats));
}

/// A tie-heavy field: small integers, so many points sit exactly on the isovalue.
void tie_field(UnstructuredGrid& g, unsigned seed) {
  std::mt19937 rng(seed);
  ut::set_field(g, "f", [&](const Point3&, std::size_t) { return static_cast<double>(rng() % 4); });
}

UnstructuredGrid cube_polyhedra(int n, unsigned seed) {
  static const std::vector<std::vector<int>> kFaces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  const auto hex = ut::hex_grid(n, n, n);
  UnstructuredGrid poly;
  poly.points = hex.points;
  for (std::size_t c = 0; c < hex.num_cells(); ++c) {
    std::vector<i64> ids(hex.connectivity.begin() + hex.offsets[c], hex.connectivity.begin() + hex.offsets[c + 1]);
    if (c % 4 == 0) {  // a mix: hexahedra and polyhedra
      ut::add_cell(poly, cells::kVtkHexahedron, ids);
      continue;
    }
    std::vector<std::vector<i64>> faces;
    for (const auto& F : kFaces) {
      std::vector<i64> f;
      for (int v : F) f.push_back(ids[static_cast<std::size_t>(v)]);
      faces.push_back(f);
    }
    ut::add_polyhedron(poly, ids, faces);
  }
  tie_field(poly, seed);
  return poly;
}

/// Values just off the isovalues beside '=' ones: most points snap, many flat faces. With this
/// seed a ghost cell's outer point that snaps decides a duplicate pair (GroupsOfPieces fails if a
/// process keeps the labels it computed for its outer points).
UnstructuredGrid snapping_tets() {
  auto g = ut::tet_grid(7, 6, 6, 1.0, 0.25, 12);
  std::mt19937 rng(12);
  const double v[] = {0.0, 0.9, 1.0, 1.0, 1.1, 1.4, 1.5, 1.5, 1.6, 3.0};
  ut::set_field(g, "f", [&](const Point3&, std::size_t) { return v[rng() % 10]; });
  return g;
}

struct Case {
  std::string name;
  UnstructuredGrid grid;
  bool needs_cell_ids = false;  // duplicated elements: keyed by corners they would be one cell
};

/// The snapping tets with every 7th cell duplicated (as Gmsh writes an element once per physical
/// group): overlapping cells on the same points, flat on the same faces.
UnstructuredGrid duplicated_cells() {
  const auto g = snapping_tets();
  UnstructuredGrid d;
  d.points = g.points;
  d.point_fields = g.point_fields;
  const auto add = [&](std::size_t c) {
    ut::add_cell(d, g.cell_types[c], {g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]});
  };
  for (std::size_t c = 0; c < g.num_cells(); ++c) add(c);
  for (std::size_t c = 3; c < g.num_cells(); c += 7) add(c);  // the copies far from their originals: other pieces
  return d;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  {
    auto g = ut::tet_grid(6, 5, 5, 1.0, 0.3, 7);  // jittered: cells of many shapes, slivers among them
    tie_field(g, 1);
    out.push_back({"jittered tets", std::move(g)});
  }
  out.push_back({"snapping tets", snapping_tets()});
  {
    auto g = ut::hex_grid(6, 6, 5);
    tie_field(g, 2);
    out.push_back({"hexahedra", std::move(g)});
  }
  out.push_back({"hexahedra and cube polyhedra", cube_polyhedra(5, 3)});
  out.push_back({"duplicated cells", duplicated_cells(), true});
  return out;
}

}  // namespace

// All pieces merged: the original grid exactly when the pieces own contiguous cell ranges and the
// global ids are the original ids, so the surface is mesh_unstructured's of the original, bit for
// bit (the .pvtu a user partitions from a .vtu gives that .vtu's surface).
TEST(Partitioned, WholeMergeOfContiguousPiecesIsTheOriginal) {
  for (const auto& cs : cases()) {
    SCOPED_TRACE(cs.name);
    const auto& g = cs.grid;
    for (int n : {1, 3, 5}) {
      std::vector<int> piece_of(g.num_cells());
      for (std::size_t c = 0; c < g.num_cells(); ++c) piece_of[c] = static_cast<int>(c * static_cast<std::size_t>(n) / g.num_cells());
      for (bool ids : {false, true}) {
        if (cs.needs_cell_ids && !ids) continue;
        const auto pieces = make_pieces(g, piece_of, n, ids, 11);
        const auto merged = mesher::merge_pieces(pieces, true);
        EXPECT_EQ(merged.own_cells, g.num_cells());
        EXPECT_EQ(merged.grid.points, g.points);
        EXPECT_EQ(merged.grid.connectivity, g.connectivity);
        EXPECT_EQ(merged.grid.cell_types, g.cell_types);
        EXPECT_EQ(merged.grid.faces, g.faces);
        ASSERT_EQ(merged.grid.point_fields.size(), 1u);
        EXPECT_EQ(merged.grid.point_fields[0].values, g.point_fields[0].values);
        std::vector<i64> iota(g.num_points());
        std::iota(iota.begin(), iota.end(), 0);
        EXPECT_EQ(merged.point_ids, iota);
        for (double snap : {0.0, 0.3}) {
          const auto a = mesher::mesh_unstructured(g, options(1.5, snap, Dup::KeepOne));
          const auto b = mesher::mesh_unstructured(merged.grid, options(1.5, snap, Dup::KeepOne));
          EXPECT_EQ(a.points, b.points);
          EXPECT_EQ(a.triangles, b.triangles);
        }
      }
    }
  }
}

// Pieces spread at random (not contiguous, as a spatial partitioner leaves them), meshed in every
// grouping of consecutive pieces: the groups' surfaces, one after the other, are the all-pieces
// surface over the same global keys, for every isovalue, γ and duplicate policy, ties included.
TEST(Partitioned, GroupsOfPiecesGiveTheWholeSurface) {
  for (const auto& cs : cases()) {
    SCOPED_TRACE(cs.name);
    const auto& g = cs.grid;
    const int n = 5;
    std::mt19937 rng(5);
    std::vector<int> piece_of(g.num_cells());
    // blobs rather than confetti: runs of cells, so pieces have interiors as well as interfaces
    for (std::size_t c = 0; c < g.num_cells(); c += 7) {
      const int k = static_cast<int>(rng() % n);
      for (std::size_t d = c; d < std::min(g.num_cells(), c + 7); ++d) piece_of[d] = k;
    }
    for (bool ids : {false, true}) {
      if (cs.needs_cell_ids && !ids) continue;
      const auto pieces = make_pieces(g, piece_of, n, ids, 13);
      const auto whole_grid = mesher::merge_pieces(pieces, true);
      for (double iso : {1.0, 1.5})
        for (double snap : {0.0, 0.3, 0.5})
          for (Dup dup : {Dup::KeepBoth, Dup::KeepOne, Dup::DropBoth}) {
            SCOPED_TRACE("iso " + std::to_string(iso) + " snap " + std::to_string(snap) + " dup " +
                         std::to_string(static_cast<int>(dup)) + (ids ? " with cell ids" : ""));
            auto o = options(iso, snap, dup);
            std::vector<std::array<i64, 2>> src;
            o.vertex_sources = &src;
            mesher::UnstructuredMesher wm(whole_grid.grid, o);
            wm.label();
            std::map<i64, std::uint8_t> labels;
            for (std::size_t p = 0; p < whole_grid.point_ids.size(); ++p) labels[whole_grid.point_ids[p]] = wm.labels()[p];
            UnstructuredMeshStats ws;
            const SurfaceMesh ws_mesh = wm.extract(&ws);
            KeyedSurface whole;
            add_keyed(whole, ws_mesh, src, whole_grid.point_ids);
            o.vertex_sources = nullptr;
            for (const auto& bounds : std::vector<std::vector<std::size_t>>{{0, 5}, {0, 2, 5}, {0, 1, 2, 3, 4, 5}, {0, 0, 4, 5}})
              check_groups(pieces, bounds, o, whole, ws, labels);
          }
    }
  }
}

// The duplicate rule is one of the two cells alone: KeepOne keeps the same copies however the
// cells are ordered (here: reversed and shuffled), ties and flat faces everywhere.
TEST(Partitioned, KeepOneDoesNotDependOnCellOrder) {
  const auto g = snapping_tets();
  const auto ref = ut::triangle_set(mesher::mesh_unstructured(g, options(1.5, 0.3, Dup::KeepOne)));
  std::mt19937 rng(2);
  std::vector<std::size_t> order(g.num_cells());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  UnstructuredGrid s;
  s.points = g.points;
  s.point_fields = g.point_fields;
  for (std::size_t c : order)
    ut::add_cell(s, g.cell_types[c], {g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]});
  EXPECT_TRUE(ut::triangle_set(mesher::mesh_unstructured(s, options(1.5, 0.3, Dup::KeepOne))) == ref);
}

TEST(Partitioned, MergeErrorsNameThePieces) {
  auto g = ut::tet_grid(3, 3, 3);
  tie_field(g, 4);
  std::vector<int> piece_of(g.num_cells());
  for (std::size_t c = 0; c < g.num_cells(); ++c) piece_of[c] = c < g.num_cells() / 2 ? 0 : 1;
  const auto good = make_pieces(g, piece_of, 2, true, 3);
  const auto fails_with = [](std::vector<GridPiece> p, bool whole, const std::string& needle) {
    try {
      (void)mesher::merge_pieces(p, whole);
      ADD_FAILURE() << "no error; expected one with '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // a point both pieces have, with other coordinates / another value in piece 1
  const i64 shared = [&] {
    for (i64 id : good[1].point_ids)
      if (std::find(good[0].point_ids.begin(), good[0].point_ids.end(), id) != good[0].point_ids.end()) return id;
    return i64{-1};
  }();
  ASSERT_GE(shared, 0);
  const auto at1 = static_cast<std::size_t>(std::find(good[1].point_ids.begin(), good[1].point_ids.end(), shared) -
                                            good[1].point_ids.begin());
  auto moved = good;
  moved[1].grid.points[at1][0] += 1e-12;
  fails_with(moved, false, "different coordinates in piece 0 and piece 1");
  auto revalued = good;
  revalued[1].grid.point_fields[0].values[at1] += 1;
  fails_with(revalued, false, "different values of field 'f' in piece 0 and piece 1");
  auto renamed = good;
  renamed[1].grid.point_fields[0].name = "g";
  fails_with(renamed, false, "piece 1: its point fields differ from piece 0's");
  // a point twice in one piece (ParaView's ghost points): merged when the copies agree
  auto twice = good;
  twice[1].grid.points.push_back(twice[1].grid.points[at1]);
  twice[1].grid.point_fields[0].values.push_back(twice[1].grid.point_fields[0].values[at1]);
  twice[1].point_ids.push_back(shared);
  const auto merged_twice = mesher::merge_pieces(twice, true);
  EXPECT_EQ(merged_twice.grid.points, mesher::merge_pieces(good, true).grid.points);
  twice[1].grid.points.back()[2] += 1;
  fails_with(twice, false, "different coordinates in piece 0 and piece 1");
  auto both_own = good;
  std::fill(both_own[1].cell_ghost.begin(), both_own[1].cell_ghost.end(), 0);
  fails_with(both_own, false, "own the same cell (global cell id");
  // piece 0 alone: its ghosts are nobody's own cells when it claims to be the whole mesh
  fails_with({good[0]}, true, "piece 0: ghost cell");
  EXPECT_NO_THROW((void)mesher::merge_pieces(std::vector<GridPiece>{good[0]}, false));
  auto short_ids = good;
  short_ids[0].point_ids.pop_back();
  fails_with(short_ids, false, "piece 0: ");
}
