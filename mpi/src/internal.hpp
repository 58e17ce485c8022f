#pragma once
// What the mpi module's files share (private): MPI helpers, spill files, and one rank's part of
// the surface between meshing and writing.

#include <array>
#include <cstring>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <mpi.h>

#include <snapmc/core/streams.hpp>
#include <snapmc/formats/surface_stream.hpp>
#include <snapmc/mesher/slabs.hpp>

namespace snapmc::mpi {

struct Ranks {
  int rank = 0, size = 1;
};
[[nodiscard]] Ranks ranks(MPI_Comm comm);

/// Sends `send` to rank `to` and returns what rank `from` sent (either may be MPI_PROC_NULL); any
/// size. Collective between the pair; never throws, so no rank skips it.
[[nodiscard]] std::vector<char> exchange(MPI_Comm comm, const std::vector<char>& send, int to, int from);
/// The sum of `mine` over the lower ranks (0 on rank 0).
[[nodiscard]] std::uint64_t exclusive_sum(MPI_Comm comm, std::uint64_t mine);
/// The sum of `mine` over all ranks.
[[nodiscard]] std::uint64_t total(MPI_Comm comm, std::uint64_t mine);
/// Rank 0's `s` on every rank.
[[nodiscard]] std::string broadcast_string(MPI_Comm comm, std::string s);

/// send[r] goes to rank r (send.size() == ranks); returns what every rank sent to this one
/// (recv[r] from rank r), any sizes. Collective, in P rounds of pairwise exchanges; never throws.
[[nodiscard]] std::vector<std::vector<char>> all_to_all(MPI_Comm comm, const std::vector<std::vector<char>>& send);

/// Plain records as bytes for all_to_all, and back.
template <class T>
void append_records(std::vector<char>& out, std::span<const T> records) {
  const auto* b = reinterpret_cast<const char*>(records.data());
  out.insert(out.end(), b, b + records.size_bytes());
}
template <class T>
[[nodiscard]] std::vector<T> records_of(const std::vector<char>& bytes) {
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

/// The home process of each global id: ranges between splitters from a regular sample of every
/// process's sorted ids (each process sends P-1 evenly spaced ones), so homes get similar
/// shares however the ids are spread. Home h holds the ids in [split[h-1], split[h]).
class Homes {
 public:
  /// Collective. `sorted_ids`: this process's ids, increasing.
  Homes(MPI_Comm comm, std::span<const std::int64_t> sorted_ids);
  [[nodiscard]] int of(std::int64_t id) const;

 private:
  std::vector<std::int64_t> split_;
};

/// A temporary file beside `near` (its name + `tag` + rank + a counter), appended to through a
/// buffer and read back at offsets; removed when destroyed.
class Spill {
 public:
  Spill(const std::filesystem::path& near, std::string_view tag, int rank);
  Spill(const Spill&) = delete;
  Spill& operator=(const Spill&) = delete;
  ~Spill();
  /// Appends `bytes` (buffered); std::runtime_error naming the file when a write fails.
  void append(std::string_view bytes);
  /// Everything appended so far, in bytes.
  [[nodiscard]] std::uint64_t size() const { return size_; }
  /// Reads `n` bytes at `offset` into `dst` (everything appended is readable).
  void read(std::uint64_t offset, std::size_t n, char* dst);

 private:
  void flush();
  std::filesystem::path path_;
  int fd_ = -1;
  std::string buf_;
  std::uint64_t size_ = 0, written_ = 0;
};

/// Bytes of one file section of one rank: a string, then (optionally) a spill's whole content.
struct Section {
  std::string head;
  Spill* tail = nullptr;
  [[nodiscard]] std::uint64_t size() const { return head.size() + (tail ? tail->size() : 0); }
};

/// Writes the file `path` collectively: section i of every rank, ranks in order, after all of
/// section i-1 (offsets from exclusive scans of the sizes). Every rank passes the same number of
/// sections. Collective, with its own agree steps; `shown` names the file in errors.
void write_sections(MPI_Comm comm, std::span<const Section> sections, const std::filesystem::path& path,
                    const std::filesystem::path& shown);

/// One rank's part of the surface, from its streamed range to the bytes of its file sections.
/// Vertex ids in the rank's own numbering: [0, bottom) its first plane's (shared with the rank
/// below), then its middle vertices, then [n - top, n) its last plane's (owned by the rank above).
class RankPart final : public SurfaceSink {
 public:
  RankPart(const formats::SurfaceEncoder& enc, const std::filesystem::path& near, int rank, std::int64_t first_plane,
           std::int64_t last_plane, const std::array<std::int64_t, 3>& dims);
  /// The keys of the next vertices call (StreamOptions::vertex_keys).
  void keys(std::span<const std::uint64_t> k);
  void vertices(std::span<const Point3> points, std::span<const std::array<float, 3>> normals) override;
  void triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) override;
  /// Steps 3-4 (collective, with its own agree steps: not inside one): joins the seams with the
  /// neighbours and numbers every vertex.
  void number(MPI_Comm comm);
  /// Step 5 (collective): encodes the triangles with their output ids and writes every rank's
  /// sections into `path` at their offsets; `shown` names the file in errors.
  void write(MPI_Comm comm, const std::filesystem::path& path, const std::filesystem::path& shown);
  /// The vertices this rank owns (after number()).
  [[nodiscard]] std::uint64_t owned() const { return owned_; }

 private:
  void encode_vertices(std::span<const Point3> p, std::span<const std::array<float, 3>> n);
  std::uint32_t output_id(std::uint32_t local) const;

  const formats::SurfaceEncoder& enc_;
  int rank_;
  std::int64_t first_plane_, last_plane_;  ///< cell planes [first, last) of the rank
  std::array<std::int64_t, 3> dims_;
  Spill vbytes_, nbytes_, tris_;  ///< encoded vertices and normals (OBJ's vn), triangles (local ids; STL: encoded)
  std::vector<std::uint64_t> next_keys_;  ///< the keys of the next vertices call
  mesher::SlabMesh bottom_;       ///< the first plane's vertices (merged with the rank below's in number())
  mesher::SeamVertices top_;      ///< the last plane's vertices (sent to the rank above)
  std::uint64_t local_ = 0;       ///< vertices received
  std::uint64_t nbottom_ = 0;     ///< of them on the first plane
  std::uint64_t ntriangles_ = 0;
  std::vector<std::uint32_t> bottom_moved_to_, top_ids_;
  std::uint64_t first_id_ = 0, owned_ = 0, total_vertices_ = 0, total_triangles_ = 0;
  std::string scratch_;
};

/// Whether `target` names a .pvtp index (any case): one .vtp piece per rank instead of one file.
[[nodiscard]] inline bool is_pvtp(const std::filesystem::path& target) {
  std::string ext = target.extension().string();
  for (char& c : ext) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return ext == ".pvtp";
}

/// .pvtp output (collective): this rank's piece beside `index` if it has a vertex, then rank 0
/// writes the index to `index_tmp`; a failed run removes the pieces.
void write_pieces(MPI_Comm comm, const SurfaceMesh& mesh, const std::filesystem::path& index,
                  const std::filesystem::path& index_tmp, const formats::WriteOptions& options, bool normals);

}  // namespace snapmc::mpi
