// Pieces of a partitioned mesh merged into one grid (partitioned.hpp): points by global id, own
// cells in piece order, then the ghost cells no merged piece owns.
#include <snapmc/mesher/partitioned.hpp>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;

void check_piece(const GridPiece& p) {
  const auto& g = p.grid;
  if (p.point_ids.size() != g.num_points())
    throw std::invalid_argument(fmt::format("{}: {} global point ids for {} points", p.source, p.point_ids.size(),
                                            g.num_points()));
  if (!p.cell_ids.empty() && p.cell_ids.size() != g.num_cells())
    throw std::invalid_argument(fmt::format("{}: {} global cell ids for {} cells", p.source, p.cell_ids.size(),
                                            g.num_cells()));
  if (!g.face_offsets.empty() && g.face_offsets.size() != g.num_cells())
    throw std::invalid_argument(fmt::format("{}: {} face offsets for {} cells", p.source, g.face_offsets.size(),
                                            g.num_cells()));
  if (!p.cell_ghost.empty() && p.cell_ghost.size() != g.num_cells())
    throw std::invalid_argument(fmt::format("{}: {} ghost flags for {} cells", p.source, p.cell_ghost.size(),
                                            g.num_cells()));
  if (g.offsets.size() != g.num_cells() + 1 || g.offsets.front() != 0 ||
      g.offsets.back() != static_cast<i64>(g.connectivity.size()))
    throw std::invalid_argument(fmt::format("{}: offsets must run from 0 to the connectivity's size, one entry more "
                                            "than the cells", p.source));
  const auto in_range = [&](i64 id) { return id >= 0 && static_cast<std::size_t>(id) < g.num_points(); };
  if (!std::all_of(g.connectivity.begin(), g.connectivity.end(), in_range))
    throw std::invalid_argument(fmt::format("{}: a cell's point id is out of range ({} points)", p.source, g.num_points()));
}

