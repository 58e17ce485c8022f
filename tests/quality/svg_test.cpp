#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <snapmc/quality/histogram_svg.hpp>

#include "test_meshes.hpp"

using namespace snapmc;

TEST(HistogramSvg, TwoMeshes) {
  const auto q1 = quality::analyze(testmesh::sphere(1.0, 3));
  const auto q2 = quality::analyze(testmesh::cube());
  const std::vector<quality::NamedHistograms> h = {quality::named_histograms("Marching Cubes", q1),
                                                    quality::named_histograms("SnapMC γ=0.3 <&>", q2)};
  const std::string svg = quality::angle_histogram_svg(h);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("Marching Cubes"), std::string::npos);
  EXPECT_NE(svg.find("&lt;&amp;&gt;"), std::string::npos);  // escaped
  EXPECT_NE(svg.find("min angle (degrees)"), std::string::npos);
  EXPECT_NE(svg.find("max angle (degrees)"), std::string::npos);

  const auto dir = std::filesystem::temp_directory_path() / "snapmc_quality_svg_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "angles.svg";
  quality::write_angle_histogram_svg(path, h);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), svg);
  EXPECT_THROW(quality::write_angle_histogram_svg(dir / "no" / "such" / "dir.svg", h), std::runtime_error);
}
