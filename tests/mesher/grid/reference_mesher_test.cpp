// mesh_grid against the naive reference mesher (reference_mesher.hpp) on many small random
// tie-heavy volumes: the same vertices (by global key, positions bit for bit, in the documented
// order), the same triangles (as a multiset of key triples, up to rotation), the same statistics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <variant>

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

#include "reference_mesher.hpp"

using namespace snapmc;
using mesher::GridMeshOptions;
using mesher::GridMeshStats;
using Dup = GridMeshOptions::Duplicates;
using KeyTri = std::array<std::uint64_t, 3>;

namespace {

KeyTri rotate_min_first(KeyTri t) {
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return t;
}

std::multiset<KeyTri> key_triangles(const SurfaceMesh& m, const std::vector<std::uint64_t>& keys, bool rotate) {
  std::multiset<KeyTri> out;
  for (const auto& t : m.triangles) {
    const KeyTri k{keys[t[0]], keys[t[1]], keys[t[2]]};
    out.insert(rotate ? rotate_min_first(k) : k);
  }
  return out;
}

const char* dup_name(Dup d) { return d == Dup::KeepBoth ? "KeepBoth" : d == Dup::KeepOne ? "KeepOne" : "DropBoth"; }

std::string describe(const Volume& v, const GridMeshOptions& o) {
  std::ostringstream s;
  s.precision(17);
  s << "dims " << v.dims[0] << "x" << v.dims[1] << "x" << v.dims[2] << " type " << scalar_type_name(v.type())
    << " spacing (" << v.spacing[0] << "," << v.spacing[1] << "," << v.spacing[2] << ") origin (" << v.origin[0] << ","
    << v.origin[1] << "," << v.origin[2] << ") iso " << o.isovalue << " snap " << o.snap << " table "
    << (o.table->labels == tablegen::Labels::Ternary ? "ternary" : "binary") << " boundary " << o.boundary_triangles
    << " duplicates " << dup_name(o.duplicates) << "\nvalues (x fastest):";
  std::visit([&](const auto& a) { for (const auto& x : a) s << " " << static_cast<double>(x); }, v.values);
  return s.str();
}

/// Empty when mesh_grid equals the oracle, else what differs first.
std::string compare(const Volume& v, const GridMeshOptions& o, bool* rotated = nullptr) {
  std::vector<std::uint64_t> keys;
  GridMeshOptions mo = o;
  mo.vertex_keys = &keys;
  GridMeshStats st;
  const SurfaceMesh m = mesher::mesh_grid(v, mo, &st);
  const reftest::ReferenceMesh ref = reftest::reference_mesh_grid(v, o);
  std::ostringstream why;
  if (keys.size() != m.points.size()) return "vertex_keys size differs from the point count";
  // vertex order: by row (k, j), then '=' vertices, x-, y-, z-edges, each by increasing x
  const auto nx = static_cast<std::uint64_t>(v.dims[0]);
  auto order = [&](std::uint64_t key) {
    const std::uint64_t g = mesher::key_vertex(key);
    return std::pair{std::pair{g / nx, mesher::key_kind(key)}, g % nx};
  };
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (!(order(keys[i - 1]) < order(keys[i]))) {
      why << "vertex order: key " << keys[i - 1] << " before " << keys[i];
      return why.str();
    }
  std::map<std::uint64_t, Point3> mine, theirs;
  for (std::size_t i = 0; i < keys.size(); ++i) mine[keys[i]] = m.points[i];
  for (std::size_t i = 0; i < ref.keys.size(); ++i) theirs[ref.keys[i]] = ref.mesh.points[i];
  if (mine.size() != keys.size()) return "repeated vertex key";
  for (const auto& [k, p] : theirs) {
    const auto it = mine.find(k);
    if (it == mine.end()) {
      why << "vertex key " << k << " (vertex " << mesher::key_vertex(k) << " kind " << mesher::key_kind(k)
          << ") missing from mesh_grid";
      return why.str();
    }
    if (std::memcmp(it->second.data(), p.data(), sizeof(Point3)) != 0) {
      why.precision(17);
      why << "position of key " << k << " (vertex " << mesher::key_vertex(k) << " kind " << mesher::key_kind(k)
          << "): mesh_grid (" << it->second[0] << "," << it->second[1] << "," << it->second[2] << ") oracle (" << p[0]
          << "," << p[1] << "," << p[2] << ")";
      return why.str();
    }
  }
  for (const auto& [k, p] : mine)
    if (!theirs.count(k)) {
      why << "extra vertex key " << k << " (vertex " << mesher::key_vertex(k) << " kind " << mesher::key_kind(k) << ")";
      return why.str();
    }
  const auto a = key_triangles(m, keys, true), b = key_triangles(ref.mesh, ref.keys, true);
  if (a != b) {
    why << "triangles differ: mesh_grid " << a.size() << ", oracle " << b.size();
    for (const auto& t : b)
      if (a.count(t) != b.count(t)) {
        why << "; e.g. (" << t[0] << "," << t[1] << "," << t[2] << ") x" << b.count(t) << " in the oracle, x"
            << a.count(t) << " in mesh_grid";
        break;
      }
    return why.str();
  }
  if (rotated && key_triangles(m, keys, false) != key_triangles(ref.mesh, ref.keys, false)) *rotated = true;
  const auto& r = ref.stats;
  const std::pair<const char*, std::array<std::uint64_t, 2>> stats[] = {
      {"triangles", {st.triangles, r.triangles}},
      {"vertices", {st.vertices, r.vertices}},
      {"snapped_vertices", {st.snapped_vertices, r.snapped_vertices}},
      {"skipped_nonfinite_cells", {st.skipped_nonfinite_cells, r.skipped_nonfinite_cells}},
      {"duplicate_pairs", {st.duplicate_pairs, r.duplicate_pairs}},
      {"boundary_triangles", {st.boundary_triangles, r.boundary_triangles}}};
  for (const auto& [name, val] : stats)
    if (val[0] != val[1]) {
      why << "stats." << name << ": mesh_grid " << val[0] << ", oracle " << val[1];
      return why.str();
    }
  return {};
}

template <class T>
Volume make_volume(std::mt19937& rng, std::array<std::int64_t, 3> dims, const std::vector<double>& levels, double p_iso,
                   double iso, double p_nonfinite) {
  Volume v;
  v.dims = dims;
  std::vector<T> vals(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<std::size_t> pick(0, levels.size() - 1);
  for (auto& x : vals) {
    const double r = u(rng);
    if constexpr (std::is_floating_point_v<T>) {
      if (r < p_nonfinite) {
        const T specials[] = {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
                              -std::numeric_limits<T>::infinity()};
        x = specials[pick(rng) % 3];
        continue;
      }
    }
    x = static_cast<T>(r < p_nonfinite + p_iso ? iso : levels[pick(rng)]);
  }
  v.values = std::move(vals);
  return v;
}

/// One random tie-heavy volume: small dims, a handful of levels around the isovalue.
Volume random_volume(std::mt19937& rng, int index, double* iso) {
  std::uniform_int_distribution<int> small(2, 4), big(2, 9), coin(0, 3);
  std::array<std::int64_t, 3> dims{};
  for (auto& d : dims) d = coin(rng) ? small(rng) : big(rng);
  std::uniform_real_distribution<double> u(0, 1);
  const double p_iso = 0.1 + 0.4 * u(rng);
  // one volume in four has (almost) no '+' values: many flat cells, duplicate pairs, '=' squares
  const bool flat = coin(rng) == 0;
  auto lv = [&](std::vector<double> levels, double iso_) {
    if (flat) std::erase_if(levels, [&](double x) { return x > iso_ && u(rng) < 0.8; });
    return levels;
  };
  Volume v;
  switch (index % 4) {
    case 0:  // uint8, integer levels 0..6, isovalue 3 (or 2.5 now and then: no ties, many exact fractions)
      *iso = coin(rng) ? 3.0 : 2.5;
      v = make_volume<std::uint8_t>(rng, dims, lv({0, 1, 2, 4, 5, 6}, 3.0), p_iso, 3.0, 0);
      break;
    case 1:  // int16 around -1
      *iso = -1.0;
      v = make_volume<std::int16_t>(rng, dims, lv({-7, -4, -3, -2, 0, 1, 3, 9}, -1.0), p_iso, -1.0, 0);
      break;
    case 2:  // float, fractional levels, some NaN/Inf
      *iso = 0.5;
      v = make_volume<float>(rng, dims, lv({0.0, 0.125, 0.25, 0.4, 0.6, 0.75, 0.9, 1.0, 2.0}, 0.5), p_iso, 0.5,
                             coin(rng) == 0 ? 0.08 : 0.0);
      break;
    default:  // double, levels such that fractions hit 0.1, 0.25, 0.3, 0.5 exactly or nearly
      *iso = 0.0;
      v = make_volume<double>(rng, dims, lv({-9, -3, -1, -0.3, 0.1, 0.7, 1, 3, 7}, 0.0), p_iso, 0.0, coin(rng) == 0 ? 0.08 : 0.0);
      break;
  }
  // a third isotropic unit, a third anisotropic, a third anisotropic with a shifted origin
  const int geom = static_cast<int>(u(rng) * 3);
  const double sp[] = {0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0};
  std::uniform_int_distribution<int> psp(0, 6);
  if (geom >= 1) v.spacing = {sp[psp(rng)], sp[psp(rng)], sp[psp(rng)]};
  if (geom == 2) v.origin = {-2.5, 1.25, 100.1};
  return v;
}

struct Failure {
  std::int64_t points = std::numeric_limits<std::int64_t>::max();
  std::string text;
  int count = 0;
};

}  // namespace

TEST(ReferenceMesher, RandomTieHeavyVolumesEqualTheOracle) {
  const auto& ternary = mesher::cube_table(tablegen::Labels::Ternary);
  const auto& binary = mesher::cube_table(tablegen::Labels::Binary);
  constexpr int kVolumes = 1200;
  std::mt19937 rng(20240611);
  Failure smallest;
  int runs = 0;
  bool rotated = false;
  std::uint64_t snapped = 0, pairs = 0, boundary = 0, skipped = 0;
  for (int n = 0; n < kVolumes; ++n) {
    double iso = 0;
    const Volume v = random_volume(rng, n, &iso);
    auto run = [&](const GridMeshOptions& o) {
      ++runs;
      const std::string why = compare(v, o, &rotated);
      if (why.empty()) return;
      ++smallest.count;
      if (v.num_points() < smallest.points) {
        smallest.points = v.num_points();
        smallest.text = why + "\n" + describe(v, o);
      }
    };
    for (bool bnd : {true, false})
      for (Dup dup : {Dup::KeepBoth, Dup::KeepOne, Dup::DropBoth}) {
        GridMeshOptions o;
        o.threads = n % 2 ? 1 : 0;  // the output never depends on the thread count
        o.isovalue = iso;
        o.boundary_triangles = bnd;
        o.duplicates = dup;
        o.table = &binary;
        if (dup == Dup::KeepBoth) run(o);  // classic MC: no '=' labels, so no flat cells to pair
        o.table = &ternary;
        for (double gamma : {0.0, 0.1, 0.25, 0.3, 0.5}) {
          o.snap = gamma;
          run(o);
          if (bnd && dup == Dup::KeepBoth) {
            const auto r = reftest::reference_mesh_grid(v, o).stats;
            snapped += r.snapped_vertices, pairs += r.duplicate_pairs, boundary += r.boundary_triangles;
            skipped += r.skipped_nonfinite_cells;
          }
        }
      }
  }
  EXPECT_EQ(smallest.count, 0) << smallest.count << " of " << runs << " runs differ; the smallest volume:\n"
                               << smallest.text;
  // the volumes really are tie-heavy: every feature the oracle models was exercised
  EXPECT_GT(snapped, 1000u);
  EXPECT_GT(pairs, 100u);
  EXPECT_GT(boundary, 1000u);
  EXPECT_GT(skipped, 100u);
  std::printf("[ reference ] %d volumes, %d runs; snapped %llu, duplicate pairs %llu, boundary triangles %llu, "
              "skipped cells %llu; mesh_grid rotates triangle corners: %s\n",
              kVolumes, runs, static_cast<unsigned long long>(snapped), static_cast<unsigned long long>(pairs),
              static_cast<unsigned long long>(boundary), static_cast<unsigned long long>(skipped), rotated ? "yes" : "no");
}

// Near ties at every scale: values at fractions γ and 1 − γ from the isovalue (some moved a few
// ulps), scaled by 2^k (1e-298 ... 1e298), with spacings whose ratios make distances on different
// axes tie (0.2·1 = 0.4·0.5), so winners are decided by the smaller id.
TEST(ReferenceMesher, NearTieVolumesEqualTheOracle) {
  const auto& ternary = mesher::cube_table(tablegen::Labels::Ternary);
  std::mt19937 rng(99);
  Failure smallest;
  int runs = 0;
  for (int n = 0; n < 300; ++n) {
    const double gamma = std::array<double, 4>{0.1, 0.25, 0.3, 0.5}[n % 4];
    const double s = std::ldexp(1.0, std::uniform_int_distribution<int>(-990, 990)(rng));
    const double iso = n % 3 == 0 ? 0.375 * s : 0.0;
    const double base[] = {-gamma, 1 - gamma, gamma, gamma - 1, -2 * gamma, 2 * gamma, 0, -1, 1};
    Volume v;
    std::uniform_int_distribution<std::int64_t> d(2, 6);
    v.dims = {d(rng), d(rng), d(rng)};
    if (n % 2) v.spacing = {1.0, 0.5, 2.0};
    if (n % 5 == 0) v.origin = {-3.0, 0.5, 7.25};
    std::vector<double> vals(static_cast<std::size_t>(v.num_points()));
    for (auto& x : vals) {
      x = iso + s * base[std::uniform_int_distribution<int>(0, 8)(rng)];
      if (std::uniform_int_distribution<int>(0, 2)(rng) == 0)
        for (int k = std::uniform_int_distribution<int>(-3, 3)(rng); k != 0; k += k > 0 ? -1 : 1)
          x = std::nextafter(x, k > 0 ? 1e308 : -1e308);
    }
    v.values = vals;
    for (Dup dup : {Dup::KeepBoth, Dup::DropBoth})
      for (bool bnd : {true, false})
        for (double g : {0.0, gamma}) {
          GridMeshOptions o;
          o.isovalue = iso;
          o.table = &ternary;
          o.snap = g;
          o.duplicates = dup;
          o.boundary_triangles = bnd;
          ++runs;
          const std::string why = compare(v, o);
          if (why.empty()) continue;
          ++smallest.count;
          if (v.num_points() < smallest.points) smallest = {v.num_points(), why + "\n" + describe(v, o), smallest.count};
        }
  }
  EXPECT_EQ(smallest.count, 0) << smallest.count << " of " << runs << " runs differ; the smallest volume:\n" << smallest.text;
}

// Hand-made corner cases the random volumes reach only rarely.
TEST(ReferenceMesher, HandMadeCases) {
  const auto& ternary = mesher::cube_table(tablegen::Labels::Ternary);
  std::vector<Volume> vols;
  auto add = [&](std::array<std::int64_t, 3> d, std::vector<double> vals) {
    Volume v;
    v.dims = d;
    v.values = std::move(vals);
    vols.push_back(std::move(v));
  };
  add({2, 2, 2}, {0, 0, 0, 0, 0, 0, 0, 0});                      // all '=': boundary box of one cell
  add({2, 2, 2}, {0, 0, 0, -1, -1, -1, -1, -1});                 // three '=' one '-' on z=0 (flat on the boundary)
  add({3, 2, 2}, {-1, 0, -1, -1, 0, -1, -1, 0, -1, -1, 0, -1});  // '=' plane x=1 between two flat cells
  add({2, 2, 2}, {1, -1, -1, -1, -1, -1, -1, -1});               // one corner
  add({3, 3, 3}, std::vector<double>(27, -1));
  std::get<std::vector<double>>(vols.back().values)[13] = 1;  // one '+' vertex in the middle
  add({2, 2, 3}, {0, 0, 0, 0, std::nan(""), 1, -1, 1, -1, 1, -1, 1});  // NaN next to a boundary '=' square
  for (const Volume& v : vols)
    for (double gamma : {0.0, 0.25, 0.5})
      for (Dup dup : {Dup::KeepBoth, Dup::KeepOne, Dup::DropBoth})
        for (bool bnd : {true, false}) {
          GridMeshOptions o;
          o.table = &ternary;
          o.snap = gamma;
          o.duplicates = dup;
          o.boundary_triangles = bnd;
          const std::string why = compare(v, o);
          EXPECT_TRUE(why.empty()) << why << "\n" << describe(v, o);
        }
}
