// Exhaustive search for the extremal SnapMC triangles (see snap_theory.hpp for the model and the
// feasibility rules R1-R5).
#include "snap_theory.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <numeric>
#include <stdexcept>

namespace snapmc::theory {
namespace {

constexpr int bit(int v, int a) { return (v >> a) & 1; }

Point3 vertex_point(int v) {
  return {static_cast<double>(bit(v, 0)), static_cast<double>(bit(v, 1)), static_cast<double>(bit(v, 2))};
}

/// Direction d = axis*2 + positive. Into the cube from v iff it moves the axis bit from 0 to 1
/// or from 1 to 0.
constexpr int dir_axis(int d) { return d >> 1; }
constexpr bool dir_positive(int d) { return (d & 1) != 0; }
constexpr bool dir_inward(int v, int d) { return dir_positive(d) == (bit(v, dir_axis(d)) == 0); }
constexpr int dir_target(int v, int d) { return v ^ (1 << dir_axis(d)); }  // only when inward

int label_sign(int label) { return label - 1; }  // '-'=0 -> -1, '='=1 -> 0, '+'=2 -> +1

/// The 48 symmetries of the cube: axis permutation and reflection mask.
struct Sym {
  std::array<int, 3> perm;  // new axis i takes old axis perm[i]
  int refl;                 // bit i: new axis i reflected
};

std::vector<Sym> cube_symmetries() {
  std::vector<Sym> out;
  std::array<int, 3> p{0, 1, 2};
  do {
    for (int r = 0; r < 8; ++r) out.push_back({p, r});
  } while (std::next_permutation(p.begin(), p.end()));
  return out;
}

int sym_vertex(const Sym& s, int v) {
  int o = 0;
  for (int i = 0; i < 3; ++i) o |= (bit(v, s.perm[i]) ^ bit(s.refl, i)) << i;
  return o;
}

int sym_dir(const Sym& s, int d) {
  int ni = 0;
  for (int i = 0; i < 3; ++i)
    if (s.perm[i] == dir_axis(d)) ni = i;
  const bool pos = dir_positive(d) != (bit(s.refl, ni) != 0);
  return ni * 2 + (pos ? 1 : 0);
}

int prim_code(const Prim& p) { return static_cast<int>(p.kind) * 100 + p.v * 10 + p.w; }

Prim sym_prim(const Sym& s, const Prim& p) {
  Prim q = p;
  switch (p.kind) {
    case Prim::Fixed: q.v = sym_vertex(s, p.v); break;
    case Prim::Edge: {
      const int a = sym_vertex(s, p.v), b = sym_vertex(s, p.w);
      q.v = std::min(a, b);
      q.w = std::max(a, b);
      break;
    }
    case Prim::Snap:
      q.v = sym_vertex(s, p.v);
      q.w = sym_dir(s, p.w);
      break;
  }
  return q;
}

std::array<int, 3> canonical_key(const std::array<Prim, 3>& prims, const std::vector<Sym>& syms) {
  std::array<int, 3> best{1 << 30, 0, 0};
  for (const Sym& s : syms) {
    std::array<int, 3> k{prim_code(sym_prim(s, prims[0])), prim_code(sym_prim(s, prims[1])),
                         prim_code(sym_prim(s, prims[2]))};
    std::sort(k.begin(), k.end());
    best = std::min(best, k);
  }
  return best;
}

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
constexpr double kDeg = 180.0 / 3.14159265358979323846;

/// The four metrics of a triangle, cheaply (two atan2, no acos).
std::array<double, 4> metrics(const Point3& p0, const Point3& p1, const Point3& p2) {
  const Point3 e01 = sub(p1, p0), e12 = sub(p2, p1), e20 = sub(p0, p2);
  const double l01 = dot(e01, e01), l12 = dot(e12, e12), l20 = dot(e20, e20);
  const Point3 c = cross(e01, sub(p2, p0));
  const double twice_area = std::sqrt(dot(c, c));
  // dot of the two edge vectors leaving each vertex
  const double d0 = -dot(e01, e20), d1 = -dot(e12, e01), d2 = -dot(e20, e12);
  const double dmax = std::max({d0, d1, d2}), dmin = std::min({d0, d1, d2});
  return {std::sqrt(std::min({l01, l12, l20})), 0.5 * twice_area, std::atan2(twice_area, dmax) * kDeg,
          std::atan2(twice_area, dmin) * kDeg};
}

}  // namespace

Point3 prim_point(const Prim& p, double u) {
  Point3 a = vertex_point(p.v);
  switch (p.kind) {
    case Prim::Fixed: break;
    case Prim::Edge: {
      const Point3 b = vertex_point(p.w);
      for (int i = 0; i < 3; ++i) a[i] += u * (b[i] - a[i]);
      break;
    }
    case Prim::Snap: a[static_cast<std::size_t>(dir_axis(p.w))] += dir_positive(p.w) ? u : -u; break;
  }
  return a;
}

std::array<double, 2> prim_range(const Prim& p, double gamma) {
  switch (p.kind) {
    case Prim::Edge: return {gamma, 1.0 - gamma};
    case Prim::Snap: return {0.0, gamma};
    default: return {0.0, 0.0};
  }
}

std::string prim_name(const Prim& p) {
  const char* axes = "xyz";
  switch (p.kind) {
    case Prim::Fixed: return "v" + std::to_string(p.v) + " (original value = isovalue)";
    case Prim::Edge: return "edge v" + std::to_string(p.v) + "-v" + std::to_string(p.w) + " crossing t";
    case Prim::Snap: {
      std::string s = "v" + std::to_string(p.v) + " snapped, moved ";
      s += dir_positive(p.w) ? '+' : '-';
      s += axes[dir_axis(p.w)];
      s += dir_inward(p.v, p.w) ? " (into cube, towards v" + std::to_string(dir_target(p.v, p.w)) + ")"
                                : " (out of the cube)";
      return s;
    }
  }
  return "?";
}

std::string entry_string(std::size_t entry) {
  std::string s;
  for (int j = 0; j < 8; ++j) {
    s += "-=+"[entry % 3];
    entry /= 3;
  }
  return s;
}

const char* metric_name(Metric m) {
  constexpr const char* names[] = {"min edge length", "min area", "min angle", "max angle"};
  return names[static_cast<int>(m)];
}

Figures triangle_figures(const Point3& a, const Point3& b, const Point3& c) {
  const auto m = metrics(a, b, c);
  return {m[0], m[1], m[2], m[3]};
}

namespace {

struct SysKey {
  std::array<int, 3> codes;
  int orig3;  // base-3 packed original signs
  int snapped;
  auto operator<=>(const SysKey&) const = default;
};

int pack_orig(const std::array<int, 8>& o) {
  int r = 0;
  for (int j = 7; j >= 0; --j) r = r * 3 + (o[static_cast<std::size_t>(j)] + 1);
  return r;
}

/// The system in the frame of symmetry `sy`, prims sorted by code.
Config transform(const Sym& sy, const Config& c) {
  Config t = c;
  for (int k = 0; k < 3; ++k) t.prims[static_cast<std::size_t>(k)] = sym_prim(sy, c.prims[static_cast<std::size_t>(k)]);
  std::sort(t.prims.begin(), t.prims.end(), [](const Prim& x, const Prim& y) { return prim_code(x) < prim_code(y); });
  t.snapped = 0;
  std::size_t e = c.entry, ne = 0;
  std::array<int, 8> lab{};
  for (int v = 0; v < 8; ++v) {
    const int nv = sym_vertex(sy, v);
    t.orig[static_cast<std::size_t>(nv)] = c.orig[static_cast<std::size_t>(v)];
    if ((c.snapped >> v) & 1) t.snapped |= 1 << nv;
    lab[static_cast<std::size_t>(nv)] = static_cast<int>(e % 3);
    e /= 3;
  }
  for (int v = 7; v >= 0; --v) ne = ne * 3 + static_cast<std::size_t>(lab[static_cast<std::size_t>(v)]);
  t.entry = ne;
  return t;
}

SysKey sys_key(const Config& c) {
  std::array<int, 3> k{prim_code(c.prims[0]), prim_code(c.prims[1]), prim_code(c.prims[2])};
  std::sort(k.begin(), k.end());
  return {k, pack_orig(c.orig), c.snapped};
}

/// SysKey packed in 48 bits (codes < 512, orig3 < 6561 < 2^13, snapped < 256), same order.
std::uint64_t pack_key(const SysKey& k) {
  return ((((static_cast<std::uint64_t>(k.codes[0]) << 9 | static_cast<std::uint64_t>(k.codes[1])) << 9) |
           static_cast<std::uint64_t>(k.codes[2]))
          << 21) |
         (static_cast<std::uint64_t>(k.orig3) << 8) | static_cast<std::uint64_t>(k.snapped);
}

/// Vertex and direction maps of the 48 symmetries, so that the canonical key of a system is
/// found without building 48 transformed copies.
struct SymTables {
  std::array<std::array<int, 8>, 48> vmap{};
  std::array<std::array<int, 6>, 48> dmap{};
  explicit SymTables(const std::vector<Sym>& syms) {
    for (std::size_t si = 0; si < syms.size(); ++si) {
      for (int v = 0; v < 8; ++v) vmap[si][static_cast<std::size_t>(v)] = sym_vertex(syms[si], v);
      for (int d = 0; d < 6; ++d) dmap[si][static_cast<std::size_t>(d)] = sym_dir(syms[si], d);
    }
  }
  [[nodiscard]] std::uint64_t key(std::size_t si, const Config& c) const {
    const auto& vm = vmap[si];
    std::array<int, 3> k{};
    for (int j = 0; j < 3; ++j) {
      const Prim& p = c.prims[static_cast<std::size_t>(j)];
      int v = vm[static_cast<std::size_t>(p.v)], w = p.w;
      if (p.kind == Prim::Edge) {
        w = vm[static_cast<std::size_t>(p.w)];
        if (w < v) std::swap(v, w);
      } else if (p.kind == Prim::Snap) {
        w = dmap[si][static_cast<std::size_t>(p.w)];
      }
      k[static_cast<std::size_t>(j)] = static_cast<int>(p.kind) * 100 + v * 10 + w;
    }
    std::sort(k.begin(), k.end());
    std::array<int, 8> o{};
    int sn = 0;
    for (int v = 0; v < 8; ++v) {
      const int nv = vm[static_cast<std::size_t>(v)];
      o[static_cast<std::size_t>(nv)] = c.orig[static_cast<std::size_t>(v)];
      if ((c.snapped >> v) & 1) sn |= 1 << nv;
    }
    return pack_key({k, pack_orig(o), sn});
  }
};

}  // namespace

std::vector<Config> enumerate_configs(const tablegen::IsoTable& table, EnumerationStats* stats) {
  if (table.cell.num_vertices() != 8 || table.labels != tablegen::Labels::Ternary)
    throw std::invalid_argument("enumerate_configs: needs the ternary cube table");
  for (int v = 0; v < 8; ++v)
    for (int a = 0; a < 3; ++a)
      if (table.cell.vertices[static_cast<std::size_t>(v)][static_cast<std::size_t>(a)] != 2 * bit(v, a))
        throw std::invalid_argument("enumerate_configs: cube table is not in bit order");
  const auto syms = cube_symmetries();
  EnumerationStats st;
  std::vector<Config> out;
  const SymTables tabs(syms);
  std::unordered_map<std::uint64_t, std::size_t> seen;      // canonical system -> index
  std::unordered_map<std::uint64_t, std::size_t> raw_seen;  // cache: canonicalising costs 48 keys
  std::map<std::array<int, 3>, int> geometries;

  // Options of one iso-vertex: Edge -> {Edge}; '=' vertex -> {Fixed, Snap(d, sigma) x 12}.
  struct Opt {
    Prim prim;
    int sigma;  // original sign of the vertex (0 for Fixed/Edge)
  };
  std::array<std::vector<Opt>, 3> opts;

  for (std::size_t e = 0; e < table.num_entries(); ++e) {
    std::array<int, 8> lab{};
    {
      std::size_t x = e;
      for (int j = 0; j < 8; ++j) {
        lab[static_cast<std::size_t>(j)] = static_cast<int>(x % 3);
        x /= 3;
      }
    }
    const auto tris = table.entry(e);
    for (std::size_t ti = 0; ti < tris.size(); ++ti) {
      ++st.triangles;
      std::array<int, 3> tv{-1, -1, -1};  // cube vertex of each vertex iso-vertex, -1 for edges
      for (int k = 0; k < 3; ++k) {
        auto& o = opts[static_cast<std::size_t>(k)];
        o.clear();
        const auto& iv = table.iso_vertices[tris[ti][static_cast<std::size_t>(k)]];
        if (iv.kind == tablegen::IsoVertex::Kind::Edge) {
          const auto& ed = table.cell.edges[static_cast<std::size_t>(iv.index)];
          if (lab[static_cast<std::size_t>(ed[0])] == 1 || lab[static_cast<std::size_t>(ed[1])] == 1 ||
              lab[static_cast<std::size_t>(ed[0])] == lab[static_cast<std::size_t>(ed[1])])
            throw std::invalid_argument("enumerate_configs: table uses a non-bipolar edge");
          o.push_back({{Prim::Edge, ed[0], ed[1]}, 0});
        } else {
          const int v = iv.index;
          if (lab[static_cast<std::size_t>(v)] != 1) throw std::invalid_argument("enumerate_configs: table uses a non-'=' vertex");
          tv[static_cast<std::size_t>(k)] = v;
          o.push_back({{Prim::Fixed, v, 0}, 0});
          for (int d = 0; d < 6; ++d)
            for (int sg : {-1, 1}) o.push_back({{Prim::Snap, v, d}, sg});
        }
      }
      for (const Opt& o0 : opts[0])
        for (const Opt& o1 : opts[1])
          for (const Opt& o2 : opts[2]) {
            ++st.combinations;
            const std::array<const Opt*, 3> c{&o0, &o1, &o2};
            // Original signs: strict vertices keep their label; '=' vertices outside the triangle
            // start at the isovalue (0) and become signed only when a snap points at them.
            std::array<int, 8> orig{};
            std::array<bool, 8> decided{};
            int snapped = 0;
            for (int j = 0; j < 8; ++j)
              if (lab[static_cast<std::size_t>(j)] != 1) {
                orig[static_cast<std::size_t>(j)] = label_sign(lab[static_cast<std::size_t>(j)]);
                decided[static_cast<std::size_t>(j)] = true;
              }
            for (int k = 0; k < 3; ++k)
              if (tv[static_cast<std::size_t>(k)] >= 0) {
                const auto v = static_cast<std::size_t>(tv[static_cast<std::size_t>(k)]);
                orig[v] = c[static_cast<std::size_t>(k)]->sigma;
                decided[v] = true;
                if (c[static_cast<std::size_t>(k)]->prim.kind == Prim::Snap) snapped |= 1 << v;
              }
            int reject = -1;
            for (int k = 0; k < 3 && reject < 0; ++k) {
              const Opt& o = *c[static_cast<std::size_t>(k)];
              if (o.prim.kind != Prim::Snap || !dir_inward(o.prim.v, o.prim.w)) continue;  // R5
              const int w = dir_target(o.prim.v, o.prim.w);
              const auto wi = static_cast<std::size_t>(w);
              const int k_w = static_cast<int>(std::find(tv.begin(), tv.end(), w) - tv.begin());
              if (lab[wi] != 1) {
                if (orig[wi] != -o.sigma) reject = 0;  // R1: strict neighbour of the same sign
              } else if (k_w < 3) {
                const Opt& ow = *c[static_cast<std::size_t>(k_w)];
                if (ow.prim.kind == Prim::Fixed) reject = 1;  // R2
                else if (dir_inward(w, ow.prim.w) && dir_target(w, ow.prim.w) == o.prim.v) reject = 2;  // R3
                else if (ow.sigma != -o.sigma) reject = 3;  // R4
              } else if (decided[wi] && orig[wi] != -o.sigma) {
                reject = 3;  // R4: two snaps point at w with different signs
              } else {
                orig[wi] = -o.sigma;  // w (not in the triangle) snapped with the sign needed
                decided[wi] = true;
                snapped |= 1 << w;
              }
            }
            if (reject >= 0) {
              ++st.rejected[reject];
              continue;
            }
            ++st.feasible;
            Config cf;
            cf.prims = {o0.prim, o1.prim, o2.prim};
            cf.entry = e;
            cf.orig = orig;
            cf.snapped = snapped;
            const std::uint64_t raw = pack_key(sys_key(cf));
            if (auto r = raw_seen.find(raw); r != raw_seen.end()) {
              ++out[r->second].multiplicity;
              continue;
            }
            std::uint64_t bk = tabs.key(0, cf);
            int best_sym = 0;
            for (std::size_t si = 1; si < syms.size(); ++si) {
              const std::uint64_t k = tabs.key(si, cf);
              if (k < bk) {
                bk = k;
                best_sym = static_cast<int>(si);
              }
            }
            Config best = transform(syms[static_cast<std::size_t>(best_sym)], cf);
            best.witness = {cf.prims, e, static_cast<int>(ti), orig, snapped, best_sym};
            auto [it, inserted] = seen.emplace(bk, out.size());
            raw_seen.emplace(raw, it->second);
            if (inserted) {
              const auto gk = canonical_key(best.prims, syms);
              best.geometry = geometries.emplace(gk, static_cast<int>(geometries.size())).first->second;
              best.multiplicity = 1;
              out.push_back(best);
            } else {
              ++out[it->second].multiplicity;
            }
          }
    }
  }
  if (stats) {
    st.geometries = geometries.size();
    *stats = st;
  }
  return out;
}

namespace {

constexpr double kEps = 1e-9;  // the open snap range (0, γ) is sampled as [kEps, γ - kEps]

struct Box {
  int n = 0;                   // number of free parameters
  std::array<int, 3> which{};  // prim index of each free parameter
  std::array<double, 3> lo{}, hi{};
};

Box make_box(const Config& c, double gamma) {
  Box b;
  for (int k = 0; k < 3; ++k) {
    const auto& p = c.prims[static_cast<std::size_t>(k)];
    if (!prim_has_param(p)) continue;
    auto r = prim_range(p, gamma);
    if (p.kind == Prim::Snap) r = {kEps, gamma - kEps};
    const auto n = static_cast<std::size_t>(b.n);
    b.which[n] = k;
    b.lo[n] = r[0];
    b.hi[n] = r[1];
    ++b.n;
  }
  return b;
}

std::array<double, 3> box_to_params(const Box& b, const std::array<double, 3>& x) {
  std::array<double, 3> p{};
  for (int i = 0; i < b.n; ++i) p[static_cast<std::size_t>(b.which[static_cast<std::size_t>(i)])] = x[static_cast<std::size_t>(i)];
  return p;
}

std::array<double, 4> eval(const Config& c, const std::array<double, 3>& p) {
  return metrics(prim_point(c.prims[0], p[0]), prim_point(c.prims[1], p[1]), prim_point(c.prims[2], p[2]));
}

double logit(double p) { return std::log(p / (1.0 - p)); }

/// Difference constraints x_j - x_i <= w over the 8 cube vertices; feasible iff no negative cycle.
struct Con {
  int i, j;
  double w;
};

bool no_negative_cycle(const Con* cons, int n, std::array<double, 8>& m) {
  m.fill(0.0);
  for (int pass = 0; pass <= 8; ++pass) {
    bool changed = false;
    for (int k = 0; k < n; ++k) {
      const auto ii = static_cast<std::size_t>(cons[k].i), jj = static_cast<std::size_t>(cons[k].j);
      if (m[ii] + cons[k].w < m[jj] - 1e-12) {
        m[jj] = m[ii] + cons[k].w;
        changed = true;
      }
    }
    if (!changed) return true;
  }
  return false;
}

/// The rule-R6 constraint system of `c` at parameters `p`. `need_strict` / `snap_rel` tighten
/// the inequalities (realize uses small margins so that rounding cannot flip a decision).
int build_constraints(const Config& c, const std::array<double, 3>& p, double gamma, double need_strict, double snap_rel,
                      Con* cons) {
  // a snapped vertex's other crossings: farther than s by a relative margin, but never beyond
  // the middle of (s, γ) (at γ = 1/2 an unsnapped neighbour needs the crossing at <= 1/2 from it)
  int n = 0;
  // m_a - m_b >= L  <=>  m_b - m_a <= -L  (edge a -> b of weight -L)
  auto ge = [&](int a, int b, double L) { cons[n++] = {a, b, -L}; };
  std::array<double, 8> snap_s{};  // chosen crossing distance of triangle snaps
  int used[12][2];
  int nused = 0;
  for (int k = 0; k < 3; ++k) {
    const Prim& q = c.prims[static_cast<std::size_t>(k)];
    const double u = p[static_cast<std::size_t>(k)];
    if (q.kind == Prim::Edge) {
      ge(q.v, q.w, logit(u));  // distance from v: sigmoid(m_v - m_w) = t
      ge(q.w, q.v, -logit(u));
      used[nused][0] = q.v;
      used[nused++][1] = q.w;
    } else if (q.kind == Prim::Snap) {
      snap_s[static_cast<std::size_t>(q.v)] = u;
      if (dir_inward(q.v, q.w)) {
        const int w = dir_target(q.v, q.w);
        ge(q.v, w, logit(u));
        ge(w, q.v, -logit(u));
        used[nused][0] = q.v;
        used[nused++][1] = w;
      }
    }
  }
  auto need = [&](int v) -> double {
    const auto vi = static_cast<std::size_t>(v);
    if (!((c.snapped >> v) & 1)) return need_strict;  // unsnapped: every crossing >= γ away
    if (snap_s[vi] > 0)  // its chosen crossing is the nearest
      return snap_s[vi] + std::min(snap_s[vi] * (snap_rel - 1.0), 0.5 * (gamma - snap_s[vi]));
    return 0.0;  // snapped through a vanishing outside crossing: no condition on its side
  };
  for (int a = 0; a < 8; ++a)
    for (int ax = 0; ax < 3; ++ax) {
      const int b = a | (1 << ax);
      if (b == a) continue;
      const auto ai = static_cast<std::size_t>(a), bi = static_cast<std::size_t>(b);
      if (c.orig[ai] * c.orig[bi] != -1) continue;  // not originally bipolar
      bool is_used = false;
      for (int k = 0; k < nused; ++k)
        if ((used[k][0] == a && used[k][1] == b) || (used[k][0] == b && used[k][1] == a)) is_used = true;
      if (is_used) continue;
      const double na = need(a), nb = need(b);
      if (na > 0) ge(a, b, logit(na));
      if (nb > 0) ge(b, a, logit(nb));
    }
  return n;
}

/// Minimise sign*metric over the (feasible part of the) box by compass search with all 3^n-1
/// directions (the metrics are min/max of smooth functions, so kinks need diagonal moves).
std::array<double, 3> refine(const Config& c, const Box& b, std::array<double, 3> x, Metric m, double step0, double gamma,
                             bool constrained) {
  const int mi = static_cast<int>(m);
  const double sgn = m == Metric::MaxAngle ? -1.0 : 1.0;
  auto f = [&](const std::array<double, 3>& y) {
    const auto p = box_to_params(b, y);
    if (constrained && !feasible(c, p, gamma)) return 1e300;
    return sgn * eval(c, p)[static_cast<std::size_t>(mi)];
  };
  double fx = f(x);
  int ndir = 1;
  for (int i = 0; i < b.n; ++i) ndir *= 3;
  for (double step = step0; step > 1e-13;) {
    bool improved = false;
    for (int d = 0; d < ndir; ++d) {
      if (d == (ndir - 1) / 2) continue;  // the all-zero move
      std::array<double, 3> y = x;
      int q = d;
      for (int i = 0; i < b.n; ++i) {
        const auto ii = static_cast<std::size_t>(i);
        y[ii] = std::clamp(x[ii] + (q % 3 - 1) * step, b.lo[ii], b.hi[ii]);
        q /= 3;
      }
      const double fy = f(y);
      if (fy < fx - 1e-15) {
        x = y;
        fx = fy;
        improved = true;
      }
    }
    if (!improved) step *= 0.5;
  }
  return x;
}

/// Best sample (per metric) of `c` on an N^n grid; with `constrained`, feasible samples only.
/// Returns false when no sample is feasible.
bool sample(const Config& c, const Box& b, int N, double gamma, bool constrained, std::array<double, 4>& val,
            std::array<std::array<double, 3>, 4>& arg) {
  val = {1e300, 1e300, 1e300, -1e300};
  bool any = false;
  int total = 1;
  for (int i = 0; i < b.n; ++i) total *= N;
  for (int s = 0; s < total; ++s) {
    std::array<double, 3> x{};
    int q = s;
    for (int i = 0; i < b.n; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      x[ii] = b.lo[ii] + (b.hi[ii] - b.lo[ii]) * (q % N) / (N - 1);
      q /= N;
    }
    const auto p = box_to_params(b, x);
    if (constrained && !feasible(c, p, gamma)) continue;
    any = true;
    const auto v = eval(c, p);
    for (int m = 0; m < 4; ++m) {
      const auto mm = static_cast<std::size_t>(m);
      if (m == 3 ? v[mm] > val[mm] : v[mm] < val[mm]) {
        val[mm] = v[mm];
        arg[mm] = x;
      }
    }
  }
  return any;
}

double box_step(const Box& b, int N) {
  double step = 0;
  for (int i = 0; i < b.n; ++i)
    step = std::max(step, (b.hi[static_cast<std::size_t>(i)] - b.lo[static_cast<std::size_t>(i)]) / (N - 1));
  return step;
}

}  // namespace

bool feasible(const Config& c, const std::array<double, 3>& params, double gamma) {
  Con cons[64];
  const int n = build_constraints(c, params, gamma, gamma, 1.0 + 1e-12, cons);
  std::array<double, 8> m{};
  return no_negative_cycle(cons, n, m);
}

double metric_value(const Config& c, const std::array<double, 3>& params, Metric m) {
  return eval(c, params)[static_cast<std::size_t>(m)];
}

std::array<Extreme, 4> search_bounds(const std::vector<Config>& configs, double gamma, const SearchOptions& opt,
                                     SearchStats* stats) {
  const int N = std::max(2, opt.samples);
  SearchStats st;
  // Box relaxation per geometric class (all its systems have congruent prims): a bound for them.
  int ngeo = 0;
  for (const Config& c : configs) ngeo = std::max(ngeo, c.geometry + 1);
  std::vector<std::vector<std::size_t>> by_geo(static_cast<std::size_t>(ngeo));
  for (std::size_t i = 0; i < configs.size(); ++i) by_geo[static_cast<std::size_t>(configs[i].geometry)].push_back(i);
  std::vector<std::array<double, 4>> relaxed(static_cast<std::size_t>(ngeo));
  std::vector<std::array<std::array<double, 3>, 4>> relaxed_x(static_cast<std::size_t>(ngeo));
  for (int g = 0; g < ngeo; ++g) {
    const auto gi = static_cast<std::size_t>(g);
    const Config& c = configs[by_geo[gi].front()];
    const Box b = make_box(c, gamma);
    std::array<std::array<double, 3>, 4> arg{};
    (void)sample(c, b, N, gamma, false, relaxed[gi], arg);
    for (int m = 0; m < 4; ++m) {
      const auto mm = static_cast<std::size_t>(m);
      const auto x = b.n ? refine(c, b, arg[mm], static_cast<Metric>(m), box_step(b, N), gamma, false) : arg[mm];
      relaxed_x[gi][mm] = x;
      relaxed[gi][mm] = metric_value(c, box_to_params(b, x), static_cast<Metric>(m));
    }
  }
  std::array<Extreme, 4> out;
  for (int m = 0; m < 4; ++m) {
    const auto mm = static_cast<std::size_t>(m);
    const bool maxi = m == 3;
    auto better = [&](double a, double b) { return maxi ? a > b : a < b; };
    std::vector<int> order(static_cast<std::size_t>(ngeo));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return better(relaxed[static_cast<std::size_t>(a)][mm], relaxed[static_cast<std::size_t>(b)][mm]);
    });
    Extreme ex;
    ex.value = maxi ? -1e300 : 1e300;
    for (int g : order) {
      const auto gi = static_cast<std::size_t>(g);
      // A class whose relaxed optimum is no better than the best feasible value cannot improve it
      // (a small tolerance covers the relaxed value being a local optimum).
      if (!better(relaxed[gi][mm], ex.value + (maxi ? 1e-9 : -1e-9))) break;
      ++st.classes_visited[mm];
      for (std::size_t ci : by_geo[gi]) {
        const Config& c = configs[ci];
        const Box b = make_box(c, gamma);
        std::array<double, 3> x{};
        if (opt.continuous) {
          ++st.systems_visited[mm];
          std::array<double, 4> val{};
          std::array<std::array<double, 3>, 4> arg{};
          bool any = sample(c, b, N, gamma, true, val, arg);
          if (!any) any = sample(c, b, 2 * N - 1, gamma, true, val, arg);  // thin feasible sets
          if (!any) {
            ++st.systems_infeasible[mm];
            continue;
          }
          x = b.n ? refine(c, b, arg[mm], static_cast<Metric>(m), box_step(b, N), gamma, true) : arg[mm];
        } else {
          // relaxed: same geometry, but this system's frame may differ; redo the refinement
          std::array<double, 4> val{};
          std::array<std::array<double, 3>, 4> arg{};
          (void)sample(c, b, N, gamma, false, val, arg);
          x = b.n ? refine(c, b, arg[mm], static_cast<Metric>(m), box_step(b, N), gamma, false) : arg[mm];
        }
        const auto p = box_to_params(b, x);
        const double v = metric_value(c, p, static_cast<Metric>(m));
        if (better(v, ex.value + (maxi ? 1e-12 : -1e-12))) {
          ex.value = v;
          ex.config = ci;
          ex.params = p;
          for (int k = 0; k < 3; ++k)
            ex.points[static_cast<std::size_t>(k)] = prim_point(c.prims[static_cast<std::size_t>(k)], p[static_cast<std::size_t>(k)]);
        }
        if (!opt.continuous) break;  // one system per class suffices for the relaxation
      }
    }
    out[mm] = ex;
  }
  if (stats) *stats = st;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Realisation: a concrete field whose SnapMC mesh contains the triangle.

