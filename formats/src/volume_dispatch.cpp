// read_volume and open_volume_stream (by extension) and the scalar type names shared by every volume format.

#include <cctype>
#include <fmt/format.h>
#include <string>

#include <snapmc/formats/volume_io.hpp>
#include <snapmc/formats/volume_stream.hpp>

#include "detail/plane_stream.hpp"

namespace snapmc::formats {

std::optional<ScalarType> parse_scalar_type(std::string_view name) {
  // Lower case, single spaces, no "_t" suffix: "unsigned  Char", "uint8_t" -> "unsigned char", "uint8".
  std::string s;
  for (char c : name) {
    const char l = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (std::isspace(static_cast<unsigned char>(l))) {
      if (!s.empty() && s.back() != ' ') s += ' ';
    } else {
      s += l;
    }
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  if (s.size() > 2 && s.ends_with("_t")) s.resize(s.size() - 2);
  struct Name {
    std::string_view n;
    ScalarType t;
  };
  static constexpr Name names[] = {
      {"int8", ScalarType::Int8}, {"signed char", ScalarType::Int8},
      {"uint8", ScalarType::UInt8}, {"uchar", ScalarType::UInt8}, {"unsigned char", ScalarType::UInt8},
      {"int16", ScalarType::Int16}, {"short", ScalarType::Int16}, {"short int", ScalarType::Int16},
      {"signed short", ScalarType::Int16}, {"signed short int", ScalarType::Int16},
      {"uint16", ScalarType::UInt16}, {"ushort", ScalarType::UInt16}, {"unsigned short", ScalarType::UInt16},
      {"unsigned short int", ScalarType::UInt16},
      {"int32", ScalarType::Int32}, {"int", ScalarType::Int32}, {"signed int", ScalarType::Int32},
      {"uint32", ScalarType::UInt32}, {"uint", ScalarType::UInt32}, {"unsigned int", ScalarType::UInt32},
      {"int64", ScalarType::Int64}, {"longlong", ScalarType::Int64}, {"long long", ScalarType::Int64},
      {"long long int", ScalarType::Int64}, {"signed long long", ScalarType::Int64},
      {"signed long long int", ScalarType::Int64},
      {"uint64", ScalarType::UInt64}, {"ulonglong", ScalarType::UInt64}, {"unsigned long long", ScalarType::UInt64},
      {"unsigned long long int", ScalarType::UInt64},
      {"float32", ScalarType::Float32}, {"float", ScalarType::Float32},
      {"float64", ScalarType::Float64}, {"double", ScalarType::Float64},
  };
  for (const auto& n : names)
    if (n.n == s) return n.t;
  return std::nullopt;
}

namespace {

enum class VolumeKind { Raw, Nrrd, VtkLegacy, Vti };

// The one extension rule of read_volume and open_volume_stream.
VolumeKind volume_kind(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".raw") return VolumeKind::Raw;
  if (ext == ".nrrd" || ext == ".nhdr") return VolumeKind::Nrrd;
  if (ext == ".vtk") return VolumeKind::VtkLegacy;
  if (ext == ".vti") return VolumeKind::Vti;
  throw FormatError(fmt::format("{}: unknown volume extension '{}' (supported: .raw .nrrd .nhdr .vtk .vti)",
                                path.string(), ext));
}

// A raw or NRRD volume holds one scalar field: a `field` asked for is an error unless it names
// that one (NRRD: its "content"), never silently ignored.
void check_raw_field(const std::filesystem::path& path, const std::string& field) {
  if (!field.empty())
    throw FormatError(fmt::format("{}: no field named '{}': a raw volume has one unnamed scalar field", path.string(),
                                  field));
}

void check_nrrd_field(const std::filesystem::path& path, const std::string& field, const std::string& content) {
  if (!field.empty() && field != content)
    throw FormatError(fmt::format("{}: no field named '{}': a NRRD volume has one scalar field{}", path.string(), field,
                                  content.empty() ? std::string(", unnamed") : fmt::format(" (content '{}')", content)));
}

}  // namespace

Volume read_volume(const std::filesystem::path& path, const RawOptions& raw, const std::string& field) {
  switch (volume_kind(path)) {
    case VolumeKind::Raw:
      check_raw_field(path, field);
      return read_raw(path, raw);
    case VolumeKind::Nrrd: {
      Volume v = read_nrrd(path);
      check_nrrd_field(path, field, v.field_name);
      return v;
    }
    case VolumeKind::VtkLegacy: return read_vtk_structured_points(path, field);
    case VolumeKind::Vti: return read_vti(path, field);
  }
  return {};  // unreachable
}

std::unique_ptr<PlaneSource> open_volume_stream(const std::filesystem::path& path, const RawOptions& raw,
                                                const std::string& field) {
  switch (volume_kind(path)) {
    case VolumeKind::Raw:
      check_raw_field(path, field);
      return detail::open_raw_stream(path, raw);
    case VolumeKind::Nrrd: {
      auto s = detail::open_nrrd_stream(path);
      check_nrrd_field(path, field, s->info().field_name);
      return s;
    }
    case VolumeKind::VtkLegacy: return detail::open_vtk_structured_points_stream(path, field);
    case VolumeKind::Vti: return detail::open_vti_stream(path, field);
  }
  return {};  // unreachable
}

}  // namespace snapmc::formats
