#pragma once
// Shared helpers of the surface format tests: a scratch directory per test, sample meshes, and
// an assertion that a call throws FormatError whose message mentions given fragments.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>
#include <unistd.h>

#include <snapmc/formats/surface_io.hpp>

namespace snapmc::formats::test {

/// A fresh directory under the system temp dir, removed after the test.
class ScratchDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = std::filesystem::temp_directory_path() / ("snapmc_surface_" + std::to_string(::getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  [[nodiscard]] std::filesystem::path file(const std::string& name) const { return dir_ / name; }

  std::filesystem::path write_text(const std::string& name, std::string_view text) const {
    const auto p = file(name);
    std::ofstream out(p, std::ios::binary);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    return p;
  }

  /// Names of every entry of the scratch directory.
  [[nodiscard]] std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  std::filesystem::path dir_;
};

/// A small closed mesh (a triangular bipyramid) with awkward double coordinates and normals.
inline SurfaceMesh sample_mesh(bool with_normals) {
  SurfaceMesh m;
  m.points = {{0.1, 0.2, 0.30000000000000004},
              {1.0 / 3.0, -2.5e10, 1e-300},
              {-7.25, 3.141592653589793, 2.718281828459045},
              {123456789.123456789, -0.0, 5e-324},
              {-1e308, 1.7976931348623157e308, 0.5}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {4, 2, 1}, {4, 3, 2}, {4, 1, 3}};
  if (with_normals) m.normals = {{0.1f, 0.2f, 0.3f}, {-1.0f, 0.0f, 0.0f}, {0.33333334f, 1e-30f, -0.0f},
                                 {3.4028235e38f, 1.0f, 0.5f}, {0.0f, 0.0f, 1.0f}};
  return m;
}

/// The same shape with float-representable coordinates (what STL can hold exactly).
inline SurfaceMesh float_mesh() {
  SurfaceMesh m;
  m.points = {{0.5, 0.25, 0.125}, {1.0f / 3.0f, -2.5e10f, 1e-30f}, {-7.25, 3.1415927f, 2.7182817f},
              {123456.7890625, 0.0, 1.0}, {-1e30f, 1e30f, 0.5}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {4, 2, 1}, {4, 3, 2}, {4, 1, 3}};
  return m;
}

/// A regular grid of n x n points in the plane z = f(x, y), 2 (n-1)^2 triangles.
inline SurfaceMesh grid_mesh(std::uint32_t n, bool with_normals) {
  SurfaceMesh m;
  m.points.reserve(std::size_t{n} * n);
  for (std::uint32_t j = 0; j < n; ++j)
    for (std::uint32_t i = 0; i < n; ++i) {
      const double x = i * 0.1;
      const double y = j * 0.1;
      m.points.push_back({x, y, 0.01 * x * y + 1.0 / (1 + i + j)});
    }
  if (with_normals) {
    m.normals.reserve(m.points.size());
    for (std::size_t k = 0; k < m.points.size(); ++k) m.normals.push_back({0.0f, static_cast<float>(k % 7) / 7.0f, 1.0f});
  }
  m.triangles.reserve(2 * std::size_t{n - 1} * (n - 1));
  for (std::uint32_t j = 0; j + 1 < n; ++j)
    for (std::uint32_t i = 0; i + 1 < n; ++i) {
      const std::uint32_t a = j * n + i;
      m.triangles.push_back({a, a + 1, a + n + 1});
      m.triangles.push_back({a, a + n + 1, a + n});
    }
  return m;
}

/// Bitwise equality of doubles: distinguishes -0 from +0, as exact round trips must keep them.
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
inline bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline ::testing::AssertionResult same_points(const SurfaceMesh& a, const SurfaceMesh& b) {
  if (a.points.size() != b.points.size())
    return ::testing::AssertionFailure() << "point counts " << a.points.size() << " vs " << b.points.size();
  for (std::size_t i = 0; i < a.points.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k)
      if (!same_bits(a.points[i][k], b.points[i][k]))
        return ::testing::AssertionFailure() << "point " << i << " coordinate " << k << ": " << a.points[i][k] << " vs "
                                             << b.points[i][k];
  return ::testing::AssertionSuccess();
}

inline ::testing::AssertionResult same_normals(const SurfaceMesh& a, const SurfaceMesh& b) {
  if (a.normals.size() != b.normals.size())
    return ::testing::AssertionFailure() << "normal counts " << a.normals.size() << " vs " << b.normals.size();
  for (std::size_t i = 0; i < a.normals.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k)
      if (!same_bits(a.normals[i][k], b.normals[i][k]))
        return ::testing::AssertionFailure() << "normal " << i << " component " << k << ": " << a.normals[i][k]
                                             << " vs " << b.normals[i][k];
  return ::testing::AssertionSuccess();
}

/// Runs `f`, expecting FormatError with every fragment in its message.
template <class F>
::testing::AssertionResult throws_format_error(F&& f, std::initializer_list<std::string_view> fragments) {
  try {
    f();
  } catch (const FormatError& e) {
    const std::string msg = e.what();
    for (std::string_view frag : fragments)
      if (msg.find(frag) == std::string::npos)
        return ::testing::AssertionFailure() << "message '" << msg << "' lacks '" << frag << "'";
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-FormatError: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace snapmc::formats::test