std::array<double, 3> witness_params(const Config& c, const std::array<double, 3>& params) {
  // Map the canonical points back through the inverse symmetry, then read each witness prim's
  // parameter off the point lying on it.
  const Sym sy = cube_symmetries()[static_cast<std::size_t>(c.witness.sym)];
  std::array<double, 3> out{};
  std::array<Point3, 3> back{};
  for (int k = 0; k < 3; ++k) {
    const Point3 y = prim_point(c.prims[static_cast<std::size_t>(k)], params[static_cast<std::size_t>(k)]);
    Point3 x{};
    for (int i = 0; i < 3; ++i)
      x[static_cast<std::size_t>(sy.perm[static_cast<std::size_t>(i)])] =
          bit(sy.refl, i) ? 1.0 - y[static_cast<std::size_t>(i)] : y[static_cast<std::size_t>(i)];
    back[static_cast<std::size_t>(k)] = x;
  }
  for (int j = 0; j < 3; ++j) {
    const Prim& q = c.witness.prims[static_cast<std::size_t>(j)];
    double best = 1e300;
    for (const Point3& x : back) {
      // parameter = distance from the prim's base vertex; accept the point lying on the prim
      const Point3 d = sub(x, vertex_point(q.v));
      const double u = std::sqrt(dot(d, d));
      const double err = std::sqrt(dot(sub(prim_point(q, u), x), sub(prim_point(q, u), x)));
      if (err < best) {
        best = err;
        out[static_cast<std::size_t>(j)] = q.kind == Prim::Fixed ? 0.0 : u;
      }
    }
  }
  return out;
}

