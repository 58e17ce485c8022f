#pragma once
// Internal: what the VTK XML readers (ImageData, UnstructuredGrid, PolyData) share — loading a
// file with its appended section split off, attribute access with file-naming errors, and
// DataArray decoding in every VTK encoding (ascii; inline base64; appended raw or base64; each
// optionally zlib-compressed in VTK's block layout; UInt32 or UInt64 headers; either byte order).
// Also small ScalarArray helpers used by the raw and NRRD readers.

#include <boost/property_tree/ptree.hpp>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <snapmc/core/volume.hpp>

#include "base64.hpp"

namespace snapmc::formats::detail {

using XmlNode = boost::property_tree::ptree;

// ---- ScalarArray helpers -------------------------------------------------------------------

/// A vector of `n` zero values of type `t`.
[[nodiscard]] ScalarArray make_scalar_array(ScalarType t, std::size_t n);
/// First byte of the array's storage, and its size in bytes.
[[nodiscard]] std::uint8_t* scalar_bytes(ScalarArray& a);
[[nodiscard]] std::size_t scalar_byte_size(const ScalarArray& a);
[[nodiscard]] std::size_t scalar_count(const ScalarArray& a);
/// Reverses the bytes of every element (no-op for 1-byte types).
void byte_swap(ScalarArray& a);
/// Swaps when the data's byte order differs from the machine's.
void to_native(ScalarArray& a, bool data_big_endian);
/// Parses whitespace-separated numbers into `a` (already sized); returns the index of the first
/// token that is not a number of that type (or is missing), or -1 when all parse and nothing
/// but whitespace follows. `extra` is set when tokens remain after the last element.
std::int64_t parse_ascii_values(std::string_view text, ScalarArray& a, bool& extra);

// ---- VTK XML files ---------------------------------------------------------------------------

struct VtkXmlFile {
  std::string file;          ///< path, for messages
  std::string content;       ///< the whole file
  XmlNode root;              ///< the <VTKFile> element
  std::size_t appended = std::string::npos;  ///< first byte after the '_' of <AppendedData>
  bool appended_raw = true;  ///< encoding="raw" (else base64)
  bool big_endian = false;
  bool header64 = false;     ///< header_type="UInt64"
  bool zlib = false;         ///< compressor="vtkZLibDataCompressor"
};

/// Reads and parses `path`; checks VTKFile type == `expected_type`. FormatError on failure.
[[nodiscard]] VtkXmlFile load_vtk_xml(const std::filesystem::path& path, std::string_view expected_type);

/// The same, reading only the file's XML (up to the first byte of its appended data): streams
/// read the appended data where they need it. f.appended is then the file offset of that data.
[[nodiscard]] VtkXmlFile load_vtk_xml_header(const std::filesystem::path& path, std::string_view expected_type);

[[nodiscard]] std::optional<std::string> attribute(const XmlNode& node, const char* name);
/// Child elements with tag `tag`, in file order.
[[nodiscard]] std::vector<const XmlNode*> children(const XmlNode& node, std::string_view tag);
/// The one child `tag`, or nullptr.
[[nodiscard]] const XmlNode* child(const XmlNode& node, std::string_view tag);
/// Attribute parsed as exactly `count` numbers (count < 0: any); FormatError naming element/attribute.
[[nodiscard]] std::vector<double> number_list_attribute(const VtkXmlFile& f, const XmlNode& node, const char* name,
                                                        int count, std::string_view where);
[[nodiscard]] std::int64_t int_attribute(const VtkXmlFile& f, const XmlNode& node, const char* name,
                                         std::string_view where);

[[nodiscard]] std::optional<ScalarType> vtk_type_from_name(std::string_view name);
[[nodiscard]] std::string_view vtk_type_name(ScalarType t);

struct DataArray {
  std::string name;
  int components = 1;
  ScalarArray values;  ///< tuples * components values, native byte order, in the file's type
  [[nodiscard]] std::size_t num_tuples() const { return scalar_count(values) / static_cast<std::size_t>(components); }
};

/// Decodes a <DataArray>. `expected_tuples` >= 0 is checked against the data; < 0 takes the count
/// from the data. `where` names its place (e.g. "Piece 0 PointData") in messages.
[[nodiscard]] DataArray decode_data_array(const VtkXmlFile& f, const XmlNode& array, std::int64_t expected_tuples,
                                          std::string_view where);

/// The <DataArray> child of `parent` whose Name is `name`, or nullptr.
[[nodiscard]] const XmlNode* find_data_array(const XmlNode& parent, std::string_view name);

/// The block layout of a vtkZLibDataCompressor array, checked.
struct ZlibBlocks {
  std::uint64_t block = 0;      ///< decoded size of every block but the last
  std::uint64_t last_size = 0;  ///< decoded size of the last block
  std::uint64_t total = 0;      ///< decoded bytes
  std::uint64_t csum = 0;       ///< compressed bytes
  std::vector<std::uint64_t> csize;  ///< compressed size of each block
  [[nodiscard]] std::uint64_t block_size(std::size_t b) const { return b + 1 == csize.size() ? last_size : block; }
};
/// Decompresses block `b` (z.csize[b] bytes at src) into dst (z.block_size(b) bytes); FormatError
/// naming `ctx` if it does not give exactly that many.
void uncompress_block(const std::string& ctx, const ZlibBlocks& z, std::size_t b, const std::uint8_t* src,
                      std::uint8_t* dst);

class InputFile;

/// Where an appended <DataArray>'s values are in the file, every rule of decode_data_array
/// checked (sizes against the head and the file) but no value read. Inline data throws
/// NotStreamable.
struct AppendedArray {
  std::string ctx;  ///< "<file>: <where> DataArray '<name>'", for messages
  ScalarType type = ScalarType::UInt8;
  int components = 1;
  std::string name;
  std::uint64_t data_offset = 0;  ///< raw: file offset of the values (uncompressed) or first block
  std::uint64_t nbytes = 0;       ///< decoded bytes
  std::optional<ZlibBlocks> zlib;
  std::optional<Base64Reader> base64;  ///< base64: the reader just after the header words
};
/// `mapped`: the whole file (its mapping) when the appended data is base64, else unused.
[[nodiscard]] AppendedArray locate_appended_array(const VtkXmlFile& f, const XmlNode& array,
                                                  std::int64_t expected_tuples, std::string_view where,
                                                  const InputFile& file, std::string_view mapped);

[[nodiscard]] std::vector<double> to_doubles(const ScalarArray& a);
/// Integer arrays only (FormatError naming `what` for floating-point or out-of-range values).
[[nodiscard]] std::vector<std::int64_t> to_int64s(const ScalarArray& a, const std::string& what);

}  // namespace snapmc::formats::detail