/// The point fields every piece with points must repeat (names and components, in order).
void check_fields(std::span<const GridPiece> pieces) {
  const GridPiece* ref = nullptr;
  for (const auto& p : pieces) {
    if (p.grid.num_points() == 0) continue;
    if (!ref) {
      ref = &p;
      continue;
    }
    const auto& a = ref->grid.point_fields;
    const auto& b = p.grid.point_fields;
    bool same = a.size() == b.size();
    for (std::size_t i = 0; same && i < a.size(); ++i) same = a[i].name == b[i].name && a[i].components == b[i].components;
    if (!same) throw std::invalid_argument(fmt::format("{}: its point fields differ from {}'s", p.source, ref->source));
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Where each piece point goes in the merged grid: points sorted by global id, one per id. The
/// copies of a point must agree bit for bit (coordinates, every field value).
struct PointMerge {
  std::vector<i64> ids;                      // merged point -> global id
  std::vector<std::vector<i64>> to_merged;   // per piece, local point -> merged point
  std::vector<std::pair<std::uint32_t, i64>> first;  // merged point -> (piece, local) of its first copy
};

PointMerge merge_points(std::span<const GridPiece> pieces) {
  struct Ref {
    i64 gid;
    std::uint32_t piece;
    i64 local;
  };
  std::vector<Ref> refs;
  for (std::uint32_t k = 0; k < pieces.size(); ++k)
    for (i64 i = 0; i < static_cast<i64>(pieces[k].point_ids.size()); ++i) refs.push_back({pieces[k].point_ids[i], k, i});
  std::sort(refs.begin(), refs.end(), [](const Ref& a, const Ref& b) {
    return a.gid != b.gid ? a.gid < b.gid : (a.piece != b.piece ? a.piece < b.piece : a.local < b.local);
  });
  PointMerge m;
  m.to_merged.resize(pieces.size());
  for (std::size_t k = 0; k < pieces.size(); ++k) m.to_merged[k].assign(pieces[k].point_ids.size(), -1);
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const Ref& r = refs[i];
    if (i == 0 || r.gid != refs[i - 1].gid) {
      m.ids.push_back(r.gid);
      m.first.push_back({r.piece, r.local});
    } else {
      // another copy: in another piece, or in the same one (ParaView's ghost cells bring a point
      // in once from each neighbour that has it)
      const auto [fp, fl] = m.first.back();
      const GridPiece& a = pieces[fp];
      const GridPiece& b = pieces[r.piece];
      bool same = true;
      for (int d = 0; d < 3; ++d) same = same && same_bits(a.grid.points[fl][d], b.grid.points[r.local][d]);
      if (!same)
        throw std::invalid_argument(fmt::format("global point id {} has different coordinates in {} and {}", r.gid,
                                                a.source, fp == r.piece ? "again there" : b.source));
      for (std::size_t f = 0; f < a.grid.point_fields.size(); ++f) {
        const auto& fa = a.grid.point_fields[f];
        const auto& fb = b.grid.point_fields[f];
        const auto nc = static_cast<std::size_t>(fa.components);
        for (std::size_t c = 0; c < nc; ++c)
          if (!same_bits(fa.values[static_cast<std::size_t>(fl) * nc + c], fb.values[static_cast<std::size_t>(r.local) * nc + c]))
            throw std::invalid_argument(fmt::format("global point id {} has different values of field '{}' in {} and {}",
                                                    r.gid, fa.name, a.source, fp == r.piece ? "again there" : b.source));
      }
    }
    m.to_merged[r.piece][static_cast<std::size_t>(r.local)] = static_cast<i64>(m.ids.size()) - 1;
  }
  return m;
}

/// The cells' keys, flat: a cell's global id when every piece has them, else its type and its
/// corners' global ids in order.
struct CellKeys {
  bool by_id = false;
  std::vector<i64> flat;
  std::vector<std::size_t> begin;  // per (piece, cell) in order; one more at the end
  std::vector<std::size_t> first;  // first (piece, cell) index of each piece
  [[nodiscard]] std::span<const i64> of(std::size_t i) const { return {flat.data() + begin[i], begin[i + 1] - begin[i]}; }
};

CellKeys cell_keys(std::span<const GridPiece> pieces) {
  const bool by_id = std::all_of(pieces.begin(), pieces.end(),
                                 [](const GridPiece& p) { return p.grid.num_cells() == 0 || !p.cell_ids.empty(); });
  CellKeys k;
  k.by_id = by_id;
  for (const auto& p : pieces) {
    k.first.push_back(k.begin.size());
    const auto& g = p.grid;
    for (std::size_t c = 0; c < g.num_cells(); ++c) {
      k.begin.push_back(k.flat.size());
      if (by_id) {
        k.flat.push_back(p.cell_ids[c]);
        continue;
      }
      k.flat.push_back(g.cell_types[c]);
      for (i64 q = g.offsets[c]; q < g.offsets[c + 1]; ++q) k.flat.push_back(p.point_ids[static_cast<std::size_t>(g.connectivity[q])]);
    }
  }
  k.begin.push_back(k.flat.size());
  return k;
}

/// Appends cell c of piece p to `out`, its point ids mapped to the merged grid's.
/// `faces`: some piece has polyhedra, so every cell gets a face offset.
void append_cell(UnstructuredGrid& out, const GridPiece& p, std::size_t c, const std::vector<i64>& to_merged, bool faces) {
  const auto& g = p.grid;
  out.cell_types.push_back(g.cell_types[c]);
  for (i64 q = g.offsets[c]; q < g.offsets[c + 1]; ++q)
    out.connectivity.push_back(to_merged[static_cast<std::size_t>(g.connectivity[q])]);
  out.offsets.push_back(static_cast<i64>(out.connectivity.size()));
  if (!faces) return;
  if (g.face_offsets.empty() || g.face_offsets[c] < 0) {
    out.face_offsets.push_back(-1);
    return;
  }
  out.face_offsets.push_back(static_cast<i64>(out.faces.size()));
  const auto bad = [&] {
    return std::invalid_argument(fmt::format("{}: cell {}: its face stream runs past `faces` or names a point out "
                                             "of range", p.source, c));
  };
  std::size_t q = static_cast<std::size_t>(g.face_offsets[c]);
  const auto next = [&] {
    if (q >= g.faces.size()) throw bad();
    return g.faces[q++];
  };
  const i64 nf = next();
  out.faces.push_back(nf);
  for (i64 f = 0; f < nf; ++f) {
    const i64 n = next();
    out.faces.push_back(n);
    for (i64 i = 0; i < n; ++i) {
      const i64 id = next();
      if (id < 0 || static_cast<std::size_t>(id) >= to_merged.size()) throw bad();
      out.faces.push_back(to_merged[static_cast<std::size_t>(id)]);
    }
  }
}

}  // namespace

