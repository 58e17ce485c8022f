// Writes a big generated test volume as raw uint8 + a detached NRRD header, plane by plane (never
// the whole volume in memory): a smooth analytic field with real structure, a gyroid whose period
// drifts across the domain, crossed by a few tubes and blobs, quantised to 0..255 around 128.
//
//   bench_big_volume NX NY NZ OUT.nhdr [PERIOD]
//
// The field is a function of the global (i, j, k) only, so any sub-grid of a bigger one has the
// same values where they overlap, and a small volume of the same field is a fair in-memory peer.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

namespace {

double field(double x, double y, double z, double period) {
  const double twopi = 6.283185307179586;
  // the period drifts by a factor 1.6 along x: cells of many sizes in one volume
  const double s = twopi / (period * (1.0 + 0.6 * std::sin(x / (7.0 * period))));
  const double gyroid = std::sin(s * x) * std::cos(s * y) + std::sin(s * y) * std::cos(s * z) + std::sin(s * z) * std::cos(s * x);
  // a tube along z and a blob, wider than the gyroid's walls
  const double tube = std::exp(-((x - 3.1 * period) * (x - 3.1 * period) + (y - 2.3 * period) * (y - 2.3 * period)) /
                               (0.5 * period * period));
  const double bz = z - 1.7 * period;
  const double blob = std::exp(-((x - 5.2 * period) * (x - 5.2 * period) + (y - 4.4 * period) * (y - 4.4 * period) + bz * bz) /
                               (0.8 * period * period));
  return gyroid + 2.5 * tube - 2.0 * blob;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s NX NY NZ OUT.nhdr [PERIOD=160]\n", argv[0]);
    return 2;
  }
  const std::int64_t nx = std::atoll(argv[1]), ny = std::atoll(argv[2]), nz = std::atoll(argv[3]);
  const std::filesystem::path nhdr = argv[4];
  const double period = argc > 5 ? std::atof(argv[5]) : 160.0;
  std::filesystem::path raw = nhdr;
  raw.replace_extension(".raw");
  {
    std::ofstream h(nhdr);
    h << "NRRD0004\n# bench/big/make_volume.cpp: gyroid (period " << period << ", drifting) + tube + blob\n"
      << "type: uint8\ndimension: 3\nsizes: " << nx << " " << ny << " " << nz << "\nspacings: 1 1 1\n"
      << "encoding: raw\ndata file: " << raw.filename().string() << "\n";
  }
  std::ofstream out(raw, std::ios::binary);
  std::vector<std::uint8_t> plane(static_cast<std::size_t>(nx * ny));
  for (std::int64_t k = 0; k < nz; ++k) {
    tbb::parallel_for(std::int64_t{0}, ny, [&](std::int64_t j) {
      for (std::int64_t i = 0; i < nx; ++i) {
        const double v = 128.0 + 60.0 * field(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k), period);
        plane[static_cast<std::size_t>(i + nx * j)] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
      }
    });
    out.write(reinterpret_cast<const char*>(plane.data()), static_cast<std::streamsize>(plane.size()));
  }
  out.close();
  if (!out) {
    std::fprintf(stderr, "%s: write failed\n", raw.c_str());
    return 1;
  }
  return 0;
}
