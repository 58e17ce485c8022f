// The SnapMC rule (snap_rule.hpp) on adversarial near ties: crossing fractions exactly at γ, a few
// ulps either side, at the edge of the prefilter's tie band, with values from 1e-300 to 1e300 and
// equal spans on several edges. Two properties:
//  - the prefilter never contradicts exact arithmetic (rationals) nor the computed formula outside
//    its tie band, and it does decide every case clearly outside the band;
//  - a vertex that qualifies on some edge always gets a winner from the winner search over the same
//    edges, nearer than γ·L, ties to the smaller id, whatever the order of the edges;
// and mesh_grid on volumes made of such values snaps exactly the vertices the rule says.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

#include <boost/multiprecision/cpp_int.hpp>

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/snap_rule.hpp>

using namespace snapmc;
namespace snap = snapmc::mesher::snap;
using Rational = boost::multiprecision::cpp_rational;  // constructed from a double exactly

namespace {

constexpr double kGammas[] = {0.1, 0.25, 0.3, 0.5, 0.2, 0.4, 1.0 / 3.0};

/// Exactly |iso − f_u| / |f_w − f_u|, the fraction of the edge from u to its crossing.
Rational exact_fraction(double iso, double fu, double fw) {
  return abs(Rational(iso) - Rational(fu)) / abs(Rational(fw) - Rational(fu));
}

double shift_ulps(double x, int k) {
  for (; k > 0; --k) x = std::nextafter(x, std::numeric_limits<double>::infinity());
  for (; k < 0; ++k) x = std::nextafter(x, -std::numeric_limits<double>::infinity());
  return x;
}

struct Edge {
  double iso, fu, fw;
};

/// Bipolar edges whose fraction from u is at, or within a few ulps / a few tie bands of, γ.
class NearTies {
 public:
  explicit NearTies(std::uint32_t seed) : rng_(seed) {}
  Edge next(double gamma) {
    const int k = std::uniform_int_distribution<int>(-990, 990)(rng_);  // scale 2^k: 1e-298 ... 1e298
    const double s = std::ldexp(1.0, k);
    const double sign = coin() ? 1.0 : -1.0;
    double iso = 0, fu = 0, fw = 0;
    switch (std::uniform_int_distribution<int>(0, 4)(rng_)) {
      case 0: {  // exact: u at −γ·D, w at (1−γ)·D, scaled by a power of two (no rounding at all)
        iso = 0;
        fu = -gamma * s * sign;
        fw = (1 - gamma) * s * sign;
        break;
      }
      case 1: {  // a non-zero isovalue: the differences round
        iso = s * (0.5 + uni());
        const double D = s * (0.25 + 4 * uni());
        fu = iso - sign * gamma * D;
        fw = fu + sign * D;
        break;
      }
      case 2: {  // fraction γ·(1 ± m·kTieBand): the edge of the prefilter's band
        const double m = std::array<double, 6>{0.5, 0.99, 1.0, 1.01, 2.0, 10.0}[std::uniform_int_distribution<int>(0, 5)(rng_)];
        const double phi = gamma * (1 + (coin() ? 1 : -1) * m * snap::kTieBand / gamma);
        iso = coin() ? 0.0 : s * uni();
        const double D = s * (0.5 + uni());
        fu = iso - sign * phi * D;
        fw = fu + sign * D;
        break;
      }
      case 3: {  // random fraction anywhere in (0, 1)
        iso = coin() ? 0.0 : s * uni();
        const double D = s * (0.5 + uni());
        fu = iso - sign * uni() * D;
        fw = fu + sign * D;
        break;
      }
      default: {  // the exact case with one of the three values moved a few ulps
        iso = 0;
        fu = -gamma * s * sign;
        fw = (1 - gamma) * s * sign;
        const int u = std::uniform_int_distribution<int>(-4, 4)(rng_);
        switch (std::uniform_int_distribution<int>(0, 2)(rng_)) {
          case 0: fu = shift_ulps(fu, u); break;
          case 1: fw = shift_ulps(fw, u); break;
          default: iso = shift_ulps(iso, u); break;  // from 0: the smallest subnormals
        }
      }
    }
    return {iso, fu, fw};
  }
  bool coin() { return std::uniform_int_distribution<int>(0, 1)(rng_) != 0; }
  double uni() { return std::uniform_real_distribution<double>(0, 1)(rng_); }
  std::mt19937& rng() { return rng_; }

