// Steps 4–6 of the unstructured mesher (unstructured_mesher.hpp): the faces that can carry flat
// or boundary triangles and their neighbours, then each cell's triangles (table entry or flat
// polygon, the duplicate policy, the §5 boundary faces) counted, prefix-summed and written.
#include "unstructured/context.hpp"

#include "detail/cell_rules.hpp"

#include <tbb/parallel_sort.h>

#include <atomic>
#include <bit>

namespace snapmc::mesher::unstructured {
namespace {

// ---- candidate faces (no '+', at least three '=' corners) and their neighbours

struct FaceRec {
  u64 k0, k1, owner;
  bool operator<(const FaceRec& o) const { return k0 != o.k0 ? k0 < o.k0 : (k1 != o.k1 ? k1 < o.k1 : owner < o.owner); }
  [[nodiscard]] bool same(const FaceRec& o) const { return k0 == o.k0 && k1 == o.k1; }
};

bool candidate(const Ctx& X, const TypeInfo& T, const i64* ids, std::size_t f) {
  int eq = 0;
  for (int v : T.facets[f]) {
    const auto l = X.lab[ids[v]];
    if (l == kPosCode || l == kInvalidCode) return false;
    eq += l == kZeroCode;
  }
  return eq >= 3;
}

/// Facet f of cell c by its sorted point ids: the three smallest, then the fourth (quads) or a
/// hash of the rest.
FaceRec face_record(const TypeInfo& T, const i64* ids, i64 c, std::size_t f) {
  u64 sv[kMaxFacetCorners];
  const auto& F = T.facets[f];
  assert(F.size() <= kMaxFacetCorners);
  for (std::size_t i = 0; i < F.size(); ++i) sv[i] = static_cast<u64>(ids[F[i]]);
  std::sort(sv, sv + F.size());
  u64 last = 0xffffffffu;
  if (F.size() == 4) last = sv[3];
  if (F.size() > 4) {  // a hash of the rest: faces of >= 5 corners sharing 3 ids are not expected
    u64 h = 1469598103934665603ull ^ F.size();
    for (std::size_t i = 3; i < F.size(); ++i) h = (h ^ sv[i]) * 1099511628211ull;
    last = (h ^ (h >> 32)) & 0xfffffffeu;
  }
  return {(sv[0] << 32) | sv[1], (sv[2] << 32) | last, (static_cast<u64>(c) << 6) | f};
}

/// The candidate faces of all meshed cells, cells in order (count, prefix sums, fill).
std::vector<FaceRec> candidate_faces(const Ctx& X) {
  const std::size_t C = X.num_cells();
  std::vector<u64> fcount(C + 1, 0);
  par(C, [&](i64 b, i64 e) {
    for (i64 c = b; c < e; ++c) {
      if (X.ctype[c] < 0) continue;
      const auto& T = X.type_of(c);
      const i64* ids = X.ref(c);
      u64 n = 0;
      for (std::size_t f = 0; f < T.facets.size(); ++f) n += candidate(X, T, ids, f);
      fcount[c + 1] = n;
    }
  });
  for (std::size_t c = 0; c < C; ++c) fcount[c + 1] += fcount[c];
  std::vector<FaceRec> frec(fcount[C]);
  par(C, [&](i64 b, i64 e) {
    for (i64 c = b; c < e; ++c) {
      if (fcount[c + 1] == fcount[c]) continue;
      const auto& T = X.type_of(c);
      const i64* ids = X.ref(c);
      u64 k = fcount[c];
      for (std::size_t f = 0; f < T.facets.size(); ++f)
        if (candidate(X, T, ids, f)) frec[k++] = face_record(T, ids, c, f);
      assert(k == fcount[c + 1]);  // writes stay inside the cell's slot
    }
  });
  return frec;
}

// ---- one cell's triangles

struct Counts {
  u64 nonfinite = 0, dup = 0, bnd = 0;
};

/// Emits the '=' polygon of facet `fi` of cell `c` (the corners labelled '='), oriented as the
/// table's flat triangles (`dir`), flipped if `flip`, fanned from the smallest global id.
/// With out == nullptr only counts.
int emit_polygon(const Ctx& X, const TypeInfo& T, const i64* ids, int fi, int dir, bool flip, TriKeys* out) {
  const auto& F = T.facets[fi];
  assert(F.size() <= kMaxFacetCorners);
  i64 poly[kMaxFacetCorners];
  int m = 0;
  for (int v : F)
    if (X.lab[ids[v]] == kZeroCode) poly[m++] = ids[v];
  if (m < 3) return 0;
  if ((dir < 0) != flip) std::reverse(poly, poly + m);
  if (out) {
    const int s = static_cast<int>(std::min_element(poly, poly + m) - poly);
    for (int i = 1; i + 1 < m; ++i)
      out[i - 1] = {2 * static_cast<u64>(poly[s]), 2 * static_cast<u64>(poly[(s + i) % m]),
                    2 * static_cast<u64>(poly[(s + i + 1) % m])};
  }
  return m - 2;
}

/// The table entry's triangles of a non-flat cell, keyed by mesh point or mesh edge.
int emit_entry(const Ctx& X, const TypeInfo& T, const i64* ids, std::uint32_t code, bool flip, TriKeys* out) {
  const auto tris = T.table->entry(code);
  if (out)
    for (std::size_t t = 0; t < tris.size(); ++t) {
      TriKeys key{};
      for (int i = 0; i < 3; ++i) {
        const int s = T.slot[tris[t][i]];
        if (s < T.n) {
          key[i] = 2 * static_cast<u64>(ids[s]);
        } else {
          const auto& e = T.edges[s - T.n];
          key[i] = 2 * static_cast<u64>(X.edge_id(ids[e[0]], ids[e[1]])) + 1;
        }
      }
      if (flip) std::swap(key[1], key[2]);
      out[t] = key;
    }
  return static_cast<int>(tris.size());
}

/// Entry index of facet f's labels with the cell's other corners '-', and whether a corner is '+'.
struct FacetCode {
  std::uint32_t code;
  bool plus;
};
FacetCode facet_code(const Ctx& X, const TypeInfo& T, const i64* ids, int f) {
  std::uint32_t bcode = 0;
  bool plus = false;
  for (int v : T.facets[f]) {
    const auto l = X.lab[ids[v]];
    plus |= l == kPosCode;
    bcode += l * T.pow3[v];
  }
  return {bcode, plus};
}

/// The boundary faces of cell c that get §5 triangles (a bit per facet). A boundary face that is
/// also the cell's flat facet is a duplicate pair: the policy may drop the boundary copy or clear
/// `keep_cell`.
u64 boundary_faces(const Ctx& X, const TypeInfo& T, i64 c, const i64* ids, int fl, bool& keep_cell, Counts& cnt) {
  u64 faces = 0;
  for (int f = 0; f < static_cast<int>(T.facets.size()); ++f) {
    const FacetCode fc = facet_code(X, T, ids, f);
    const bool flat_here = !fc.plus && T.flat[fc.code] == f;  // (no table look-up when a '+' decides)
    if (!detail::boundary_facet_has_triangles(fc.plus, flat_here)) continue;
    if (X.neighbour(c, f) != -1) continue;  // not a boundary face
    if (f == fl) {
      cnt.dup += emit_polygon(X, T, ids, f, 1, false, nullptr);
      if (!detail::keep_flat_copy(X.opt.duplicates, true)) keep_cell = false;
      if (!detail::keep_flat_copy(X.opt.duplicates, false)) continue;
    }
    faces |= u64{1} << f;
  }
  return faces;
}

/// The smallest point id of cell c off its facet f.
i64 smallest_off_facet(const Ctx& X, i64 c, int f) {
  const auto& T = X.type_of(c);
  const i64* ids = X.ref(c);
  std::uint32_t on = 0;  // facet corners, a bit per cell vertex (at most kMaxVertices)
  for (int v : T.facets[f]) on |= 1u << v;
  i64 m = std::numeric_limits<i64>::max();
  for (int v = 0; v < T.n; ++v)
    if (!(on >> v & 1u)) m = std::min(m, ids[v]);
  return m;
}

/// Of two cells sharing a face (facet f of c, facet nf of nc), whether c is the lower: its
/// smallest point id off the face is smaller. Two cells with the same smallest point off the
/// face overlap (a duplicated element, say): each is the lower, so KeepOne keeps both copies and
/// the pair is counted from both sides — nothing about them tells one from the other, and cell
/// order must not (a process of a partitioned mesh sees its own cells first). The one rule of the
/// duplicate policy (unstructured_mesher.hpp, step 6).
bool lower_of_pair(const Ctx& X, i64 c, int f, i64 nc, int nf) {
  const i64 a = smallest_off_facet(X, c, f), b = smallest_off_facet(X, nc, nf);
  return a <= b;
}

/// Whether the cell's flat piece on facet fl survives the duplicate policy against the cell
/// across fl (kept unless that cell is flat on the same face and the policy drops this copy).
bool keep_against_neighbour(const Ctx& X, const TypeInfo& T, i64 c, const i64* ids, int fl, Counts& cnt) {
  const i64 nbr = X.neighbour(c, fl);
  if (nbr < 0) return true;
  const i64 nc = nbr >> 6;
  const int nf = static_cast<int>(nbr & 63);
  bool nbad = false;
  const std::uint32_t ncode = X.code_of(nc, &nbad);
  if (nbad || X.type_of(nc).flat[ncode] != nf) return true;
  const bool lower = lower_of_pair(X, c, fl, nc, nf);
  if (lower) cnt.dup += emit_polygon(X, T, ids, fl, 1, false, nullptr);
  return detail::keep_flat_copy(X.opt.duplicates, lower);
}

/// Triangles of cell c (keys: 2·point or 2·edge+1). With out == nullptr only counts.
int emit_cell(const Ctx& X, i64 c, TriKeys* out, Counts& cnt) {
  if (X.ctype[c] < 0 || !X.emits(c)) return 0;
  const auto& T = X.type_of(c);
  const i64* ids = X.ref(c);
  bool bad = false;
  const std::uint32_t code = X.code_of(c, &bad);
  if (bad) {
    ++cnt.nonfinite;
    return 0;
  }
  const bool flip = ((X.cflags[c] & kMirrored) != 0) != T.reverse;
  const int fl = T.flat[code];
  // boundary faces first decide whether the cell's own flat piece is kept; emitted after it
  bool keep_cell = true;
  assert(T.facets.size() <= kMaxFacets);  // one bit per facet
  const u64 bfaces = X.opt.boundary_triangles ? boundary_faces(X, T, c, ids, fl, keep_cell, cnt) : 0;
  // a flat facet on the boundary has no neighbour, so at most one of the two rules applies
  if (fl >= 0) keep_cell = keep_cell && keep_against_neighbour(X, T, c, ids, fl, cnt);
  int k = 0;
  if (keep_cell)
    k += fl >= 0 ? emit_polygon(X, T, ids, fl, T.flat_dir[code], flip, out) : emit_entry(X, T, ids, code, flip, out);
  for (u64 rest = bfaces; rest; rest &= rest - 1) {
    const int f = std::countr_zero(rest);  // in facet order, as they were found
    const int dir = T.flat_dir[facet_code(X, T, ids, f).code];
    const int m = emit_polygon(X, T, ids, f, dir, !flip, out ? out + k : nullptr);  // reversed: faces out
    cnt.bnd += m;
    k += m;
  }
  return k;
}

}  // namespace

void find_candidate_faces(Ctx& X, UnstructuredMeshStats& st) {
  std::vector<FaceRec> frec = candidate_faces(X);
  tbb::parallel_sort(frec.begin(), frec.end());
  X.facet_nbr.clear();
  X.facet_nbr.reserve(frec.size());
  for (std::size_t i = 0; i < frec.size();) {
    std::size_t j = i + 1;
    while (j < frec.size() && frec[j].same(frec[i])) ++j;
    if (j - i == 1) {
      st.boundary_faces += X.emits(static_cast<i64>(frec[i].owner >> 6));
      X.facet_nbr.push_back({frec[i].owner, -1});
    } else if (j - i == 2) {
      X.facet_nbr.push_back({frec[i].owner, static_cast<i64>(frec[i + 1].owner)});
      X.facet_nbr.push_back({frec[i + 1].owner, static_cast<i64>(frec[i].owner)});
    } else {
      for (std::size_t k = i; k < j; ++k) X.facet_nbr.push_back({frec[k].owner, -2});
    }
    i = j;
  }
  tbb::parallel_sort(X.facet_nbr.begin(), X.facet_nbr.end());
}

std::vector<TriKeys> extract_triangles(const Ctx& X, UnstructuredMeshStats& st) {
  const std::size_t C = X.num_cells();
  std::vector<u64> toff(C + 1, 0);
  std::atomic<u64> a_nonfinite{0}, a_dup{0}, a_bnd{0};
  par(C, [&](i64 b, i64 e) {
    Counts cnt;
    for (i64 c = b; c < e; ++c) toff[c + 1] = emit_cell(X, c, nullptr, cnt);
    a_nonfinite += cnt.nonfinite;
    a_dup += cnt.dup;
    a_bnd += cnt.bnd;
  }, 512);
  for (std::size_t c = 0; c < C; ++c) toff[c + 1] += toff[c];
  st.skipped_nonfinite = a_nonfinite.load();
  st.duplicate_pairs = a_dup.load();
  st.boundary_triangles = a_bnd.load();
  std::vector<TriKeys> tk(toff[C]);
  par(C, [&](i64 b, i64 e) {
    Counts cnt;
    for (i64 c = b; c < e; ++c) {
      [[maybe_unused]] const int k = emit_cell(X, c, tk.data() + toff[c], cnt);
      assert(static_cast<u64>(k) == toff[c + 1] - toff[c]);  // the write pass fills exactly the counted slot
    }
  }, 512);
  return tk;
}

}  // namespace snapmc::mesher::unstructured
