// Headerless raw volumes: dims and type given, or read from the file name
// (`bonsai_256x256x256_uint8.raw`).

#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include <snapmc/formats/volume_io.hpp>

#include "detail/plane_stream.hpp"
#include "detail/vtk_xml.hpp"

namespace snapmc::formats {

namespace {

std::vector<std::string> name_tokens(const std::string& stem) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : stem) {
    if (c == '_' || c == '-' || c == '.' || c == ' ') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// "256x256x128" -> dims; nullopt for anything else.
std::optional<std::array<std::int64_t, 3>> parse_dims_token(const std::string& t) {
  std::array<std::int64_t, 3> d{};
  std::size_t p = 0;
  for (int a = 0; a < 3; ++a) {
    if (a > 0) {
      if (p >= t.size() || (t[p] != 'x' && t[p] != 'X')) return std::nullopt;
      ++p;
    }
    const std::size_t b = p;
    std::int64_t v = 0;
    while (p < t.size() && t[p] >= '0' && t[p] <= '9') {
      if (v > (std::numeric_limits<std::int64_t>::max() - 9) / 10) return std::nullopt;
      v = v * 10 + (t[p] - '0');
      ++p;
    }
    if (p == b) return std::nullopt;
    d[static_cast<std::size_t>(a)] = v;
  }
  if (p != t.size()) return std::nullopt;
  return d;
}

struct RawLayout {
  std::array<std::int64_t, 3> dims;
  ScalarType type;
  std::int64_t n;      // values
  std::int64_t bytes;  // of data, header excluded
};

// What a raw file holds, every rule of read_raw checked (file size included): the whole-file
// reader and the stream share it.
RawLayout raw_layout(const std::filesystem::path& path, const RawOptions& options) {
  const std::string file = path.string();
  auto dims = options.dims;
  auto type = options.type;
  if (!dims || !type) {
    for (const std::string& tok : name_tokens(path.stem().string())) {
      if (!dims)
        if (auto d = parse_dims_token(tok)) dims = d;
      if (!type) {
        // Only our own spellings here: a word like "short" in a file name is not a type.
        for (int t = 0; t < 10; ++t)
          if (tok == scalar_type_name(static_cast<ScalarType>(t))) type = static_cast<ScalarType>(t);
      }
    }
  }
  if (!dims)
    throw FormatError(fmt::format("{}: raw volume: dims not given and not in the file name (expected e.g. "
                                  "name_64x64x32_uint8.raw)", file));
  if (!type)
    throw FormatError(fmt::format("{}: raw volume: scalar type not given and not in the file name (one of int8 uint8 "
                                  "int16 uint16 int32 uint32 int64 uint64 float32 float64)", file));
  const auto d = *dims;
  for (int a = 0; a < 3; ++a)
    if (d[static_cast<std::size_t>(a)] <= 0)
      throw FormatError(fmt::format("{}: raw volume: dims {}x{}x{}: every dimension must be positive", file, d[0], d[1],
                                    d[2]));
  const std::int64_t tsize = scalar_type_size(*type);
  std::int64_t n = 0, bytes = 0, total = 0;
  if (__builtin_mul_overflow(d[0], d[1], &n) || __builtin_mul_overflow(n, d[2], &n) ||
      __builtin_mul_overflow(n, tsize, &bytes) || options.header_bytes < 0 ||
      __builtin_add_overflow(bytes, options.header_bytes, &total))
    throw FormatError(fmt::format("{}: raw volume: dims {}x{}x{} of {} overflow the size of a file", file, d[0], d[1],
                                  d[2], scalar_type_name(*type)));
  std::error_code ec;
  const auto fsize = std::filesystem::file_size(path, ec);
  if (ec) throw FormatError(fmt::format("{}: cannot read file size: {}", file, ec.message()));
  if (fsize != static_cast<std::uintmax_t>(total))
    throw FormatError(fmt::format("{}: raw volume: expected {} bytes ({}x{}x{} {} = {} bytes + {} header bytes), the "
                                  "file has {} ({})",
                                  file, total, d[0], d[1], d[2], scalar_type_name(*type), bytes, options.header_bytes,
                                  fsize, fsize < static_cast<std::uintmax_t>(total) ? "truncated" : "too large"));
  return RawLayout{d, *type, n, bytes};
}

}  // namespace

Volume read_raw(const std::filesystem::path& path, const RawOptions& options) {
  const std::string file = path.string();
  const RawLayout l = raw_layout(path, options);
  const std::int64_t n = l.n, bytes = l.bytes;
  Volume vol;
  vol.dims = l.dims;
  vol.spacing = options.spacing;
  vol.origin = options.origin;
  vol.values = detail::make_scalar_array(l.type, static_cast<std::size_t>(n));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(fmt::format("{}: cannot open file", file));
  in.seekg(options.header_bytes);
  in.read(reinterpret_cast<char*>(detail::scalar_bytes(vol.values)), bytes);
  if (in.gcount() != bytes) throw FormatError(fmt::format("{}: read error after {} of {} bytes", file, in.gcount(), bytes));
  detail::to_native(vol.values, options.endian == Endian::Big);
  return vol;
}


namespace {

// Planes [k0, k1) are one contiguous run of the file: one pread, a swap only for the other order.
class RawStream final : public detail::PlaneStream {
 public:
  RawStream(const std::filesystem::path& path, const RawOptions& o, const RawLayout& l)
      : PlaneStream(path.string(), VolumeInfo{l.dims, o.spacing, o.origin, l.type, {}}), in_(path),
        start_(static_cast<std::uint64_t>(o.header_bytes)), big_(o.endian == Endian::Big) {}

 private:
  void read(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) override {
    const auto pb = static_cast<std::uint64_t>(info_.plane_bytes());
    in_.read_exact(dst.data(), dst.size(), start_ + static_cast<std::uint64_t>(k0) * pb,
                   fmt::format("planes {}..{}", k0, k1 - 1));
    detail::to_host(dst, scalar_type_size(info_.type), big_);
  }

  detail::InputFile in_;
  std::uint64_t start_;
  bool big_;
};

}  // namespace

std::unique_ptr<PlaneSource> detail::open_raw_stream(const std::filesystem::path& path, const RawOptions& o) {
  return std::make_unique<RawStream>(path, o, raw_layout(path, o));
}

}  // namespace snapmc::formats
