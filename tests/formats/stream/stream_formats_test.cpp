// open_volume_stream against read_volume: for every format, encoding, type and byte order, any
// forward chunking of read_planes gives exactly the bytes of the whole-file reader.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <sys/stat.h>

#include "stream_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using namespace snapmc::formats;
using namespace snapmc::test;

namespace {

static_assert(std::endian::native == std::endian::little, "values_bytes writes 'big' by reversing native bytes");

struct Case {
  ScalarType type;
  bool big;
};

std::string case_name(const ::testing::TestParamInfo<Case>& i) {
  return std::string(scalar_type_name(i.param.type)) + (i.param.big ? "_big" : "_little");
}

/// Every run compares the whole volume at least twice (at once, plane by plane).
void expect_compared(const fs::path& p, const RawOptions& raw = {}, const std::string& field = {}) {
  EXPECT_GE(expect_streams_like_read_volume(p, raw, field), 2 * kDims[2]) << p;
}

class StreamFormats : public ::testing::TestWithParam<Case> {};

TEST_P(StreamFormats, RawWithAndWithoutHeader) {
  const auto [t, big] = GetParam();
  const fs::path dir = scratch_dir();
  const std::string data = values_bytes(t, kPoints, big, 11);
  const fs::path p = dir / ("v_7x5x9_" + std::string(scalar_type_name(t)) + ".raw");
  write_file(p, data);
  RawOptions o;
  o.endian = big ? Endian::Big : Endian::Little;
  o.spacing = {0.5, 1, 2};
  expect_compared(p, o);
  write_file(dir / "h.raw", std::string(13, 'H') + data);
  o.dims = kDims;
  o.type = t;
  o.header_bytes = 13;
  expect_compared(dir / "h.raw", o);
}

TEST_P(StreamFormats, NrrdAttachedRawAndGzip) {
  const auto [t, big] = GetParam();
  const fs::path dir = scratch_dir();
  const std::string data = values_bytes(t, kPoints, big, 12);
  write_file(dir / "raw.nrrd", nrrd_header(t, "raw", big, "content: dens\n", true) + data);
  expect_compared(dir / "raw.nrrd");
  expect_compared(dir / "raw.nrrd", {}, "dens");
  write_file(dir / "gz.nrrd", nrrd_header(t, "gzip", big, "", true) + gzip(data));
  expect_compared(dir / "gz.nrrd");
}

TEST_P(StreamFormats, NrrdDetachedSkipsListsAndFlips) {
  const auto [t, big] = GetParam();
  const fs::path dir = scratch_dir();
  const std::string data = values_bytes(t, kPoints, big, 13);
  write_file(dir / "d.raw", "line one\nline two\nXYZ" + data);
  write_file(dir / "skips.nhdr", nrrd_header(t, "raw", big, "data file: d.raw\nline skip: 2\nbyte skip: 3\n", false));
  expect_compared(dir / "skips.nhdr");
  write_file(dir / "tail.raw", std::string(41, 't') + data);
  write_file(dir / "tail.nhdr", nrrd_header(t, "raw", big, "data file: tail.raw\nbyte skip: -1\n", false));
  expect_compared(dir / "tail.nhdr");
  write_file(dir / "d.gz", "skip me\n" + gzip("SKIP" + data));
  write_file(dir / "gz.nhdr", nrrd_header(t, "gz", big, "data file: d.gz\nline skip: 1\nbyte skip: 4\n", false));
  expect_compared(dir / "gz.nhdr");
  // Negative directions: x, y, z reversed for raw data, x and y for gzip (z needs backwards).
  const std::string dirs = "space: right-anterior-superior\nspace directions: (-0.5,0,0) (0,-1,0) (0,0,-2)\n";
  write_file(dir / "flip.nrrd", nrrd_header(t, "raw", big, dirs, true) + data);
  expect_compared(dir / "flip.nrrd");
  const std::string dirs_xy = "space: right-anterior-superior\nspace directions: (-0.5,0,0) (0,-1,0) (0,0,2)\n";
  write_file(dir / "flipxy.nrrd", nrrd_header(t, "gzip", big, dirs_xy, true) + gzip(data));
  expect_compared(dir / "flipxy.nrrd");
}

TEST_P(StreamFormats, NrrdManyDataFiles) {
  const auto [t, big] = GetParam();
  const fs::path dir = scratch_dir();
  const std::string data = values_bytes(t, kPoints, big, 14);
  const std::size_t ts = static_cast<std::size_t>(scalar_type_size(t));
  // One row per file (sub-dimension 1): segments end inside planes.
  std::string list = "data file: LIST 1\n";
  for (std::size_t r = 0; r < 5 * 9; ++r) {
    const std::string name = "row" + std::to_string(r) + ".raw";
    write_file(dir / name, data.substr(r * 7 * ts, 7 * ts));
    write_file(dir / (name + ".gz"), gzip(data.substr(r * 7 * ts, 7 * ts)));
    list += name + "\n";
  }
  write_file(dir / "rows.nhdr", nrrd_header(t, "raw", big, list, false));
  expect_compared(dir / "rows.nhdr");
  std::string gzlist = "data file: LIST 1\n";
  for (std::size_t r = 0; r < 5 * 9; ++r) gzlist += "row" + std::to_string(r) + ".raw.gz\n";
  write_file(dir / "rows_gz.nhdr", nrrd_header(t, "gzip", big, gzlist, false));
  expect_compared(dir / "rows_gz.nhdr");
  // One plane per file (sub-dimension 2), by a numbered pattern.
  for (int f = 0; f < 9; ++f)
    write_file(dir / ("slab0" + std::to_string(f) + ".raw"), data.substr(static_cast<std::size_t>(f) * 35 * ts, 35 * ts));
  write_file(dir / "pat.nhdr", nrrd_header(t, "raw", big, "data file: slab%02d.raw 0 8 1 2\n", false));
  expect_compared(dir / "pat.nhdr");
}

TEST_P(StreamFormats, VtkLegacyBinaryEveryArray) {
  const auto [t, big] = GetParam();
  if (!big) GTEST_SKIP() << "VTK legacy binary data is always big-endian";
  const fs::path dir = scratch_dir();
  write_file(dir / "sp.vtk", vtk_structured_points(t));
  expect_compared(dir / "sp.vtk");  // default: the first SCALARS, after a one-component FIELD array
  expect_compared(dir / "sp.vtk", {}, "dens");
  expect_compared(dir / "sp.vtk", {}, "ids");
  expect_compared(dir / "sp.vtk", {}, "other");
  EXPECT_EQ(open_volume_stream(dir / "sp.vtk")->info().field_name, "dens");
}

TEST_P(StreamFormats, VtiAppendedRawAndZlib) {
  const auto [t, big] = GetParam();
  const fs::path dir = scratch_dir();
  for (const bool u64 : {false, true}) {
    const std::string tag = u64 ? "64" : "32";
    write_file(dir / ("raw" + tag + ".vti"), vti_appended(t, false, u64, big));
    expect_compared(dir / ("raw" + tag + ".vti"));
    // Blocks of 64 bytes straddle planes; 1 MiB: one partial block for the whole array.
    for (const std::size_t block : {std::size_t{64}, std::size_t{1} << 20}) {
      const fs::path p = dir / ("z" + tag + "_" + std::to_string(block) + ".vti");
      write_file(p, vti_appended(t, true, u64, big, block));
      expect_compared(p);
      expect_compared(p, {}, "b");
    }
  }
  // Base64 appended data, decoded forward.
  for (const bool zlib : {false, true}) {
    const fs::path p = dir / (zlib ? "b64z.vti" : "b64.vti");
    write_file(p, vti_appended(t, zlib, zlib, big, 64, true));
    expect_compared(p);
    if (zlib) {
      write_file(p, vti_appended(t, zlib, false, big, 1000, true));
      expect_compared(p);
    }
  }
  // A full last block (the header's last size 0): 35 points, 70 or more bytes a plane.
  const std::size_t pb = 35 * static_cast<std::size_t>(scalar_type_size(t));
  write_file(dir / "full.vti", vti_appended(t, true, false, big, pb));
  expect_compared(dir / "full.vti");
}

INSTANTIATE_TEST_SUITE_P(Types, StreamFormats,
                         ::testing::Values(Case{ScalarType::UInt8, false}, Case{ScalarType::Int8, true},
                                           Case{ScalarType::Int16, false}, Case{ScalarType::Int16, true},
                                           Case{ScalarType::UInt16, false}, Case{ScalarType::UInt16, true},
                                           Case{ScalarType::Int32, true}, Case{ScalarType::UInt64, false},
                                           Case{ScalarType::Float32, false}, Case{ScalarType::Float32, true},
                                           Case{ScalarType::Float64, false}, Case{ScalarType::Float64, true},
                                           Case{ScalarType::UInt8, true}),
                         case_name);

// ---- only the header is read ------------------------------------------------------------------

/// `head` followed by zeros up to `size` bytes, as a sparse file (false if the file system
/// stores the zeros: the test is then skipped rather than write gigabytes).
bool write_sparse(const fs::path& p, const std::string& head, std::uintmax_t size) {
  write_file(p, head);
  fs::resize_file(p, size);
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && static_cast<std::uintmax_t>(st.st_blocks) * 512 < (std::uintmax_t{1} << 30);
}

// 4096 x 4096 x 512 uint16 = 16 GiB of (sparse) zeros: opening reads the header only and a
// read the planes it asks for, so the last planes come back at once and without the memory of
// the volume (a whole-volume read would need 16 GiB).
TEST(StreamHuge, SixteenGibibyteFilesOpenAndReadTheirLastPlanes) {
  const fs::path dir = scratch_dir();
  const std::uintmax_t data = std::uintmax_t{4096} * 4096 * 512 * 2;
  const std::string nhdr = "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 4096 4096 512\nendian: big\nencoding: raw\n\n";
  const std::string vtk = "# vtk DataFile Version 3.0\nhuge\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4096 4096 512\n"
                          "POINT_DATA 8589934592\nSCALARS z unsigned_short 1\nLOOKUP_TABLE default\n";
  const std::string vti_head = "<VTKFile type=\"ImageData\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
                               "<ImageData WholeExtent=\"0 4095 0 4095 0 511\"><Piece Extent=\"0 4095 0 4095 0 511\">"
                               "<PointData><DataArray type=\"UInt16\" Name=\"z\" format=\"appended\" offset=\"0\"/>"
                               "</PointData></Piece></ImageData>\n<AppendedData encoding=\"raw\">_";
  const struct {
    const char* name;
    std::string head;
  } files[] = {{"h_4096x4096x512_uint16.raw", ""}, {"h.nrrd", nhdr}, {"h.vtk", vtk},
               {"h.vti", vti_head + header_word(data, true, false)}};
  for (const auto& f : files) {
    if (!write_sparse(dir / f.name, f.head, f.head.size() + data)) GTEST_SKIP() << "no sparse files here";
    const auto s = open_volume_stream(dir / f.name);
    ASSERT_EQ(s->info().num_points(), std::int64_t{4096} * 4096 * 512) << f.name;
    std::vector<std::byte> planes(2 * static_cast<std::size_t>(s->info().plane_bytes()), std::byte{1});
    s->read_planes(510, 512, planes);
    EXPECT_TRUE(std::all_of(planes.begin(), planes.end(), [](std::byte b) { return b == std::byte{0}; })) << f.name;
    fs::remove(dir / f.name);
  }
  fs::remove_all(dir);
}

// ---- the project's small data ----------------------------------------------------------------

const fs::path kData = fs::path(SNAPMC_TEST_DATA);

TEST(StreamData, VolumesAndTheirDetachedHeaders) {
  for (const char* name : {"fuel_64x64x64_uint8", "marschner_lobb_41x41x41_float32", "marschner_lobb_41x41x41_uint8",
                           "silicium_98x34x34_uint8"}) {
    expect_compared(kData / "volumes" / (std::string(name) + ".nhdr"));
    expect_compared(kData / "volumes" / (std::string(name) + ".raw"));
  }
}

TEST(StreamData, VtkWrittenVtiAppendedRaw) {
  // Written by VTK 9.1: 5x4x3 with Int16 'density' and Float64 'grad'.
  for (const char* name : {"vti_appended_raw_u64.vti", "vti_appended_raw_zlib_be.vti", "vti_appended_raw_be_u32.vti",
                           "vti_appended_b64_zlib_u32.vti"}) {
    EXPECT_GE(expect_streams_like_read_volume(kData / "formats_xml" / name, {}, "density"), 6) << name;
    EXPECT_GE(expect_streams_like_read_volume(kData / "formats_xml" / name), 6) << name;
  }
}

TEST(StreamData, VtkWrittenInlineIsNotStreamable) {
  for (const char* name : {"vti_ascii.vti", "vti_binary_u32.vti", "vti_binary_u64_zlib.vti"})
    expect_error<NotStreamable>([&] { (void)open_volume_stream(kData / "formats_xml" / name, {}, "density"); },
                                {name, "cannot be streamed", "read_volume"});
}

}  // namespace