 private:
  std::mt19937 rng_;
};

bool bipolar(const Edge& e) {
  return std::isfinite(e.fu) && std::isfinite(e.fw) && ((e.fu < e.iso && e.fw > e.iso) || (e.fu > e.iso && e.fw < e.iso));
}

std::string show(const Edge& e, double gamma) {
  std::ostringstream s;
  s.precision(17);
  s << "iso " << e.iso << " fu " << e.fu << " fw " << e.fw << " gamma " << gamma;
  return s.str();
}

}  // namespace

TEST(SnapRule, PrefilterAgreesWithExactArithmeticOutsideTheBand) {
  NearTies gen(7);
  const Rational band(snap::kTieBand);
  std::uint64_t n = 0, near_tie = 0, exact_ties = 0;
  for (int it = 0; it < 80000; ++it) {
    const double gamma = kGammas[it % std::size(kGammas)];
    const Edge e = gen.next(gamma);
    if (!bipolar(e)) continue;
    ++n;
    const Rational phi = exact_fraction(e.iso, e.fu, e.fw);
    exact_ties += phi == Rational(gamma);
    const bool exact_qualifies = phi < Rational(gamma);
    const auto pf = snap::prefilter(e.iso, e.fu, e.fw, gamma);
    for (bool u_is_lower : {true, false})
      for (double L : {1.0, 0.75, 3.0}) {
        const bool formula = snap::crossing_distance(e.iso, e.fu, e.fw, u_is_lower, L) < gamma * L;
        if (pf == snap::Prefilter::Qualifies) {
          ASSERT_TRUE(exact_qualifies) << show(e, gamma);
          ASSERT_TRUE(formula) << show(e, gamma) << " lower " << u_is_lower << " L " << L;
        } else if (pf == snap::Prefilter::Fails) {
          ASSERT_FALSE(exact_qualifies) << show(e, gamma);
          ASSERT_FALSE(formula) << show(e, gamma) << " lower " << u_is_lower << " L " << L;
        }
        ASSERT_EQ(snap::qualifies(e.iso, e.fu, e.fw, u_is_lower, L, gamma), pf == snap::Prefilter::NearTie ? formula : exact_qualifies);
      }
    if (pf == snap::Prefilter::NearTie) {
      ++near_tie;
      // the band is narrow: only fractions within (about) kTieBand of γ defer to the formula
      ASSERT_LT(abs(phi - Rational(gamma)), 2 * band) << show(e, gamma);
    }
  }
  std::printf("[ snap rule ] %llu bipolar edges: %llu near ties, %llu fractions exactly gamma\n",
              static_cast<unsigned long long>(n), static_cast<unsigned long long>(near_tie),
              static_cast<unsigned long long>(exact_ties));
  EXPECT_GT(n, 60000u);
  EXPECT_GT(near_tie, 8000u);  // the band is really reached
  EXPECT_GT(exact_ties, 8000u);
}

