// Step 1 of the unstructured mesher (unstructured_mesher.hpp): cell types and their tables, the
// geometric checks that skip degenerate, inverted and non-convex cells or flag mirrored ones,
// and the combinatorial types of polyhedra.
#include "unstructured/context.hpp"

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/table_provider.hpp>

#include <stdexcept>

namespace snapmc::mesher::unstructured {
namespace {

// ---- cell types

/// Per table entry, the facet all its triangles lie in (only '=' corners used) and whether they
/// follow the facet's cycle.
void find_flat_entries(TypeInfo& T, const tablegen::IsoTable& table, const std::string& what) {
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
        if (id >= T.slot.size())
          throw std::invalid_argument("isosurface table for " + what + ": entry " + std::to_string(e) +
                                      " uses iso-vertex " + std::to_string(id) + " out of range");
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
  T.pow3.resize(T.n);
  std::uint32_t p = 1;
  for (int i = 0; i < T.n; ++i, p *= 3) T.pow3[i] = p;
  for (const auto& iv : table.iso_vertices) {
    if (iv.kind == tablegen::IsoVertex::Kind::Vertex) {
      if (iv.index < 0 || iv.index >= T.n) fail("iso-vertex on a cell vertex out of range");
      T.slot.push_back(iv.index);
    } else {
      if (iv.index < 0 || iv.index >= table.cell.num_edges()) fail("iso-vertex on a cell edge out of range");
      T.slot.push_back(T.n + iv.index);
    }
  }
  find_flat_entries(T, table, what);
}

/// The index into X.types of the signature's type, asking the provider the first time.
int get_type(Ctx& X, const CellSignature& sig) {
  auto it = X.type_index.find(sig.name);
  if (it != X.type_index.end()) return it->second;
  const auto& table = X.opt.tables->table_for(sig);
  TypeInfo T;
  T.name = sig.name;
  build_type(T, table, "cell type '" + sig.name + "'");
  if (T.n != sig.num_vertices)
    throw std::invalid_argument("isosurface table for cell type '" + sig.name + "' has " + std::to_string(T.n) +
                                " vertices, expected " + std::to_string(sig.num_vertices));
  const int idx = static_cast<int>(X.types.size());
  X.types.push_back(std::move(T));
  X.type_index.emplace(sig.name, idx);
  return idx;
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

// ---- geometry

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

/// Volume of the cell given by its facets over global ids `ids` (local indices in facets):
/// positive when the facets face outward.
double signed_volume(const std::vector<std::vector<int>>& facets, const i64* ids, int n, const std::vector<P3>& pts) {
  P3 o{0, 0, 0};
  for (int v = 0; v < n; ++v)
    for (int d = 0; d < 3; ++d) o[d] += pts[ids[v]][d] / n;
  double vol = 0;
  for (const auto& F : facets)
    for (std::size_t i = 1; i + 1 < F.size(); ++i)
      vol += det3(sub(pts[ids[F[0]]], o), sub(pts[ids[F[i]]], o), sub(pts[ids[F[i + 1]]], o));
  return vol / 6.0;
}

/// Corner tests of a cell given by its facets over global ids `ids` (local indices in facets).
/// Returns kOk (negative = proper orientation: facets outward), kOk|kMirrored (all positive),
/// or a skip reason.
std::uint8_t classify_geometry(const std::vector<std::vector<int>>& facets, const i64* ids, int n,
                               const std::vector<P3>& pts) {
  if (n == 4 && facets.size() == 4) {
    // a tetrahedron: every corner test is the one volume sign. orient(v0..v3) > 0 for the
    // reference tetrahedron, whose corner tests (outward facets against the opposite vertex) are
    // negative.
    const int s = orient_sign(pts[ids[0]], pts[ids[1]], pts[ids[2]], pts[ids[3]]);
    if (s == 0) return kDegenerate;
    return s > 0 ? std::uint8_t{kOk} : static_cast<std::uint8_t>(kOk | kMirrored);
  }
  int npos = 0, nneg = 0;
  for (const auto& F : facets) {
    const auto m = F.size();
    std::uint32_t in = 0;
    for (int v : F) in |= 1u << v;
    for (std::size_t i = 0; i < m; ++i) {
      const P3& a = pts[ids[F[(i + m - 1) % m]]];
      const P3& b = pts[ids[F[i]]];
      const P3& c = pts[ids[F[(i + 1) % m]]];
      for (int d = 0; d < n; ++d) {
        if (in >> d & 1u) continue;
        const int s = orient_sign(a, b, c, pts[ids[d]]);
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

// ---- polyhedra

/// A polyhedron cell parsed: local faces (consistently oriented), or a skip reason.
struct PolyParse {
  std::uint8_t skip = kOk;
  std::vector<std::vector<int>> faces;
};

/// Reads cell c's face stream into local faces (indices into the cell's points). Throws on a
/// malformed stream; skips (degenerate) a face count outside [4, 64] or a face point that is not
/// one of the cell's.
void read_faces(const UnstructuredGrid& g, i64 c, int n, PolyParse& r) {
  const i64* ids = g.connectivity.data() + g.offsets[c];
  const auto where = [&](const std::string& m) {
    return std::invalid_argument("unstructured mesh: polyhedron cell " + std::to_string(c) + ": " + m);
  };
  if (g.face_offsets.size() != g.num_cells() || g.face_offsets[c] < 0) throw where("no face stream (face_offsets)");
  std::size_t p = g.face_offsets[c];
  const auto next = [&]() {
    if (p >= g.faces.size()) throw where("face stream runs past the end of `faces`");
    return g.faces[p++];
  };
  const i64 nf = next();
  if (nf < 4 || nf > kMaxFacets) {
    r.skip = kDegenerate;
    if (nf < 0 || nf > 1000000) throw where("bad face count " + std::to_string(nf));
    for (i64 f = 0; f < nf; ++f) {
      const i64 m = next();
      if (m < 0) throw where("negative face size");
      for (i64 k = 0; k < m; ++k) (void)next();
    }
    return;
  }
  r.faces.resize(nf);
  for (i64 f = 0; f < nf; ++f) {
    const i64 m = next();
    if (m < 0) throw where("negative face size");
    for (i64 k = 0; k < m; ++k) {
      const i64 id = next();
      int loc = -1;
      for (int i = 0; i < n; ++i)
        if (ids[i] == id) loc = i;
      if (loc < 0) r.skip = kDegenerate;  // face point not among the cell's points
      r.faces[f].push_back(loc);
    }
  }
}

/// Orients the faces consistently by propagation across shared edges; false when they do not
/// form a closed, connected, orientable surface with every edge in exactly two faces.
bool orient_faces(std::vector<std::vector<int>>& faces, int n) {
  std::vector<std::array<int, 4>> emap(n * n, {-1, 0, -1, 0});  // (face, dir) twice per undirected edge
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const auto& F = faces[f];
    if (F.size() < 3) return false;
    for (std::size_t i = 0; i < F.size(); ++i) {
      int u = F[i], v = F[(i + 1) % F.size()];
      if (u == v) return false;
      const int dir = u < v ? 1 : -1;
      if (u > v) std::swap(u, v);
      auto& slot = emap[u * n + v];
      if (slot[0] < 0) slot[0] = static_cast<int>(f), slot[1] = dir;
      else if (slot[2] < 0) slot[2] = static_cast<int>(f), slot[3] = dir;
      else return false;
    }
  }
  std::vector<int> flip(faces.size(), -1);
  std::vector<int> stack{0};
  flip[0] = 0;
  while (!stack.empty()) {
    const int f = stack.back();
    stack.pop_back();
    const auto& F = faces[f];
    for (std::size_t i = 0; i < F.size(); ++i) {
      int u = F[i], v = F[(i + 1) % F.size()];
      if (u > v) std::swap(u, v);
      const auto& s = emap[u * n + v];
      if (s[2] < 0) return false;
      const int other = s[0] == f ? s[2] : s[0];
      const int df = s[0] == f ? s[1] : s[3], dg = s[0] == f ? s[3] : s[1];
      // same stored direction -> opposite flips; opposite -> same flips
      const int want = df == dg ? 1 - flip[f] : flip[f];
      if (flip[other] < 0) {
        flip[other] = want;
        stack.push_back(other);
      } else if (flip[other] != want) {
        return false;
      }
    }
  }
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (flip[f] < 0) return false;
    if (flip[f]) std::reverse(faces[f].begin(), faces[f].end());
  }
  return true;
}

PolyParse parse_polyhedron(const UnstructuredGrid& g, i64 c) {
  PolyParse r;
  const int n = static_cast<int>(g.offsets[c + 1] - g.offsets[c]);
  if (n > kMaxVertices) {
    r.skip = kUnsupported;
    return r;
  }
  const i64* ids = g.connectivity.data() + g.offsets[c];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j)
      if (ids[i] == ids[j]) {
        r.skip = kDegenerate;
        return r;
      }
  read_faces(g, c, n, r);
  if (r.skip == kOk && !orient_faces(r.faces, n)) r.skip = kDegenerate;
  return r;
}

/// Per cell (polyhedra only): the canonical code of its combinatorial type and its canonical
/// vertex order.
struct PolyScratch {
  std::vector<std::vector<int>> code, order;
};

/// A non-catalogue polyhedron type's signature, from its first cell c: faces over canonical
/// labels and that cell's coordinates.
CellSignature polyhedron_signature(const UnstructuredGrid& g, i64 c, const std::vector<int>& code,
                                   const std::vector<int>& ord) {
  const int n = code[0];
  CellSignature sig;
  sig.num_vertices = n;
  sig.code = code;
  u64 h = 1469598103934665603ull;
  for (int v : sig.code) h = (h ^ static_cast<u64>(static_cast<std::uint32_t>(v))) * 1099511628211ull;
  char buf[17];
  static const char* hx = "0123456789abcdef";
  for (int i = 0; i < 16; ++i) buf[i] = hx[(h >> (60 - 4 * i)) & 15u];
  buf[16] = 0;
  sig.name = std::string("polyhedron-") + buf;
  std::vector<int> label_of(n);
  for (int l = 0; l < n; ++l) label_of[ord[l]] = l;
  const PolyParse pp = parse_polyhedron(g, c);
  for (const auto& F : pp.faces) {
    std::vector<int> lf;
    for (int v : F) lf.push_back(label_of[v]);
    sig.faces.push_back(std::move(lf));
  }
  for (int l = 0; l < n; ++l) sig.sample_points.push_back(g.points[g.connectivity[g.offsets[c] + ord[l]]]);
  return sig;
}

/// A polyhedron type: its index into X.types and where each canonical label goes in the type's
/// reference order.
struct PType {
  int type = -1;
  std::vector<int> map;  // canonical label -> reference vertex
};

/// The type of the polyhedra with code ps.code[c], first met at cell c: a catalogue cell if the
/// code is one, else a generated polyhedron type. Checks the provider's table fits.
PType make_polyhedron_type(Ctx& X, i64 c, const PolyScratch& ps) {
  const auto& code = ps.code[c];
  const auto& cat = catalogue_codes();
  PType pt;
  CellSignature sig;
  if (const auto ct = cat.find(code); ct != cat.end()) {
    sig.name = ct->second.name;
    sig.num_vertices = code[0];
    pt.map = ct->second.order;
  } else {
    sig = polyhedron_signature(X.g, c, code, ps.order[c]);
    pt.map.resize(code[0]);
    for (int i = 0; i < code[0]; ++i) pt.map[i] = i;
  }
  pt.type = get_type(X, sig);
  const auto& T = X.types[pt.type];
  if (sig.is_polyhedron_type() && !same_faces_up_to_orientation(T.table->cell.facets, sig.faces))
    throw std::invalid_argument("isosurface table for " + sig.name +
                                ": its cell's facets do not match the polyhedron's faces");
  if (!sig.is_polyhedron_type()) {
    // the compiled-in cell must be the combinatorial type we matched
    int nn = T.n;
    std::vector<int> tmp;
    if (polyhedron_canonical_code(T.table->cell.facets, nn, &tmp) != code)
      throw std::invalid_argument("isosurface table for '" + sig.name + "' does not match its catalogue cell");
  }
  return pt;
}

/// Polyhedron types in order of their first cell (deterministic), then each polyhedron's ids in
/// its type's reference order (X.poly_ref) and its orientation from the signed volume.
void type_polyhedra(Ctx& X, const PolyScratch& ps) {
  const auto& g = X.g;
  const i64 C = X.num_cells();
  std::map<std::vector<int>, PType> ptypes;
  for (i64 c = 0; c < C; ++c) {
    if (g.cell_types[c] != cells::kVtkPolyhedron || X.cflags[c] != kOk) continue;
    auto it = ptypes.find(ps.code[c]);
    if (it == ptypes.end()) {
      it = ptypes.emplace(ps.code[c], make_polyhedron_type(X, c, ps)).first;
    }
    X.ctype[c] = static_cast<std::int16_t>(it->second.type);
  }
  std::vector<const PType*> ptype_of(C, nullptr);
  for (i64 c = 0; c < C; ++c)
    if (X.ctype[c] >= 0 && g.cell_types[c] == cells::kVtkPolyhedron) ptype_of[c] = &ptypes.find(ps.code[c])->second;
  par(C, [&](i64 b, i64 e) {
    for (i64 c = b; c < e; ++c) {
      if (!ptype_of[c]) continue;
      const auto& T = X.type_of(c);
      const i64* ids = g.connectivity.data() + g.offsets[c];
      i64* r = X.poly_ref.data() + g.offsets[c];
      for (int l = 0; l < T.n; ++l) r[ptype_of[c]->map[l]] = ids[ps.order[c][l]];
      const double vol = signed_volume(T.facets, r, T.n, g.points);
      if (vol < 0) X.cflags[c] |= kMirrored;
      else if (!(vol > 0)) {
        X.cflags[c] = kDegenerate;
        X.ctype[c] = -1;
      }
    }
  }, 256);
}

// ---- per cell

void classify_polyhedron(Ctx& X, i64 c, PolyScratch& ps) {
  const auto& g = X.g;
  PolyParse pp = parse_polyhedron(g, c);
  if (pp.skip != kOk) {
    X.cflags[c] = pp.skip;
    return;
  }
  const int n = static_cast<int>(g.offsets[c + 1] - g.offsets[c]);
  const i64* ids = g.connectivity.data() + g.offsets[c];
  const std::uint8_t geo = classify_geometry(pp.faces, ids, n, g.points);
  if ((geo & kSkipMask) != kOk) {
    X.cflags[c] = geo;
    return;
  }
  ps.code[c] = polyhedron_canonical_code(pp.faces, n, &ps.order[c]);
  if (ps.code[c].empty()) X.cflags[c] = kDegenerate;
}

void classify_fixed(Ctx& X, i64 c) {
  const auto& g = X.g;
  const int ti = X.fixed_type[g.cell_types[c]];
  if (ti < 0) {
    X.cflags[c] = kUnsupported;
    return;
  }
  const auto& T = X.types[ti];
  if (g.offsets[c + 1] - g.offsets[c] != T.n) {
    X.cflags[c] = kUnsupported;
    return;
  }
  const i64* ids = g.connectivity.data() + g.offsets[c];
  bool rep = false;
  for (int i = 0; i < T.n && !rep; ++i)
    for (int j = 0; j < i; ++j) rep |= ids[i] == ids[j];
  if (rep) {
    X.cflags[c] = kDegenerate;
    return;
  }
  const std::uint8_t geo = classify_geometry(T.facets, ids, T.n, g.points);
  X.cflags[c] = geo;
  if ((geo & kSkipMask) == kOk) X.ctype[c] = static_cast<std::int16_t>(ti);
}

/// The emitted cells by type and by skip reason.
void count_cells(const Ctx& X, UnstructuredMeshStats& st) {
  for (std::size_t c = 0; c < X.emitted_cells(); ++c) {
    switch (X.cflags[c] & kSkipMask) {
      case kLowerDim: ++st.skipped_lower_dimensional; break;
      case kDegenerate: ++st.skipped_degenerate; break;
      case kInverted: ++st.skipped_inverted; break;
      case kNonconvex: ++st.skipped_nonconvex; break;
      case kUnsupported: ++st.skipped_unsupported; break;
      default: break;
    }
    if (X.ctype[c] >= 0) {
      ++st.cells_meshed;
      ++st.cells_by_type[X.g.cell_types[c]];
      if (X.cflags[c] & kMirrored) ++st.mirrored_cells;
    }
  }
}

}  // namespace

void load_fixed_tables(Ctx& X) {
  X.fixed_type.fill(-1);
  std::array<bool, 256> present{};
  for (auto t : X.g.cell_types) present[t] = true;
  for (int t = 0; t < 256; ++t)
    if (present[t] && catalogue_vertices(static_cast<std::uint8_t>(t)) > 0) {
      CellSignature sig;
      sig.name = catalogue_name(static_cast<std::uint8_t>(t));
      sig.num_vertices = catalogue_vertices(static_cast<std::uint8_t>(t));
      X.fixed_type[t] = get_type(X, sig);
    }
}

void classify_cells(Ctx& X, UnstructuredMeshStats& st) {
  const auto& g = X.g;
  const std::size_t C = X.num_cells();
  X.ctype.assign(C, -1);
  X.cflags.assign(C, kOk);
  const bool any_poly = std::find(g.cell_types.begin(), g.cell_types.end(), cells::kVtkPolyhedron) != g.cell_types.end();
  PolyScratch ps;
  if (any_poly) {
    ps.code.resize(C);
    ps.order.resize(C);
    X.poly_ref.assign(g.connectivity.size(), 0);
  }
  par(C, [&](i64 b, i64 e) {
    for (i64 c = b; c < e; ++c) {
      const std::uint8_t t = g.cell_types[c];
      if (lower_dimensional(t)) X.cflags[c] = kLowerDim;
      else if (t == cells::kVtkPolyhedron) classify_polyhedron(X, c, ps);
      else classify_fixed(X, c);
    }
  }, 256);
  if (any_poly) type_polyhedra(X, ps);
  count_cells(X, st);
}

}  // namespace snapmc::mesher::unstructured
