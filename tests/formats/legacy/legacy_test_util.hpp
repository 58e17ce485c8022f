#pragma once
// Helpers for the legacy-format tests: temporary files, big-endian byte writers, error checks.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/unstructured_grid.hpp>

namespace legacy_test {

/// A scratch directory for this test process, removed when the process exits.
inline const std::filesystem::path& temp_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      path = std::filesystem::temp_directory_path() /
             ("snapmc_formats_legacy_" + std::to_string(static_cast<unsigned long>(::getpid())));
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

inline std::filesystem::path write_temp(const std::string& name, std::string_view content) {
  const auto p = temp_dir() / name;
  std::ofstream out(p, std::ios::binary);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  return p;
}

inline std::filesystem::path test_data(const std::string& name) {
  return std::filesystem::path(SNAPMC_TEST_DATA) / "formats_legacy" / name;
}
inline std::filesystem::path shared_data(const std::string& rel) { return std::filesystem::path(SNAPMC_SHARED_DATA) / rel; }

/// Appends `v` in big-endian (or little-endian) byte order.
template <class T>
void put(std::string& s, T v, bool big = true) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big == (std::endian::native == std::endian::little))
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  s.append(b, sizeof(T));
}

/// Runs f, which must throw FormatError whose message contains every part.
template <class F>
void expect_format_error(F&& f, std::initializer_list<std::string_view> parts) {
  try {
    f();
    ADD_FAILURE() << "no FormatError thrown";
  } catch (const snapmc::formats::FormatError& e) {
    const std::string msg = e.what();
    for (auto part : parts) EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

inline std::map<int, std::size_t> type_counts(const snapmc::UnstructuredGrid& g) {
  std::map<int, std::size_t> m;
  for (auto t : g.cell_types) ++m[t];
  return m;
}

inline const snapmc::PointField* find_field(const snapmc::UnstructuredGrid& g, const std::string& name) {
  for (const auto& f : g.point_fields)
    if (f.name == name) return &f;
  return nullptr;
}

/// Checks the structural invariants of a grid every reader must give.
inline void expect_consistent(const snapmc::UnstructuredGrid& g) {
  ASSERT_EQ(g.offsets.size(), g.cell_types.size() + 1);
  EXPECT_EQ(g.offsets.front(), 0);
  EXPECT_EQ(static_cast<std::size_t>(g.offsets.back()), g.connectivity.size());
  for (std::size_t i = 0; i + 1 < g.offsets.size(); ++i) ASSERT_LE(g.offsets[i], g.offsets[i + 1]);
  for (auto id : g.connectivity) {
    ASSERT_GE(id, 0);
    ASSERT_LT(static_cast<std::size_t>(id), g.num_points());
  }
  for (const auto& f : g.point_fields) EXPECT_EQ(f.values.size(), g.num_points() * static_cast<std::size_t>(f.components));
}

/// Every hexahedron (type 12) in bit order is a parallelepiped when its cells are affine images of
/// a cube: p3 = p1 + p2 - p0, p5 = p1 + p4 - p0, p6 = p2 + p4 - p0, p7 = p3 + p4 - p0.
inline std::size_t count_non_parallelepiped_hexes(const snapmc::UnstructuredGrid& g, double tol = 1e-6) {
  std::size_t bad = 0;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    if (g.cell_types[c] != 12) continue;
    const auto* v = &g.connectivity[static_cast<std::size_t>(g.offsets[c])];
    const auto P = [&](int i) { return g.points[static_cast<std::size_t>(v[i])]; };
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const double o = P(0)[k];
      ok = ok && std::abs(P(3)[k] - (P(1)[k] + P(2)[k] - o)) < tol;
      ok = ok && std::abs(P(5)[k] - (P(1)[k] + P(4)[k] - o)) < tol;
      ok = ok && std::abs(P(6)[k] - (P(2)[k] + P(4)[k] - o)) < tol;
      ok = ok && std::abs(P(7)[k] - (P(3)[k] + P(4)[k] - o)) < tol;
    }
    if (!ok) ++bad;
  }
  return bad;
}

/// The cells as sorted {type, x0, y0, z0, x1, ...} rows (coordinates rounded to 1e-9): equal for
/// two files of one mesh whatever their node numbering and element order, and sensitive to the
/// corner order inside each cell.
inline std::vector<std::vector<double>> canonical_cells(const snapmc::UnstructuredGrid& g) {
  std::vector<std::vector<double>> rows;
  rows.reserve(g.num_cells());
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    std::vector<double> r{static_cast<double>(g.cell_types[c])};
    for (auto k = g.offsets[c]; k < g.offsets[c + 1]; ++k)
      for (double x : g.points[static_cast<std::size_t>(g.connectivity[static_cast<std::size_t>(k)])])
        r.push_back(std::round(x * 1e9) / 1e9);
    rows.push_back(std::move(r));
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

inline void expect_points_near(const snapmc::UnstructuredGrid& a, const snapmc::UnstructuredGrid& b, double tol = 1e-12) {
  ASSERT_EQ(a.num_points(), b.num_points());
  for (std::size_t i = 0; i < a.num_points(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(a.points[i][static_cast<std::size_t>(k)], b.points[i][static_cast<std::size_t>(k)], tol) << "point " << i;
}

}  // namespace legacy_test