namespace {
bool realize_frame(const Config& c, const std::array<double, 3>& params, double gamma, Volume& out,
                   std::array<Point3, 3>& expected);
}

bool realize(const Config& c, const std::array<double, 3>& params, double gamma, Volume& out,
             std::array<Point3, 3>& expected) {
  Config w = c;
  w.prims = c.witness.prims;
  w.entry = c.witness.entry;
  w.orig = c.witness.orig;
  w.snapped = c.witness.snapped;
  return realize_frame(w, witness_params(c, params), gamma, out, expected);
}

namespace {
bool realize_frame(const Config& c, const std::array<double, 3>& params, double gamma, Volume& out,
                   std::array<Point3, 3>& expected) {
  for (int k = 0; k < 3; ++k) {
    const auto& q = c.prims[static_cast<std::size_t>(k)];
    const double u = params[static_cast<std::size_t>(k)];
    if (q.kind == Prim::Snap && !(u > 0 && u < gamma)) return false;
    if (q.kind == Prim::Edge && !(u >= gamma && u <= 1 - gamma)) return false;
  }
  // Margins so that rounding in the mesher cannot flip a snapping decision: strict vertices keep
  // their unused crossings a little farther than γ (none at γ = 0.5, where t = 1/2 exactly),
  // snapped ones keep the others 0.1% farther than the chosen one.
  const double margin = std::min(1e-4, (1.0 - 2.0 * gamma) / 4.0);
  Con cons[64];
  const int n = build_constraints(c, params, gamma, gamma + margin, 1.0 + 1e-3, cons);
  std::array<double, 8> m{};
  if (!no_negative_cycle(cons, n, m)) return false;

  std::array<int, 8> snap_dir;
  snap_dir.fill(-1);
  std::array<double, 8> snap_s{};
  for (const Prim& q : c.prims)
    if (q.kind == Prim::Snap) snap_dir[static_cast<std::size_t>(q.v)] = q.w;
  for (int k = 0; k < 3; ++k)
    if (c.prims[static_cast<std::size_t>(k)].kind == Prim::Snap)
      snap_s[static_cast<std::size_t>(c.prims[static_cast<std::size_t>(k)].v)] = params[static_cast<std::size_t>(k)];
  // Snapped vertices outside the triangle: through an outside crossing, very close.
  for (int v = 0; v < 8; ++v) {
    const auto vi = static_cast<std::size_t>(v);
    if (((c.snapped >> v) & 1) && snap_dir[vi] < 0) {
      for (int d = 0; d < 6; ++d)
        if (!dir_inward(v, d)) {
          snap_dir[vi] = d;
          break;
        }
      snap_s[vi] = 1e-6;
    }
  }
  // Build the 4x4x4 grid; the cube's vertex v sits at (1,1,1) + bits of v.
  out = Volume{};
  out.dims = {4, 4, 4};
  std::vector<double> f(64, 1.0);
  auto gid = [](int i, int j, int k) { return static_cast<std::size_t>(i + 4 * (j + 4 * k)); };
  std::array<double, 8> fv{};
  for (int v = 0; v < 8; ++v) {
    const auto vi = static_cast<std::size_t>(v);
    fv[vi] = c.orig[vi] * std::exp(m[vi]);
    f[gid(1 + bit(v, 0), 1 + bit(v, 1), 1 + bit(v, 2))] = fv[vi];
  }
  // Outside neighbours: the chosen outward crossing, otherwise the vertex's own value (no
  // crossing); next to a vertex at the isovalue any value is fine (no strict crossing).
  for (int v = 0; v < 8; ++v) {
    const auto vi = static_cast<std::size_t>(v);
    for (int d = 0; d < 6; ++d) {
      if (dir_inward(v, d)) continue;
      std::array<int, 3> g{1 + bit(v, 0), 1 + bit(v, 1), 1 + bit(v, 2)};
      g[static_cast<std::size_t>(dir_axis(d))] += dir_positive(d) ? 1 : -1;
      double val = c.orig[vi] == 0 ? 1.0 : fv[vi];
      if (snap_dir[vi] == d) {
        const double s = snap_s[vi];
        val = -fv[vi] * (1.0 - s) / s;  // |f_v| / (|f_v| + |f_x|) = s
      }
      f[gid(g[0], g[1], g[2])] = val;
    }
  }
  out.values = std::move(f);
  for (int k = 0; k < 3; ++k) {
    Point3 p = prim_point(c.prims[static_cast<std::size_t>(k)], params[static_cast<std::size_t>(k)]);
    for (double& x : p) x += 1.0;
    expected[static_cast<std::size_t>(k)] = p;
  }
  return true;
}
}  // namespace

}  // namespace snapmc::theory
