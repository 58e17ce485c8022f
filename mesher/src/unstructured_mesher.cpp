// SnapMC over unstructured meshes (unstructured_mesher.hpp).
#include <snapmc/core/label.hpp>
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <snapmc/core/vtk_order.hpp>

namespace snapmc::mesher {
namespace {

using u64 = std::uint64_t;
using i64 = std::int64_t;
using Clock = std::chrono::steady_clock;
using Dup = UnstructuredMeshOptions::Duplicates;

constexpr int kMaxVertices = 12;  // 3^12 table entries; also fits the 32-bit vertex masks
constexpr std::uint8_t kMirrored = 0x80;
enum Skip : std::uint8_t { kOk = 0, kLowerDim, kDegenerate, kInverted, kNonconvex, kUnsupported };

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// A cell type as the hot loops see it: its table re-indexed to cell-local slots.
struct TypeInfo {
  std::string name;
  const tablegen::IsoTable* table = nullptr;
  int n = 0;
  std::vector<std::array<int, 2>> edges;
  std::vector<std::vector<int>> facets;  ///< reference order, outward
  std::vector<int> slot;                 ///< iso-vertex id -> local vertex v (< n) or n + edge
  std::vector<std::int8_t> flat;         ///< per entry: the facet all its triangles lie in, or -1
  std::vector<std::int8_t> flat_dir;     ///< +1: the flat triangles follow the facet's cycle
  bool reverse = false;                  ///< table faces '+': flip to face '-'
  std::vector<std::uint32_t> pow3;
};

void build_type(TypeInfo& T, const tablegen::IsoTable& table, const std::string& what) {
  const auto fail = [&](const std::string& m) {
    throw std::invalid_argument("isosurface table for " + what + ": " + m);
  };
  T.table = &table;
  T.n = table.cell.num_vertices();
  if (table.labels != tablegen::Labels::Ternary) fail("a ternary ('-','=','+') table is required");
  if (T.n < 4 || T.n > kMaxVertices) fail("unsupported number of cell vertices " + std::to_string(T.n));
  if (table.num_entries() != tablegen::num_entries(tablegen::Labels::Ternary, T.n))
    fail("expected " + std::to_string(tablegen::num_entries(tablegen::Labels::Ternary, T.n)) + " entries, got " +
         std::to_string(table.num_entries()));
  if (table.offsets.back() != table.triangles.size()) fail("offsets do not end at the triangle count");
  T.reverse = table.orientation == tablegen::Orientation::TowardPositive;
  for (const auto& e : table.cell.edges) T.edges.push_back({e[0], e[1]});
  T.facets = table.cell.facets;
  T.pow3.resize(static_cast<std::size_t>(T.n));
  std::uint32_t p = 1;
  for (int i = 0; i < T.n; ++i, p *= 3) T.pow3[static_cast<std::size_t>(i)] = p;
  for (const auto& iv : table.iso_vertices) {
    if (iv.kind == tablegen::IsoVertex::Kind::Vertex) {
      if (iv.index < 0 || iv.index >= T.n) fail("iso-vertex on a cell vertex out of range");
      T.slot.push_back(iv.index);
    } else {
      if (iv.index < 0 || iv.index >= table.cell.num_edges()) fail("iso-vertex on a cell edge out of range");
      T.slot.push_back(T.n + iv.index);
    }
  }
  std::vector<std::uint32_t> fmask;
  for (const auto& f : T.facets) {
    std::uint32_t m = 0;
    for (int v : f) m |= 1u << v;
    fmask.push_back(m);
  }
  const std::size_t ne = table.num_entries();
  T.flat.assign(ne, -1);
  T.flat_dir.assign(ne, 1);
  for (std::size_t e = 0; e < ne; ++e) {
    const auto tris = table.entry(e);
    if (tris.empty()) continue;
    std::uint32_t used = 0;
    bool edge_used = false;
    for (const auto& t : tris)
      for (auto id : t) {
        if (id >= T.slot.size()) fail("entry " + std::to_string(e) + " uses iso-vertex " + std::to_string(id) + " out of range");
        const int s = T.slot[id];
        if (s >= T.n) edge_used = true;
        else used |= 1u << s;
      }
    if (edge_used) continue;
    for (std::size_t f = 0; f < fmask.size(); ++f) {
      if ((used & ~fmask[f]) != 0) continue;
      T.flat[e] = static_cast<std::int8_t>(f);
      const auto& F = T.facets[f];
      const auto m = static_cast<int>(F.size());
      const auto pos = [&](int v) { return static_cast<int>(std::find(F.begin(), F.end(), v) - F.begin()); };
      const auto& t = tris[0];
      const int pa = pos(T.slot[t[0]]), pb = pos(T.slot[t[1]]), pc = pos(T.slot[t[2]]);
      T.flat_dir[e] = static_cast<std::int8_t>(((pb - pa + m) % m) < ((pc - pa + m) % m) ? 1 : -1);
      break;
    }
  }
}

/// Catalogue name of a fixed VTK type, or "" (lower-dim / unsupported / polyhedron).
const char* catalogue_name(std::uint8_t t) {
  switch (t) {
    case cells::kVtkTetra: return "tetrahedron";
    case cells::kVtkVoxel:
    case cells::kVtkHexahedron: return "cube";
    case cells::kVtkWedge: return "wedge";
    case cells::kVtkPyramid: return "pyramid";
    case cells::kVtkPentagonalPrism: return "pentagonal-prism";
    case cells::kVtkHexagonalPrism: return "hexagonal-prism";
    default: return "";
  }
}
int catalogue_vertices(std::uint8_t t) {
  switch (t) {
    case cells::kVtkTetra: return 4;
    case cells::kVtkVoxel:
    case cells::kVtkHexahedron: return 8;
    case cells::kVtkWedge: return 6;
    case cells::kVtkPyramid: return 5;
    case cells::kVtkPentagonalPrism: return 10;
    case cells::kVtkHexagonalPrism: return 12;
    default: return 0;
  }
}
bool lower_dimensional(std::uint8_t t) {
  return t <= cells::kVtkQuad || t == cells::kVtkQuadraticEdge || t == cells::kVtkQuadraticTriangle ||
         t == cells::kVtkQuadraticQuad || t == cells::kVtkBiquadraticQuad || t == cells::kVtkQuadraticLinearQuad ||
         t == cells::kVtkBiquadraticTriangle;
}

/// Faces of the catalogue cells, for matching polyhedra against them (the hexagonal prism has no
/// compiled-in table, so its faces are spelled out: hexagon 0..5 under 6..11).
std::vector<std::pair<std::string, std::vector<std::vector<int>>>> catalogue_faces() {
  std::vector<std::pair<std::string, std::vector<std::vector<int>>>> out;
  for (auto name : builtin_table_cells())
    if (const auto* t = builtin_table(name, tablegen::Labels::Ternary)) out.emplace_back(std::string(name), t->cell.facets);
  std::vector<std::vector<int>> hp{{0, 5, 4, 3, 2, 1}, {6, 7, 8, 9, 10, 11}};
  for (int i = 0; i < 6; ++i) hp.push_back({i, (i + 1) % 6, (i + 1) % 6 + 6, i + 6});
  out.emplace_back("hexagonal-prism", hp);
  return out;
}

struct CatalogueCode {
  std::string name;
  std::vector<int> order;
};
const std::map<std::vector<int>, CatalogueCode>& catalogue_codes() {
  static const std::map<std::vector<int>, CatalogueCode> m = [] {
    std::map<std::vector<int>, CatalogueCode> r;
    for (const auto& [name, faces] : catalogue_faces()) {
      int n = 0;
      for (const auto& f : faces)
        for (int v : f) n = std::max(n, v + 1);
      std::vector<int> order;
      auto code = polyhedron_canonical_code(faces, n, &order);
      if (!code.empty()) r.emplace(std::move(code), CatalogueCode{name, std::move(order)});
    }
    return r;
  }();
  return m;
}

using P3 = std::array<double, 3>;
inline P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double norm(const P3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
inline double det3(const P3& u, const P3& v, const P3& w) {
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/// Sign of orient(a,b,c,d) = det(b-a, c-a, d-a), 0 when below a conservative error bound.
inline int orient_sign(const P3& a, const P3& b, const P3& c, const P3& d) {
  const P3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
  const double o = det3(u, v, w);
  const double bound = 1e-12 * norm(u) * norm(v) * norm(w);
  return o > bound ? 1 : (o < -bound ? -1 : 0);
}

/// Corner tests of a cell given by its facets over global ids `ids` (local indices in facets).
/// Returns kOk (negative = proper orientation: facets outward), kOk|kMirrored (all positive),
/// or a skip reason.
double signed_volume(const std::vector<std::vector<int>>& facets, const i64* ids, int n,
                     const std::vector<std::array<double, 3>>& pts) {
  P3 o{0, 0, 0};
  for (int v = 0; v < n; ++v)
    for (int d = 0; d < 3; ++d) o[static_cast<std::size_t>(d)] += pts[static_cast<std::size_t>(ids[v])][static_cast<std::size_t>(d)] / n;
  double vol = 0;
  for (const auto& F : facets)
    for (std::size_t i = 1; i + 1 < F.size(); ++i)
      vol += det3(sub(pts[static_cast<std::size_t>(ids[F[0]])], o), sub(pts[static_cast<std::size_t>(ids[F[i]])], o),
                  sub(pts[static_cast<std::size_t>(ids[F[i + 1]])], o));
  return vol / 6.0;
}

std::uint8_t classify_geometry(const std::vector<std::vector<int>>& facets, const i64* ids, int n,
                               const std::vector<std::array<double, 3>>& pts) {
  if (n == 4 && facets.size() == 4) {
    // a tetrahedron: every corner test is the one volume sign. orient(v0..v3) > 0 for the
    // reference tetrahedron, whose corner tests (outward facets against the opposite vertex) are
    // negative.
    const int s = orient_sign(pts[static_cast<std::size_t>(ids[0])], pts[static_cast<std::size_t>(ids[1])],
                              pts[static_cast<std::size_t>(ids[2])], pts[static_cast<std::size_t>(ids[3])]);
    if (s == 0) return kDegenerate;
    return s > 0 ? std::uint8_t{kOk} : static_cast<std::uint8_t>(kOk | kMirrored);
  }
  int npos = 0, nneg = 0;
  for (const auto& F : facets) {
    const auto m = F.size();
    std::uint32_t in = 0;
    for (int v : F) in |= 1u << v;
    for (std::size_t i = 0; i < m; ++i) {
      const P3& a = pts[static_cast<std::size_t>(ids[F[(i + m - 1) % m]])];
      const P3& b = pts[static_cast<std::size_t>(ids[F[i]])];
      const P3& c = pts[static_cast<std::size_t>(ids[F[(i + 1) % m]])];
      for (int d = 0; d < n; ++d) {
        if (in >> d & 1u) continue;
        const int s = orient_sign(a, b, c, pts[static_cast<std::size_t>(ids[d])]);
        if (s == 0) return kDegenerate;
        (s > 0 ? npos : nneg)++;
      }
    }
  }
  if (npos == 0) return kOk;
  if (nneg == 0) return kOk | kMirrored;
  // mixed: the signed volume says which orientation the cell "means"; tests against it = tangled
  const double vol = signed_volume(facets, ids, n, pts);
  const bool majority_proper = nneg > npos;
  return (vol > 0) != majority_proper ? kInverted : kNonconvex;
}


/// A polyhedron cell parsed: local faces (consistently oriented), or a skip reason.
struct PolyParse {
  std::uint8_t skip = kOk;
  std::vector<std::vector<int>> faces;
};

PolyParse parse_polyhedron(const UnstructuredGrid& g, std::size_t c) {
  PolyParse r;
  const i64 b = g.offsets[c], e = g.offsets[c + 1];
  const int n = static_cast<int>(e - b);
  if (n > kMaxVertices) {
    r.skip = kUnsupported;
    return r;
  }
  const i64* ids = g.connectivity.data() + b;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j)
      if (ids[i] == ids[j]) {
        r.skip = kDegenerate;
        return r;
      }
  const auto where = [&](const std::string& m) {
    return std::invalid_argument("unstructured mesh: polyhedron cell " + std::to_string(c) + ": " + m);
  };
  if (g.face_offsets.size() != g.num_cells() || g.face_offsets[c] < 0) throw where("no face stream (face_offsets)");
  std::size_t p = static_cast<std::size_t>(g.face_offsets[c]);
  const auto next = [&]() {
    if (p >= g.faces.size()) throw where("face stream runs past the end of `faces`");
    return g.faces[p++];
  };
  const i64 nf = next();
  if (nf < 4 || nf > 64) {
    r.skip = kDegenerate;
    if (nf < 0 || nf > 1000000) throw where("bad face count " + std::to_string(nf));
    for (i64 f = 0; f < nf; ++f) {
      const i64 m = next();
      if (m < 0) throw where("negative face size");
      for (i64 k = 0; k < m; ++k) (void)next();
    }
    return r;
  }
  r.faces.resize(static_cast<std::size_t>(nf));
  for (i64 f = 0; f < nf; ++f) {
    const i64 m = next();
    if (m < 0) throw where("negative face size");
    for (i64 k = 0; k < m; ++k) {
      const i64 id = next();
      int loc = -1;
      for (int i = 0; i < n; ++i)
        if (ids[i] == id) loc = i;
      if (loc < 0) r.skip = kDegenerate;  // face point not among the cell's points
      r.faces[static_cast<std::size_t>(f)].push_back(loc);
    }
  }
  if (r.skip != kOk) return r;
  // orient the faces consistently by propagation across shared edges
  const auto N = static_cast<std::size_t>(n);
  std::vector<std::array<int, 4>> emap(N * N, {-1, 0, -1, 0});  // (face, dir) twice per undirected edge
  for (std::size_t f = 0; f < r.faces.size(); ++f) {
    const auto& F = r.faces[f];
    if (F.size() < 3) {
      r.skip = kDegenerate;
      return r;
    }
    for (std::size_t i = 0; i < F.size(); ++i) {
      int u = F[i], v = F[(i + 1) % F.size()];
      if (u == v) {
        r.skip = kDegenerate;
        return r;
      }
      const int dir = u < v ? 1 : -1;
      if (u > v) std::swap(u, v);
      auto& slot = emap[static_cast<std::size_t>(u * n + v)];
      if (slot[0] < 0) slot[0] = static_cast<int>(f), slot[1] = dir;
      else if (slot[2] < 0) slot[2] = static_cast<int>(f), slot[3] = dir;
      else {
        r.skip = kDegenerate;
        return r;
      }
    }
  }
  std::vector<int> flip(r.faces.size(), -1);
  std::vector<int> stack{0};
  flip[0] = 0;
  while (!stack.empty()) {
    const int f = stack.back();
    stack.pop_back();
    const auto& F = r.faces[static_cast<std::size_t>(f)];
    for (std::size_t i = 0; i < F.size(); ++i) {
      int u = F[i], v = F[(i + 1) % F.size()];
      if (u > v) std::swap(u, v);
      const auto& s = emap[static_cast<std::size_t>(u * n + v)];
      if (s[2] < 0) {
        r.skip = kDegenerate;
        return r;
      }
      const int other = s[0] == f ? s[2] : s[0];
      const int df = s[0] == f ? s[1] : s[3], dg = s[0] == f ? s[3] : s[1];
      // same stored direction -> opposite flips; opposite -> same flips
      const int want = df == dg ? 1 - flip[static_cast<std::size_t>(f)] : flip[static_cast<std::size_t>(f)];
      if (flip[static_cast<std::size_t>(other)] < 0) {
        flip[static_cast<std::size_t>(other)] = want;
        stack.push_back(other);
      } else if (flip[static_cast<std::size_t>(other)] != want) {
        r.skip = kDegenerate;
        return r;
      }
    }
  }
  for (std::size_t f = 0; f < r.faces.size(); ++f) {
    if (flip[f] < 0) {
      r.skip = kDegenerate;
      return r;
    }
    if (flip[f]) std::reverse(r.faces[f].begin(), r.faces[f].end());
  }
  return r;
}

struct Ctx {
  Ctx(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options) : g(grid), opt(options) {}
  const UnstructuredGrid& g;
  const UnstructuredMeshOptions& opt;
  const double* f = nullptr;  // field values
  std::vector<TypeInfo> types;
  std::vector<std::int16_t> ctype;  // type index or -1
  std::vector<std::uint8_t> cflags;  // Skip | kMirrored
  std::vector<i64> poly_ref;         // polyhedra: ids in reference order, at the positions of `offsets`
  std::vector<u64> edges;            // lo<<32 | hi, sorted unique
  std::vector<i64> erow;             // first edge with lo >= p
  /// Only faces with no '+' and at least three '=' corners can carry flat or boundary triangles;
  /// their neighbours, sorted by owner (cell<<6 | facet): neighbour owner, -1 boundary, -2
  /// non-manifold (three or more cells).
  std::vector<std::pair<u64, i64>> facet_nbr;
  [[nodiscard]] i64 neighbour(std::size_t c, int fi) const {
    const u64 key = (static_cast<u64>(c) << 6) | static_cast<u64>(fi);
    const auto it = std::lower_bound(facet_nbr.begin(), facet_nbr.end(), std::pair<u64, i64>{key, std::numeric_limits<i64>::min()});
    return it != facet_nbr.end() && it->first == key ? it->second : -3;  // -3: not a candidate face (cannot happen)
  }
  std::vector<std::uint8_t> lab0, lab;
  std::vector<i64> win;  // snapped points: winning edge

  [[nodiscard]] const i64* ref(std::size_t c) const {
    return (g.cell_types[c] == cells::kVtkPolyhedron ? poly_ref.data() : g.connectivity.data()) + g.offsets[c];
  }
  [[nodiscard]] i64 edge_id(i64 a, i64 b) const {
    if (a > b) std::swap(a, b);
    const u64 key = (static_cast<u64>(a) << 32) | static_cast<u64>(b);
    const auto* lo = edges.data() + erow[static_cast<std::size_t>(a)];
    const auto* hi = edges.data() + erow[static_cast<std::size_t>(a) + 1];
    return std::lower_bound(lo, hi, key) - edges.data();
  }
  [[nodiscard]] std::uint32_t code_of(std::size_t c, bool* bad) const {
    const auto& T = types[static_cast<std::size_t>(ctype[c])];
    const i64* ids = ref(c);
    std::uint32_t code = 0;
    for (int j = 0; j < T.n; ++j) {
      const auto l = lab[static_cast<std::size_t>(ids[j])];
      if (l == kInvalidCode) *bad = true;
      code += l * T.pow3[static_cast<std::size_t>(j)];
    }
    return code;
  }
};

struct Counts {
  u64 nonfinite = 0, dup = 0, bnd = 0;
};

/// Emits the '=' polygon of facet `fi` of cell `c` (the corners labelled '='), oriented as the
/// table's flat triangles (`dir`), flipped if `flip`, fanned from the smallest global id.
int emit_polygon(const Ctx& X, const TypeInfo& T, const i64* ids, int fi, int dir, bool flip, std::array<u64, 3>* out) {
  const auto& F = T.facets[static_cast<std::size_t>(fi)];
  i64 poly[64];
  int m = 0;
  for (int v : F)
    if (X.lab[static_cast<std::size_t>(ids[v])] == kZeroCode) poly[m++] = ids[v];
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

/// Triangles of cell c (keys: 2·point or 2·edge+1). With out == nullptr only counts.
int emit_cell(const Ctx& X, std::size_t c, std::array<u64, 3>* out, Counts& cnt) {
  if (X.ctype[c] < 0) return 0;
  const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
  const i64* ids = X.ref(c);
  bool bad = false;
  const std::uint32_t code = X.code_of(c, &bad);
  if (bad) {
    ++cnt.nonfinite;
    return 0;
  }
  const bool flip = ((X.cflags[c] & kMirrored) != 0) != T.reverse;
  const int fl = T.flat[code];
  const Dup dup = X.opt.duplicates;
  bool keep_cell = true;
  int k = 0;
  std::array<u64, 3>* o = out;
  const auto adv = [&](int m) {
    k += m;
    if (o) o += m;
  };
  // boundary faces first decide whether the cell's own flat piece is kept; emitted after it
  int bfaces[64];
  int nb = 0;
  if (X.opt.boundary_triangles)
    for (int f = 0; f < static_cast<int>(T.facets.size()); ++f) {
      std::uint32_t bcode = 0;
      bool plus = false;
      for (int v : T.facets[static_cast<std::size_t>(f)]) {
        const auto l = X.lab[static_cast<std::size_t>(ids[v])];
        plus |= l == kPosCode;
        bcode += l * T.pow3[static_cast<std::size_t>(v)];
      }
      if (plus || T.flat[bcode] != f) continue;
      if (X.neighbour(c, f) != -1) continue;  // not a boundary face
      if (f == fl) {
        cnt.dup += static_cast<u64>(emit_polygon(X, T, ids, f, 1, false, nullptr));
        if (dup == Dup::KeepOne) continue;
        if (dup == Dup::DropBoth) {
          keep_cell = false;
          continue;
        }
      }
      bfaces[nb++] = f;
    }
  if (fl >= 0) {
    const i64 nbr = X.neighbour(c, fl);
    if (nbr >= 0) {
      const auto nc = static_cast<std::size_t>(nbr >> 6);
      const int nf = static_cast<int>(nbr & 63);
      bool nbad = false;
      const std::uint32_t ncode = X.code_of(nc, &nbad);
      if (!nbad && X.types[static_cast<std::size_t>(X.ctype[nc])].flat[ncode] == nf) {
        if (c < nc) cnt.dup += static_cast<u64>(emit_polygon(X, T, ids, fl, 1, false, nullptr));
        if (dup == Dup::KeepOne) keep_cell = c < nc;
        if (dup == Dup::DropBoth) keep_cell = false;
      }
    }
  }
  if (keep_cell) {
    if (fl >= 0) {
      adv(emit_polygon(X, T, ids, fl, T.flat_dir[code], flip, o));
    } else {
      const auto tris = T.table->entry(code);
      if (o)
        for (std::size_t t = 0; t < tris.size(); ++t) {
          std::array<u64, 3> key{};
          for (int i = 0; i < 3; ++i) {
            const int s = T.slot[tris[t][static_cast<std::size_t>(i)]];
            if (s < T.n) {
              key[static_cast<std::size_t>(i)] = 2 * static_cast<u64>(ids[s]);
            } else {
              const auto& e = T.edges[static_cast<std::size_t>(s - T.n)];
              key[static_cast<std::size_t>(i)] = 2 * static_cast<u64>(X.edge_id(ids[e[0]], ids[e[1]])) + 1;
            }
          }
          if (flip) std::swap(key[1], key[2]);
          o[t] = key;
        }
      adv(static_cast<int>(tris.size()));
    }
  }
  for (int i = 0; i < nb; ++i) {
    const int f = bfaces[i];
    std::uint32_t bcode = 0;
    for (int v : T.facets[static_cast<std::size_t>(f)])
      bcode += X.lab[static_cast<std::size_t>(ids[v])] * T.pow3[static_cast<std::size_t>(v)];
    const int m = emit_polygon(X, T, ids, f, T.flat_dir[bcode], !flip, o);  // reversed: faces out
    cnt.bnd += static_cast<u64>(m);
    adv(m);
  }
  return k;
}

template <class F>
void par(i64 n, F&& fn, i64 grain = 1024) {
  tbb::parallel_for(tbb::blocked_range<i64>(0, n, grain), [&](const tbb::blocked_range<i64>& r) { fn(r.begin(), r.end()); });
}

SurfaceMesh run(const UnstructuredGrid& g, const UnstructuredMeshOptions& opt, UnstructuredMeshStats& st) {
  const auto t_all = Clock::now();
  const auto report = [&](double x) {
    if (opt.progress) opt.progress(x);
  };
  const std::size_t P = g.num_points(), C = g.num_cells();
  if (P >= (u64{1} << 32)) throw std::invalid_argument("unstructured mesh: more than 2^32 points are not supported");
  if (g.offsets.size() != C + 1 || g.offsets.front() != 0 ||
      g.offsets.back() != static_cast<i64>(g.connectivity.size()))
    throw std::invalid_argument("unstructured mesh: offsets must have num_cells()+1 entries from 0 to the connectivity size");
  for (std::size_t c = 0; c < C; ++c)
    if (g.offsets[c + 1] < g.offsets[c])
      throw std::invalid_argument("unstructured mesh: offsets decrease at cell " + std::to_string(c));
  for (std::size_t i = 0; i < g.connectivity.size(); ++i)
    if (g.connectivity[i] < 0 || static_cast<u64>(g.connectivity[i]) >= P)
      throw std::invalid_argument("unstructured mesh: point id " + std::to_string(g.connectivity[i]) +
                                  " out of range at connectivity[" + std::to_string(i) + "] (" + std::to_string(P) +
                                  " points)");

  // ---- field
  const PointField* field = nullptr;
  if (!opt.field.empty()) {
    std::string names;
    for (const auto& pf : g.point_fields) {
      if (pf.name == opt.field) field = &pf;
      names += (names.empty() ? "" : ", ") + pf.name;
    }
    if (!field)
      throw std::invalid_argument("unstructured mesh: no point field '" + opt.field + "' (fields: " +
                                  (names.empty() ? "none" : names) + ")");
  } else if (opt.field_index >= 0) {
    if (static_cast<std::size_t>(opt.field_index) >= g.point_fields.size())
      throw std::invalid_argument("unstructured mesh: field index " + std::to_string(opt.field_index) +
                                  " out of range (" + std::to_string(g.point_fields.size()) + " point fields)");
    field = &g.point_fields[static_cast<std::size_t>(opt.field_index)];
  } else {
    for (const auto& pf : g.point_fields)
      if (pf.components == 1) {
        field = &pf;
        break;
      }
    if (!field) throw std::invalid_argument("unstructured mesh: no scalar point field to contour");
  }
  if (field->components != 1)
    throw std::invalid_argument("unstructured mesh: point field '" + field->name + "' has " +
                                std::to_string(field->components) + " components, expected a scalar field");
  if (field->values.size() != P)
    throw std::invalid_argument("unstructured mesh: point field '" + field->name + "' has " +
                                std::to_string(field->values.size()) + " values for " + std::to_string(P) + " points");

  Ctx X(g, opt);
  X.f = field->values.data();
  const TableProvider& prov = *opt.tables;

  // ---- tables of the fixed types present
  auto t0 = Clock::now();
  std::map<std::string, int> type_index;
  const auto get_type = [&](const CellSignature& sig) {
    auto it = type_index.find(sig.name);
    if (it != type_index.end()) return it->second;
    const auto& table = prov.table_for(sig);
    TypeInfo T;
    T.name = sig.name;
    build_type(T, table, "cell type '" + sig.name + "'");
    if (T.n != sig.num_vertices)
      throw std::invalid_argument("isosurface table for cell type '" + sig.name + "' has " + std::to_string(T.n) +
                                  " vertices, expected " + std::to_string(sig.num_vertices));
    const int idx = static_cast<int>(X.types.size());
    X.types.push_back(std::move(T));
    type_index.emplace(sig.name, idx);
    return idx;
  };
  std::array<int, 256> fixed_type;
  fixed_type.fill(-1);
  {
    std::array<bool, 256> present{};
    for (auto t : g.cell_types) present[t] = true;
    for (int t = 0; t < 256; ++t)
      if (present[static_cast<std::size_t>(t)] && catalogue_vertices(static_cast<std::uint8_t>(t)) > 0) {
        CellSignature sig;
        sig.name = catalogue_name(static_cast<std::uint8_t>(t));
        sig.num_vertices = catalogue_vertices(static_cast<std::uint8_t>(t));
        fixed_type[static_cast<std::size_t>(t)] = get_type(sig);
      }
  }
  st.tables_s += seconds_since(t0);

  // ---- classify cells
  t0 = Clock::now();
  X.ctype.assign(C, -1);
  X.cflags.assign(C, kOk);
  const bool any_poly = std::find(g.cell_types.begin(), g.cell_types.end(), cells::kVtkPolyhedron) != g.cell_types.end();
  std::vector<std::vector<int>> poly_code;  // per cell (polyhedra only)
  std::vector<std::vector<int>> poly_order;
  if (any_poly) {
    poly_code.resize(C);
    poly_order.resize(C);
    X.poly_ref.assign(g.connectivity.size(), 0);
  }
  par(static_cast<i64>(C), [&](i64 b, i64 e) {
    for (i64 ci = b; ci < e; ++ci) {
      const auto c = static_cast<std::size_t>(ci);
      const std::uint8_t t = g.cell_types[c];
      if (lower_dimensional(t)) {
        X.cflags[c] = kLowerDim;
        continue;
      }
      if (t == cells::kVtkPolyhedron) {
        PolyParse pp = parse_polyhedron(g, c);
        if (pp.skip != kOk) {
          X.cflags[c] = pp.skip;
          continue;
        }
        const int n = static_cast<int>(g.offsets[c + 1] - g.offsets[c]);
        const i64* ids = g.connectivity.data() + g.offsets[c];
        const std::uint8_t geo = classify_geometry(pp.faces, ids, n, g.points);
        if ((geo & 0x7f) != kOk) {
          X.cflags[c] = geo;
          continue;
        }
        poly_code[c] = polyhedron_canonical_code(pp.faces, n, &poly_order[c]);
        if (poly_code[c].empty()) X.cflags[c] = kDegenerate;
        continue;
      }
      const int ti = fixed_type[t];
      if (ti < 0) {
        X.cflags[c] = kUnsupported;
        continue;
      }
      const auto& T = X.types[static_cast<std::size_t>(ti)];
      if (g.offsets[c + 1] - g.offsets[c] != T.n) {
        X.cflags[c] = kUnsupported;
        continue;
      }
      const i64* ids = g.connectivity.data() + g.offsets[c];
      bool rep = false;
      for (int i = 0; i < T.n && !rep; ++i)
        for (int j = 0; j < i; ++j) rep |= ids[i] == ids[j];
      if (rep) {
        X.cflags[c] = kDegenerate;
        continue;
      }
      const std::uint8_t geo = classify_geometry(T.facets, ids, T.n, g.points);
      X.cflags[c] = geo;
      if ((geo & 0x7f) == kOk) X.ctype[c] = static_cast<std::int16_t>(ti);
    }
  }, 256);
  st.classify_s += seconds_since(t0);

  // ---- polyhedron types, in order of their first cell (deterministic)
  if (any_poly) {
    t0 = Clock::now();
    struct PType {
      int type = -1;
      std::vector<int> map;  // canonical label -> reference vertex
    };
    std::map<std::vector<int>, PType> ptypes;
    const auto& cat = catalogue_codes();
    for (std::size_t c = 0; c < C; ++c) {
      if (g.cell_types[c] != cells::kVtkPolyhedron || X.cflags[c] != kOk) continue;
      auto it = ptypes.find(poly_code[c]);
      if (it == ptypes.end()) {
        PType pt;
        const int n = poly_code[c][0];
        pt.map.resize(static_cast<std::size_t>(n));
        CellSignature sig;
        sig.num_vertices = n;
        auto ct = cat.find(poly_code[c]);
        if (ct != cat.end()) {
          sig.name = ct->second.name;
          pt.map = ct->second.order;
        } else {
          for (int i = 0; i < n; ++i) pt.map[static_cast<std::size_t>(i)] = i;
          sig.code = poly_code[c];
          u64 h = 1469598103934665603ull;
          for (int v : sig.code) h = (h ^ static_cast<u64>(static_cast<std::uint32_t>(v))) * 1099511628211ull;
          char buf[17];
          static const char* hx = "0123456789abcdef";
          for (int i = 0; i < 16; ++i) buf[i] = hx[(h >> (60 - 4 * i)) & 15u];
          buf[16] = 0;
          sig.name = std::string("polyhedron-") + buf;
          // faces over canonical labels and the sample coordinates, from this (first) cell
          const auto& ord = poly_order[c];
          std::vector<int> label_of(static_cast<std::size_t>(n));
          for (int l = 0; l < n; ++l) label_of[static_cast<std::size_t>(ord[static_cast<std::size_t>(l)])] = l;
          const PolyParse pp = parse_polyhedron(g, c);
          for (const auto& F : pp.faces) {
            std::vector<int> lf;
            for (int v : F) lf.push_back(label_of[static_cast<std::size_t>(v)]);
            sig.faces.push_back(std::move(lf));
          }
          for (int l = 0; l < n; ++l)
            sig.sample_points.push_back(
                g.points[static_cast<std::size_t>(g.connectivity[static_cast<std::size_t>(g.offsets[c]) + static_cast<std::size_t>(ord[static_cast<std::size_t>(l)])])]);
        }
        pt.type = get_type(sig);
        const auto& T = X.types[static_cast<std::size_t>(pt.type)];
        if (sig.is_polyhedron_type() && !same_faces_up_to_orientation(T.table->cell.facets, sig.faces))
          throw std::invalid_argument("isosurface table for " + sig.name +
                                      ": its cell's facets do not match the polyhedron's faces");
        if (!sig.is_polyhedron_type()) {
          // the compiled-in cell must be the combinatorial type we matched
          int nn = T.n;
          std::vector<int> tmp;
          if (polyhedron_canonical_code(T.table->cell.facets, nn, &tmp) != poly_code[c])
            throw std::invalid_argument("isosurface table for '" + sig.name + "' does not match its catalogue cell");
        }
        it = ptypes.emplace(poly_code[c], std::move(pt)).first;
        ++st.polyhedron_types;
      }
      X.ctype[c] = static_cast<std::int16_t>(it->second.type);
    }
    std::vector<const PType*> ptype_of(C, nullptr);
    for (std::size_t c = 0; c < C; ++c)
      if (X.ctype[c] >= 0 && g.cell_types[c] == cells::kVtkPolyhedron) ptype_of[c] = &ptypes.find(poly_code[c])->second;
    par(static_cast<i64>(C), [&](i64 b, i64 e) {
      for (i64 ci = b; ci < e; ++ci) {
        const auto c = static_cast<std::size_t>(ci);
        if (!ptype_of[c]) continue;
        const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
        const i64* ids = g.connectivity.data() + g.offsets[c];
        i64* r = X.poly_ref.data() + g.offsets[c];
        for (int l = 0; l < T.n; ++l)
          r[ptype_of[c]->map[static_cast<std::size_t>(l)]] = ids[poly_order[c][static_cast<std::size_t>(l)]];
        const double vol = signed_volume(T.facets, r, T.n, g.points);
        if (vol < 0) X.cflags[c] |= kMirrored;
        else if (!(vol > 0)) {
          X.cflags[c] = kDegenerate;
          X.ctype[c] = -1;
        }
      }
    }, 256);
    st.classify_s += seconds_since(t0);
  }
  for (std::size_t c = 0; c < C; ++c) {
    switch (X.cflags[c] & 0x7f) {
      case kLowerDim: ++st.skipped_lower_dimensional; break;
      case kDegenerate: ++st.skipped_degenerate; break;
      case kInverted: ++st.skipped_inverted; break;
      case kNonconvex: ++st.skipped_nonconvex; break;
      case kUnsupported: ++st.skipped_unsupported; break;
      default: break;
    }
    if (X.ctype[c] >= 0) {
      ++st.cells_meshed;
      ++st.cells_by_type[g.cell_types[c]];
      if (X.cflags[c] & kMirrored) ++st.mirrored_cells;
    }
  }
  report(0.15);

  // ---- unique edges: bucket the cells' edges by their lower endpoint (counting sort), then sort
  // and unique each small bucket; the result is sorted by (lo, hi) like a global sort, cheaper.
  t0 = Clock::now();
  {
    std::vector<std::uint32_t> cnt(P + 1, 0);
    for (std::size_t c = 0; c < C; ++c) {
      if (X.ctype[c] < 0) continue;
      const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
      const i64* ids = X.ref(c);
      for (const auto& ed : T.edges) ++cnt[static_cast<std::size_t>(std::min(ids[ed[0]], ids[ed[1]])) + 1];
    }
    std::vector<u64> boff(P + 1, 0);
    for (std::size_t p = 0; p < P; ++p) boff[p + 1] = boff[p] + cnt[p + 1];
    std::vector<std::uint32_t> hi_of(boff[P]);
    {
      std::vector<u64> cur(boff.begin(), boff.end() - 1);
      for (std::size_t c = 0; c < C; ++c) {
        if (X.ctype[c] < 0) continue;
        const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
        const i64* ids = X.ref(c);
        for (const auto& ed : T.edges) {
          const i64 a = ids[ed[0]], b = ids[ed[1]];
          hi_of[cur[static_cast<std::size_t>(std::min(a, b))]++] = static_cast<std::uint32_t>(std::max(a, b));
        }
      }
    }
    std::vector<std::uint32_t> ucount(P + 1, 0);
    par(static_cast<i64>(P), [&](i64 b, i64 e) {
      for (i64 p = b; p < e; ++p) {
        auto* first = hi_of.data() + boff[static_cast<std::size_t>(p)];
        auto* last = hi_of.data() + boff[static_cast<std::size_t>(p) + 1];
        std::sort(first, last);
        ucount[static_cast<std::size_t>(p) + 1] = static_cast<std::uint32_t>(std::unique(first, last) - first);
      }
    });
    X.erow.assign(P + 1, 0);
    for (std::size_t p = 0; p < P; ++p) X.erow[p + 1] = X.erow[p] + ucount[p + 1];
    X.edges.resize(static_cast<std::size_t>(X.erow[P]));
    par(static_cast<i64>(P), [&](i64 b, i64 e) {
      for (i64 p = b; p < e; ++p) {
        const auto* src = hi_of.data() + boff[static_cast<std::size_t>(p)];
        u64* dst = X.edges.data() + X.erow[static_cast<std::size_t>(p)];
        for (std::uint32_t k = 0; k < ucount[static_cast<std::size_t>(p) + 1]; ++k)
          dst[k] = (static_cast<u64>(p) << 32) | src[k];
      }
    });
  }
  st.edges = X.edges.size();
  st.edges_s += seconds_since(t0);
  report(0.3);

  // ---- labels and SnapMC
  t0 = Clock::now();
  const double iso = opt.isovalue;
  X.lab0.resize(P);
  par(static_cast<i64>(P), [&](i64 b, i64 e) {
    for (i64 p = b; p < e; ++p) {
      const double v = X.f[p];
      X.lab0[static_cast<std::size_t>(p)] = !std::isfinite(v) ? kInvalidCode : (v < iso ? kNegCode : (v > iso ? kPosCode : kZeroCode));
    }
  });
  X.lab = X.lab0;
  const auto elo = [&](std::size_t e) { return static_cast<std::size_t>(X.edges[e] >> 32); };
  const auto ehi = [&](std::size_t e) { return static_cast<std::size_t>(X.edges[e] & 0xffffffffu); };
  const auto cross_t = [&](std::size_t e) { return (iso - X.f[elo(e)]) / (X.f[ehi(e)] - X.f[elo(e)]); };
  if (opt.snap > 0) {
    X.win.assign(P, -1);
    std::vector<i64> ioff(P + 1, 0);
    for (std::size_t e = 0; e < X.edges.size(); ++e) ++ioff[elo(e) + 1], ++ioff[ehi(e) + 1];
    for (std::size_t p = 0; p < P; ++p) ioff[p + 1] += ioff[p];
    std::vector<i64> inc(static_cast<std::size_t>(ioff[P]));
    {
      std::vector<i64> cur(ioff.begin(), ioff.end() - 1);
      for (std::size_t e = 0; e < X.edges.size(); ++e) {
        inc[static_cast<std::size_t>(cur[elo(e)]++)] = static_cast<i64>(e);
        inc[static_cast<std::size_t>(cur[ehi(e)]++)] = static_cast<i64>(e);
      }
    }
    const double gamma = opt.snap;
    std::atomic<u64> snapped{0};
    par(static_cast<i64>(P), [&](i64 b, i64 e) {
      u64 local = 0;
      for (i64 pi = b; pi < e; ++pi) {
        const auto u = static_cast<std::size_t>(pi);
        const auto lu = X.lab0[u];
        if (lu != kNegCode && lu != kPosCode) continue;
        bool snap = false;
        double bd = std::numeric_limits<double>::infinity();
        std::size_t bw = 0;
        i64 be = -1;
        for (i64 k = ioff[u]; k < ioff[u + 1]; ++k) {
          const auto ed = static_cast<std::size_t>(inc[static_cast<std::size_t>(k)]);
          const std::size_t lo = elo(ed), hi = ehi(ed), w = lo == u ? hi : lo;
          if (!bipolar(lu, X.lab0[w])) continue;
          const double t = cross_t(ed);
          const double L = norm(sub(g.points[hi], g.points[lo]));
          const double d = (lo == u ? t : 1.0 - t) * L;
          // Only crossings that qualify compete: on meshes with edges of different lengths a
          // nearer crossing on a short edge may not qualify, and letting it win could send both
          // endpoints of that edge to the same point (a zero-length triangle edge).
          if (!(d < gamma * L)) continue;
          snap = true;
          if (d < bd || (d == bd && w < bw)) {
            bd = d;
            bw = w;
            be = static_cast<i64>(ed);
          }
        }
        if (snap) {
          X.lab[u] = kZeroCode;
          X.win[u] = be;
          ++local;
        }
      }
      snapped += local;
    });
    st.snapped_vertices = snapped.load();
  }
  st.snap_s += seconds_since(t0);
  report(0.5);

  // ---- candidate faces (no '+', at least three '=' corners) and their neighbours
  t0 = Clock::now();
  {
    struct FaceRec {
      u64 k0, k1, owner;
      bool operator<(const FaceRec& o) const {
        return k0 != o.k0 ? k0 < o.k0 : (k1 != o.k1 ? k1 < o.k1 : owner < o.owner);
      }
      [[nodiscard]] bool same(const FaceRec& o) const { return k0 == o.k0 && k1 == o.k1; }
    };
    const auto candidate = [&](const TypeInfo& T, const i64* ids, std::size_t f) {
      int eq = 0;
      for (int v : T.facets[f]) {
        const auto l = X.lab[static_cast<std::size_t>(ids[v])];
        if (l == kPosCode || l == kInvalidCode) return false;
        eq += l == kZeroCode;
      }
      return eq >= 3;
    };
    std::vector<u64> fcount(C + 1, 0);
    par(static_cast<i64>(C), [&](i64 b, i64 e) {
      for (i64 ci = b; ci < e; ++ci) {
        const auto c = static_cast<std::size_t>(ci);
        if (X.ctype[c] < 0) continue;
        const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
        const i64* ids = X.ref(c);
        u64 n = 0;
        for (std::size_t f = 0; f < T.facets.size(); ++f) n += candidate(T, ids, f);
        fcount[c + 1] = n;
      }
    });
    for (std::size_t c = 0; c < C; ++c) fcount[c + 1] += fcount[c];
    std::vector<FaceRec> frec(fcount[C]);
    par(static_cast<i64>(C), [&](i64 b, i64 e) {
      for (i64 ci = b; ci < e; ++ci) {
        const auto c = static_cast<std::size_t>(ci);
        if (fcount[c + 1] == fcount[c]) continue;
        const auto& T = X.types[static_cast<std::size_t>(X.ctype[c])];
        const i64* ids = X.ref(c);
        u64 k = fcount[c];
        for (std::size_t f = 0; f < T.facets.size(); ++f) {
          if (!candidate(T, ids, f)) continue;
          u64 sv[64];
          const auto& F = T.facets[f];
          for (std::size_t i = 0; i < F.size(); ++i) sv[i] = static_cast<u64>(ids[F[i]]);
          std::sort(sv, sv + F.size());
          u64 last = 0xffffffffu;
          if (F.size() == 4) last = sv[3];
          if (F.size() > 4) {  // a hash of the rest: faces of >= 5 corners sharing 3 ids are not expected
            u64 h = 1469598103934665603ull ^ F.size();
            for (std::size_t i = 3; i < F.size(); ++i) h = (h ^ sv[i]) * 1099511628211ull;
            last = (h ^ (h >> 32)) & 0xfffffffeu;
          }
          frec[k++] = {(sv[0] << 32) | sv[1], (sv[2] << 32) | last, (static_cast<u64>(c) << 6) | f};
        }
      }
    });
    tbb::parallel_sort(frec.begin(), frec.end());
    X.facet_nbr.clear();
    X.facet_nbr.reserve(frec.size());
    for (std::size_t i = 0; i < frec.size();) {
      std::size_t j = i + 1;
      while (j < frec.size() && frec[j].same(frec[i])) ++j;
      if (j - i == 1) {
        ++st.boundary_faces;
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
  st.faces_s += seconds_since(t0);

  // ---- extraction: count, prefix sums, write
  t0 = Clock::now();
  std::vector<u64> toff(C + 1, 0);
  std::atomic<u64> a_nonfinite{0}, a_dup{0}, a_bnd{0};
  par(static_cast<i64>(C), [&](i64 b, i64 e) {
    Counts cnt;
    for (i64 c = b; c < e; ++c) toff[static_cast<std::size_t>(c) + 1] = static_cast<u64>(emit_cell(X, static_cast<std::size_t>(c), nullptr, cnt));
    a_nonfinite += cnt.nonfinite;
    a_dup += cnt.dup;
    a_bnd += cnt.bnd;
  }, 512);
  for (std::size_t c = 0; c < C; ++c) toff[c + 1] += toff[c];
  st.skipped_nonfinite = a_nonfinite.load();
  st.duplicate_pairs = a_dup.load();
  st.boundary_triangles = a_bnd.load();
  std::vector<std::array<u64, 3>> tk(toff[C]);
  par(static_cast<i64>(C), [&](i64 b, i64 e) {
    Counts cnt;
    for (i64 c = b; c < e; ++c) (void)emit_cell(X, static_cast<std::size_t>(c), tk.data() + toff[static_cast<std::size_t>(c)], cnt);
  }, 512);
  std::vector<std::uint8_t> used_p(P, 0), used_e(X.edges.size(), 0);
  par(static_cast<i64>(tk.size()), [&](i64 b, i64 e) {
    for (i64 t = b; t < e; ++t)
      for (u64 key : tk[static_cast<std::size_t>(t)]) {
        auto& flag = (key & 1u) ? used_e[key >> 1] : used_p[key >> 1];
        std::atomic_ref<std::uint8_t>(flag).store(1, std::memory_order_relaxed);
      }
  });
  std::vector<std::uint32_t> vid_p(P, 0), vid_e(X.edges.size(), 0);
  u64 nv = 0;
  for (std::size_t p = 0; p < P; ++p)
    if (used_p[p]) vid_p[p] = static_cast<std::uint32_t>(nv++);
  for (std::size_t e = 0; e < X.edges.size(); ++e)
    if (used_e[e]) {
      if (nv >= 0xffffffffu) throw std::invalid_argument("unstructured mesh: more than 2^32-1 isosurface vertices");
      vid_e[e] = static_cast<std::uint32_t>(nv++);
    }
  SurfaceMesh out;
  out.triangles.resize(tk.size());
  par(static_cast<i64>(tk.size()), [&](i64 b, i64 e) {
    for (i64 t = b; t < e; ++t)
      for (int i = 0; i < 3; ++i) {
        const u64 key = tk[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)];
        out.triangles[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)] = (key & 1u) ? vid_e[key >> 1] : vid_p[key >> 1];
      }
  });
  std::vector<std::array<u64, 3>>().swap(tk);
  st.extract_s += seconds_since(t0);
  report(0.85);

  // ---- positions
  t0 = Clock::now();
  out.points.resize(nv);
  const auto crossing = [&](std::size_t e) {
    const double t = cross_t(e);
    const P3& a = g.points[elo(e)];
    const P3& b = g.points[ehi(e)];
    return P3{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
  };
  par(static_cast<i64>(P), [&](i64 b, i64 e) {
    for (i64 pi = b; pi < e; ++pi) {
      const auto p = static_cast<std::size_t>(pi);
      if (!used_p[p]) continue;
      out.points[vid_p[p]] = (X.lab0[p] == kZeroCode || X.win.empty() || X.win[p] < 0) ? g.points[p]
                                                                                  : crossing(static_cast<std::size_t>(X.win[p]));
    }
  });
  par(static_cast<i64>(X.edges.size()), [&](i64 b, i64 e) {
    for (i64 ei = b; ei < e; ++ei)
      if (used_e[static_cast<std::size_t>(ei)]) out.points[vid_e[static_cast<std::size_t>(ei)]] = crossing(static_cast<std::size_t>(ei));
  });
  if (opt.vertex_sources) {
    auto& src = *opt.vertex_sources;
    src.assign(nv, {0, 0});
    for (std::size_t p = 0; p < P; ++p)
      if (used_p[p]) src[vid_p[p]] = {static_cast<i64>(p), static_cast<i64>(p)};
    for (std::size_t e = 0; e < X.edges.size(); ++e)
      if (used_e[e]) src[vid_e[e]] = {static_cast<i64>(elo(e)), static_cast<i64>(ehi(e))};
  }
  st.position_s += seconds_since(t0);
  st.triangles = out.triangles.size();
  st.vertices = out.points.size();
  st.mesh_s = seconds_since(t_all);
  report(1.0);
  return out;
}

}  // namespace

SurfaceMesh mesh_unstructured(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options,
                              UnstructuredMeshStats* stats) {
  if (!std::isfinite(options.isovalue))
    throw std::invalid_argument("mesh_unstructured: the isovalue must be finite, got " + std::to_string(options.isovalue));
  if (!(options.snap >= 0.0 && options.snap <= 0.5))
    throw std::invalid_argument("mesh_unstructured: snap parameter must be in [0, 0.5], got " + std::to_string(options.snap));
  if (grid.cell_types.size() + 1 != grid.offsets.size())
    throw std::invalid_argument("mesh_unstructured: offsets must have num_cells()+1 entries");
  static const BuiltinTableProvider builtin;
  UnstructuredMeshOptions opt = options;
  if (!opt.tables) opt.tables = &builtin;
  UnstructuredMeshStats st;
  SurfaceMesh out;
  if (opt.threads > 0) {
    tbb::task_arena arena(opt.threads);
    arena.execute([&] { out = run(grid, opt, st); });
  } else {
    out = run(grid, opt, st);
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace snapmc::mesher