TEST(SnapRule, EveryQualifyingVertexHasAWinner) {
  NearTies gen(11);
  auto& rng = gen.rng();
  std::uint64_t decided = 0, ties = 0;
  for (int it = 0; it < 100000; ++it) {
    const double gamma = kGammas[it % std::size(kGammas)];
    // a vertex u with 1..6 incident bipolar edges; several share one value pair (equal spans,
    // equal distances), lengths from a few spacings
    const Edge first = gen.next(gamma);
    if (!bipolar(first)) continue;
    const double iso = first.iso, fu = first.fu;
    struct Inc {
      double fw, L;
      bool u_is_lower;
      std::uint64_t other;
    };
    std::vector<Inc> inc;
    const int m = std::uniform_int_distribution<int>(1, 6)(rng);
    const double lengths[] = {1.0, 1.0, 0.5, 2.0};
    for (int q = 0; q < m; ++q) {
      double fw = first.fw;
      if (q > 0 && gen.coin()) fw = shift_ulps(first.fw, std::uniform_int_distribution<int>(-3, 3)(rng));
      if (q > 0 && std::uniform_int_distribution<int>(0, 3)(rng) == 0) fw = fu + (first.fw - fu) * (0.5 + 2 * gen.uni());
      if (!bipolar({iso, fu, fw})) continue;
      inc.push_back({fw, lengths[std::uniform_int_distribution<int>(0, 3)(rng)], gen.coin(),
                     std::uniform_int_distribution<std::uint64_t>(0, 1000)(rng)});
    }
    // distinct ids, as around a grid vertex
    std::sort(inc.begin(), inc.end(), [](const Inc& a, const Inc& b) { return a.other < b.other; });
    inc.erase(std::unique(inc.begin(), inc.end(), [](const Inc& a, const Inc& b) { return a.other == b.other; }), inc.end());
    bool decision = false;
    for (const auto& e : inc) decision = decision || snap::qualifies(iso, fu, e.fw, e.u_is_lower, e.L, gamma);
    // the brute-force winner: the lexicographic minimum of (distance, id) over the qualifying edges
    double best_d = std::numeric_limits<double>::infinity();
    std::uint64_t best_id = 0;
    int at_best = 0;
    for (const auto& e : inc) {
      if (!snap::qualifies(iso, fu, e.fw, e.u_is_lower, e.L, gamma)) continue;
      const double d = snap::crossing_distance(iso, fu, e.fw, e.u_is_lower, e.L);
      ASSERT_LT(d, gamma * e.L) << show({iso, fu, e.fw}, gamma);  // a winner is nearer than γ·L
      if (d < best_d || (d == best_d && e.other < best_id)) best_d = d, best_id = e.other;
    }
    for (const auto& e : inc)
      at_best += snap::qualifies(iso, fu, e.fw, e.u_is_lower, e.L, gamma) &&
                 snap::crossing_distance(iso, fu, e.fw, e.u_is_lower, e.L) == best_d;
    ties += at_best > 1;
    // the winner search as the meshers run it, in several edge orders
    for (int perm = 0; perm < 3; ++perm) {
      std::shuffle(inc.begin(), inc.end(), rng);
      double best = std::numeric_limits<double>::infinity();
      std::uint64_t best_other = std::numeric_limits<std::uint64_t>::max();
      bool found = false;
      for (const auto& e : inc) {
        if (!snap::qualifies(iso, fu, e.fw, e.u_is_lower, e.L, gamma)) continue;
        const double d = snap::crossing_distance(iso, fu, e.fw, e.u_is_lower, e.L);
        if (snap::beats(d, e.other, best, best_other)) best = d, best_other = e.other, found = true;
      }
      ASSERT_EQ(found, decision) << show(first, gamma);
      if (found) {
        ASSERT_EQ(best, best_d);
        ASSERT_EQ(best_other, best_id);
      }
    }
    decided += decision;
  }
  std::printf("[ snap rule ] %llu vertices snap, %llu with a tie for the winner\n",
              static_cast<unsigned long long>(decided), static_cast<unsigned long long>(ties));
  EXPECT_GT(decided, 20000u);
  EXPECT_GT(ties, 3000u);
}