MergedPieces merge_pieces(std::span<const GridPiece> pieces, bool whole) {
  for (const auto& p : pieces) check_piece(p);
  check_fields(pieces);
  PointMerge pm = merge_points(pieces);
  MergedPieces out;
  UnstructuredGrid& g = out.grid;
  const std::size_t P = pm.ids.size();
  g.points.resize(P);
  const GridPiece* with_fields = nullptr;
  for (const auto& p : pieces)
    if (p.grid.num_points() > 0) {
      with_fields = &p;
      break;
    }
  if (with_fields)
    for (const auto& f : with_fields->grid.point_fields)
      g.point_fields.push_back({f.name, f.components, std::vector<double>(P * static_cast<std::size_t>(f.components))});
  for (std::size_t m = 0; m < P; ++m) {
    const auto [k, l] = pm.first[m];
    const auto& src = pieces[k].grid;
    g.points[m] = src.points[static_cast<std::size_t>(l)];
    for (std::size_t f = 0; f < g.point_fields.size(); ++f) {
      const auto nc = static_cast<std::size_t>(g.point_fields[f].components);
      std::copy_n(src.point_fields[f].values.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(l) * nc), nc,
                  g.point_fields[f].values.begin() + static_cast<std::ptrdiff_t>(m * nc));
    }
  }
  for (const auto& p : pieces)
    for (const auto& a : p.grid.other_arrays)
      if (std::find(g.other_arrays.begin(), g.other_arrays.end(), a) == g.other_arrays.end()) g.other_arrays.push_back(a);

  // own cells in piece order; then the ghosts no merged piece owns, once each, in key order
  const CellKeys keys = cell_keys(pieces);
  const bool faces = std::any_of(pieces.begin(), pieces.end(), [](const GridPiece& p) { return !p.grid.face_offsets.empty(); });
  const auto key_less = [&](std::size_t a, std::size_t b) {
    const auto ka = keys.of(a), kb = keys.of(b);
    return std::lexicographical_compare(ka.begin(), ka.end(), kb.begin(), kb.end());
  };
  const auto key_equal = [&](std::size_t a, std::size_t b) {
    const auto ka = keys.of(a), kb = keys.of(b);
    return std::equal(ka.begin(), ka.end(), kb.begin(), kb.end());
  };
  std::vector<std::size_t> own, ghost;
  std::vector<std::uint32_t> piece_of(keys.begin.size() - 1);
  g.offsets.assign(1, 0);
  for (std::uint32_t k = 0; k < pieces.size(); ++k)
    for (std::size_t c = 0; c < pieces[k].grid.num_cells(); ++c) {
      const std::size_t i = keys.first[k] + c;
      piece_of[i] = k;
      if (pieces[k].is_ghost(c)) {
        ghost.push_back(i);
      } else {
        own.push_back(i);
        append_cell(g, pieces[k], c, pm.to_merged[k], faces);
      }
    }
  out.own_cells = own.size();
  std::vector<std::size_t> own_sorted = own;
  std::sort(own_sorted.begin(), own_sorted.end(), key_less);
  for (std::size_t i = 1; i < own_sorted.size(); ++i)
    if (key_equal(own_sorted[i - 1], own_sorted[i]))
      throw std::invalid_argument(fmt::format(
          "{} and {} own the same cell ({})", pieces[piece_of[own_sorted[i - 1]]].source,
          pieces[piece_of[own_sorted[i]]].source,
          keys.by_id ? fmt::format("global cell id {}", keys.of(own_sorted[i])[0]) : std::string("the same corners")));
  std::stable_sort(ghost.begin(), ghost.end(), key_less);
  for (std::size_t j = 0; j < ghost.size(); ++j) {
    const std::size_t i = ghost[j];
    if (j > 0 && key_equal(ghost[j - 1], i)) continue;
    if (std::binary_search(own_sorted.begin(), own_sorted.end(), i, key_less)) continue;
    const std::uint32_t k = piece_of[i];
    if (whole)
      throw std::invalid_argument(fmt::format("{}: ghost cell {} is no piece's own cell", pieces[k].source, i - keys.first[k]));
    append_cell(g, pieces[k], i - keys.first[k], pm.to_merged[k], faces);
  }
  out.point_ids = std::move(pm.ids);
  return out;
}

}  // namespace snapmc::mesher
