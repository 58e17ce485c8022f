// open_volume_stream on bad input: truncated files in every format (at open where the size is
// knowable, at the read otherwise), gzip cut in the middle, bad ranges, missing fields, and the
// encodings that cannot be streamed.

#include <gtest/gtest.h>

#include <stdexcept>

#include "stream_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using namespace snapmc::formats;
using namespace snapmc::test;

namespace {

const std::string kData16 = values_bytes(ScalarType::Int16, kPoints, false, 21);

std::string cut(const std::string& s, std::size_t drop) { return s.substr(0, s.size() - drop); }

/// Opens `p` and reads all planes; the FormatError (if any) must name `parts`.
void expect_read_error(const fs::path& p, std::initializer_list<std::string> parts) {
  expect_error([&] {
    const auto s = open_volume_stream(p);
    (void)read_all(*s, 2);
  }, parts);
}

// ---- truncated files -------------------------------------------------------------------------

TEST(StreamTruncated, RawFailsAtOpen) {
  const fs::path dir = scratch_dir();
  const fs::path p = dir / "t_7x5x9_int16.raw";
  write_file(p, cut(kData16, 1));
  expect_error([&] { (void)open_volume_stream(p); }, {p.string(), "truncated"});
  write_file(p, kData16 + "x");
  expect_error([&] { (void)open_volume_stream(p); }, {p.string(), "too large"});
}

TEST(StreamTruncated, NrrdRawFailsAtOpen) {
  const fs::path dir = scratch_dir();
  write_file(dir / "a.nrrd", nrrd_header(ScalarType::Int16, "raw", false, "", true) + cut(kData16, 70));
  expect_error([&] { (void)open_volume_stream(dir / "a.nrrd"); }, {"a.nrrd", "truncated"});
  write_file(dir / "d.raw", cut(kData16, 3));
  write_file(dir / "d.nhdr", nrrd_header(ScalarType::Int16, "raw", false, "data file: d.raw\n", false));
  expect_error([&] { (void)open_volume_stream(dir / "d.nhdr"); }, {"d.nhdr", "truncated"});
  // One file of a LIST short (another one long, so the total is right): found at open too.
  std::string list = "data file: LIST 2\n";
  for (int k = 0; k < 9; ++k) {
    const std::string name = "p" + std::to_string(k).append(".raw");  // (GCC 12 -Wrestrict on a + b + c)
    write_file(dir / name, kData16.substr(static_cast<std::size_t>(k) * 70, 70) + (k == 7 ? "x" : ""));
    if (k == 6) write_file(dir / name, kData16.substr(static_cast<std::size_t>(k) * 70, 69));
    list += name + "\n";
  }
  write_file(dir / "l.nhdr", nrrd_header(ScalarType::Int16, "raw", false, list, false));
  expect_error([&] { (void)open_volume_stream(dir / "l.nhdr"); }, {"p6.raw", "truncated"});
}

TEST(StreamTruncated, NrrdGzipCutInTheMiddleFailsAtTheRead) {
  const fs::path dir = scratch_dir();
  const std::string gz = gzip(kData16);
  write_file(dir / "g.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + gz.substr(0, gz.size() / 2));
  const auto s = open_volume_stream(dir / "g.nrrd");  // compressed: the size is not knowable here
  std::vector<std::byte> plane(70);
  s->read_planes(0, 1, plane);  // the first plane is there
  expect_error([&] {
    for (std::int64_t k = 1; k < 9; ++k) s->read_planes(k, k + 1, plane);
  }, {"g.nrrd", "truncated"});
  // Once failed, the stream refuses to go on.
  expect_error([&] { s->read_planes(8, 9, plane); }, {"g.nrrd", "earlier read"});
  // A detached gzip file: the error names it.
  write_file(dir / "d.gz", gz.substr(0, gz.size() - 20));
  write_file(dir / "d.nhdr", nrrd_header(ScalarType::Int16, "gzip", false, "data file: d.gz\n", false));
  expect_read_error(dir / "d.nhdr", {"d.gz", "truncated"});
}

TEST(StreamTruncated, NrrdGzipTooShortOrTooLongOrCorrupt) {
  const fs::path dir = scratch_dir();
  write_file(dir / "short.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + gzip(cut(kData16, 2)));
  expect_read_error(dir / "short.nrrd", {"short.nrrd", "too short"});
  write_file(dir / "long.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + gzip(kData16 + "xx"));
  expect_read_error(dir / "long.nrrd", {"long.nrrd", "more than"});
  std::string bad = gzip(kData16);
  for (std::size_t i = 20; i < bad.size() - 10; i += 7) bad[i] = static_cast<char>(bad[i] ^ 0x5a);
  write_file(dir / "bad.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + bad);
  expect_read_error(dir / "bad.nrrd", {"bad.nrrd", "gzip"});
  // Concatenated members are one stream, as for read_volume.
  write_file(dir / "two.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + gzip(kData16.substr(0, 100)) +
                                   gzip(kData16.substr(100)));
  EXPECT_EQ(read_all(*open_volume_stream(dir / "two.nrrd"), 4), kData16);
}

TEST(StreamTruncated, VtkLegacyFailsAtOpen) {
  const fs::path dir = scratch_dir();
  const std::string full = vtk_structured_points(ScalarType::Int16);
  write_file(dir / "sp.vtk", cut(full, 100));  // inside the cell array, after every point array
  expect_error([&] { (void)open_volume_stream(dir / "sp.vtk"); }, {"sp.vtk", "truncated"});
  write_file(dir / "sp.vtk", full.substr(0, full.find("SCALARS dens") + 200));  // inside the taken one
  expect_error([&] { (void)open_volume_stream(dir / "sp.vtk", {}, "dens"); }, {"sp.vtk", "dens", "truncated"});
}

TEST(StreamTruncated, VtiFailsAtOpen) {
  const fs::path dir = scratch_dir();
  for (const bool zlib : {false, true}) {
    const std::string full = vti_appended(ScalarType::Int16, zlib, false, false);
    write_file(dir / "t.vti", cut(full, 60));
    expect_error([&] { (void)open_volume_stream(dir / "t.vti"); }, {"t.vti", "DataArray 'b'", zlib ? "truncated" : "shorter"});
  }
}

TEST(StreamTruncated, VtiBase64FailsAtOpenOrAtTheRead) {
  const fs::path dir = scratch_dir();
  for (const bool zlib : {false, true}) {
    const std::string full = vti_appended(ScalarType::Int16, zlib, false, false, 64, true);
    const std::size_t end = full.find("\n  </AppendedData>");
    write_file(dir / "t.vti", full.substr(0, end - 40) + full.substr(end));  // the last 30 bytes of 'b' missing
    expect_read_error(dir / "t.vti", {"t.vti", "DataArray 'b'"});
    std::string bad = full;
    bad[end - 100] = '#';
    write_file(dir / "bad.vti", bad);
    expect_read_error(dir / "bad.vti", {"bad.vti", "DataArray 'b'", "base64"});
  }
}

TEST(StreamTruncated, VtiCorruptBlockFailsAtTheRead) {
  const fs::path dir = scratch_dir();
  std::string s = vti_appended(ScalarType::Int16, true, false, false, 64);
  s[s.size() - 60] = static_cast<char>(s[s.size() - 60] ^ 0x77);  // inside b's last blocks
  write_file(dir / "c.vti", s);
  expect_read_error(dir / "c.vti", {"c.vti", "DataArray 'b'", "zlib block"});
}

// ---- requests --------------------------------------------------------------------------------

TEST(StreamRanges, OutOfOrderOutOfRangeAndWrongBuffer) {
  const fs::path dir = scratch_dir();
  write_file(dir / "r_7x5x9_int16.raw", kData16);
  write_file(dir / "g.nrrd", nrrd_header(ScalarType::Int16, "gzip", false, "", true) + gzip(kData16));
  for (const char* name : {"r_7x5x9_int16.raw", "g.nrrd"}) {
    const auto s = open_volume_stream(dir / name);
    std::vector<std::byte> two(140), one(70);
    s->read_planes(2, 4, two);
    using IA = std::invalid_argument;
    expect_error<IA>([&] { s->read_planes(3, 4, one); }, {name, "forward", "ended at plane 4"});
    expect_error<IA>([&] { s->read_planes(8, 10, two); }, {name, "9 planes"});
    expect_error<IA>([&] { s->read_planes(6, 5, one); }, {name, "9 planes"});
    expect_error<IA>([&] { s->read_planes(-1, 0, one); }, {name, "9 planes"});
    expect_error<IA>([&] { s->read_planes(5, 6, two); }, {name, "dst holds 140 bytes", "need 70"});
    // A refused request leaves the stream where it was.
    s->read_planes(4, 4, std::span<std::byte>{});
    s->read_planes(4, 5, one);
    s->read_planes(6, 6, std::span<std::byte>{});  // an empty call counts for the order too
    expect_error<IA>([&] { s->read_planes(5, 6, one); }, {name, "forward", "ended at plane 6"});
    EXPECT_EQ(std::memcmp(one.data(), kData16.data() + 4 * 70, 70), 0) << name;
    s->read_planes(8, 9, one);  // a forward skip
    EXPECT_EQ(std::memcmp(one.data(), kData16.data() + 8 * 70, 70), 0) << name;
  }
}

// ---- fields ----------------------------------------------------------------------------------

TEST(StreamFields, MissingFieldIsNamedAsReadVolumeNamesIt) {
  const fs::path dir = scratch_dir();
  write_file(dir / "r_7x5x9_int16.raw", kData16);
  write_file(dir / "n.nrrd", nrrd_header(ScalarType::Int16, "raw", false, "content: dens\n", true) + kData16);
  write_file(dir / "sp.vtk", vtk_structured_points(ScalarType::Int16));
  write_file(dir / "i.vti", vti_appended(ScalarType::Int16, false, false, false));
  for (const char* name : {"r_7x5x9_int16.raw", "n.nrrd", "sp.vtk", "i.vti"}) {
    std::string whole;
    try {
      (void)read_volume(dir / name, {}, "nope");
    } catch (const FormatError& e) {
      whole = e.what();
    }
    ASSERT_FALSE(whole.empty()) << name;
    expect_error([&] { (void)open_volume_stream(dir / name, {}, "nope"); }, {whole});
    expect_error([&] { (void)open_volume_stream(dir / name, {}, "nope"); }, {name, "'nope'"});
  }
  // What the file has is listed; a vector array is refused by name.
  expect_error([&] { (void)open_volume_stream(dir / "sp.vtk", {}, "nope"); }, {"dens", "other", "ids"});
  expect_error([&] { (void)open_volume_stream(dir / "i.vti", {}, "vec"); }, {"i.vti", "'vec'", "3 components"});
  expect_error([&] { (void)open_volume_stream(dir / "sp.vtk", {}, "vel"); }, {"sp.vtk", "'vel'", "3 components"});
}

TEST(StreamFields, UnknownExtension) {
  expect_error([&] { (void)open_volume_stream("x.mha"); }, {"x.mha", "unknown volume extension", ".vti"});
}

// ---- encodings that cannot be streamed ------------------------------------------------------

TEST(StreamNotStreamable, TextEncodingsAndLayoutsSayWhatToDo) {
  const fs::path dir = scratch_dir();
  std::string text;
  for (std::size_t i = 0; i < kPoints; ++i) text += std::to_string(i % 100) + " ";
  write_file(dir / "a.nrrd", nrrd_header(ScalarType::UInt8, "ascii", false, "", true) + text);
  write_file(dir / "ascii.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 7 5 9\n"
                                "POINT_DATA 315\nSCALARS s unsigned_char 1\nLOOKUP_TABLE default\n" + text + "\n");
  std::string hex;
  for (std::size_t i = 0; i < kPoints; ++i) hex += "0a";
  write_file(dir / "h.nrrd", nrrd_header(ScalarType::UInt8, "hex", false, "", true) + hex);
  write_file(dir / "zflip.nrrd", nrrd_header(ScalarType::Int16, "gzip", false,
                                             "space directions: (0.5,0,0) (0,1,0) (0,0,-2)\n", true) + gzip(kData16));
  for (const char* name : {"a.nrrd", "ascii.vtk", "h.nrrd", "zflip.nrrd"}) {
    EXPECT_NO_THROW((void)read_volume(dir / name)) << name;  // valid files...
    expect_error<NotStreamable>([&] { (void)open_volume_stream(dir / name); }, {name, "read_volume"});  // ...not streamable
  }
  // Several pieces.
  std::string two = vti_appended(ScalarType::Int16, false, false, false);
  const std::size_t piece = two.find("    <Piece");
  const std::size_t end = two.find("</Piece>") + 9;
  two.insert(end, two.substr(piece, end - piece));
  write_file(dir / "two.vti", two);
  expect_error<NotStreamable>([&] { (void)open_volume_stream(dir / "two.vti"); }, {"two.vti", "2 pieces"});
}

}  // namespace