// mesh_grid on volumes whose values make crossing fractions exactly γ or a few ulps off, at
// scales 1e-298 ... 1e298: the snapped-vertex count is the rule's, and every used vertex of a
// snapped grid point sits on its winning crossing (so the decision pass and the winner search agree).
TEST(SnapRule, MeshGridSnapsExactlyTheRulesVertices) {
  std::mt19937 rng(3);
  const auto& table = mesher::cube_table(tablegen::Labels::Ternary);
  std::uint64_t total = 0;
  for (int it = 0; it < 400; ++it) {
    const double gamma = kGammas[it % 4];
    const double s = std::ldexp(1.0, std::uniform_int_distribution<int>(-990, 990)(rng));
    const double iso = it % 3 == 0 ? s * 0.375 : 0.0;
    // values at fractions γ, 1 − γ (and their mirror images) from the isovalue, some moved by ulps
    const double base[] = {-gamma, 1 - gamma, gamma, -(1 - gamma), -1, 1};
    Volume v;
    v.dims = {std::uniform_int_distribution<std::int64_t>(2, 6)(rng), std::uniform_int_distribution<std::int64_t>(2, 6)(rng),
              std::uniform_int_distribution<std::int64_t>(2, 6)(rng)};
    if (it % 2) v.spacing = {1.0, 0.5, 2.0};
    std::vector<double> vals(static_cast<std::size_t>(v.num_points()));
    for (auto& x : vals) {
      x = iso + s * base[std::uniform_int_distribution<int>(0, 5)(rng)];
      if (std::uniform_int_distribution<int>(0, 2)(rng) == 0) x = shift_ulps(x, std::uniform_int_distribution<int>(-3, 3)(rng));
    }
    v.values = vals;
    const auto nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    // the rule, vertex by vertex, with its winner
    std::uint64_t expect = 0;
    std::vector<std::int64_t> winner_edge_lo(vals.size(), -1);
    std::vector<int> winner_axis(vals.size(), -1);
    const std::int64_t stride[3] = {1, nx, nx * ny};
    for (std::int64_t g = 0; g < v.num_points(); ++g) {
      const std::int64_t c[3] = {g % nx, (g / nx) % ny, g / (nx * ny)};
      const double fu = vals[g];
      if (fu == iso) continue;
      double best = std::numeric_limits<double>::infinity();
      std::uint64_t best_other = std::numeric_limits<std::uint64_t>::max();
      for (int a = 0; a < 3; ++a)
        for (int dir : {-1, 1}) {
          if (c[a] + dir < 0 || c[a] + dir >= v.dims[a]) continue;
          const std::int64_t w = g + dir * stride[a];
          const double fw = vals[w];
          if (!((fu < iso && fw > iso) || (fu > iso && fw < iso))) continue;
          if (!snap::qualifies(iso, fu, fw, dir > 0, v.spacing[a], gamma)) continue;
          const double d = snap::crossing_distance(iso, fu, fw, dir > 0, v.spacing[a]);
          if (snap::beats(d, static_cast<std::uint64_t>(w), best, best_other))
            best = d, best_other = static_cast<std::uint64_t>(w), winner_edge_lo[g] = dir > 0 ? g : w, winner_axis[g] = a;
        }
      expect += winner_axis[g] >= 0;
    }
    mesher::GridMeshOptions o;
    o.isovalue = iso;
    o.snap = gamma;
    o.table = &table;
    std::vector<std::uint64_t> keys;
    o.vertex_keys = &keys;
    mesher::GridMeshStats st;
    const SurfaceMesh m = mesher::mesh_grid(v, o, &st);
    ASSERT_EQ(st.snapped_vertices, expect) << "volume " << it;
    total += expect;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (mesher::key_kind(keys[i]) != 0) continue;
      const auto g = static_cast<std::int64_t>(mesher::key_vertex(keys[i]));
      if (winner_axis[g] < 0) continue;  // a tie of the original field
      const std::int64_t lo = winner_edge_lo[g];
      const int a = winner_axis[g];
      const std::int64_t c[3] = {lo % nx, (lo / nx) % ny, lo / (nx * ny)};
      Point3 p;
      for (int b = 0; b < 3; ++b) p[b] = v.origin[b] + static_cast<double>(c[b]) * v.spacing[b];
      p[a] = v.origin[a] + (static_cast<double>(c[a]) + snap::crossing_fraction(iso, vals[lo], vals[lo + stride[a]])) * v.spacing[a];
      ASSERT_EQ(m.points[i], p) << "volume " << it << " vertex " << g;
    }
    (void)nz;
  }
  std::printf("[ snap rule ] mesh_grid: %llu snapped vertices checked\n", static_cast<unsigned long long>(total));
  EXPECT_GT(total, 3000u);
}
