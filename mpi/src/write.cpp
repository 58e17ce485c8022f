// MPI meshing, step 5 of mesh_mpi.hpp: one file written collectively at offsets from exclusive
// scans of every rank's byte counts, or one .vtp piece per rank and a .pvtp index.

#include <snapmc/mpi/mesh_mpi.hpp>

#include <algorithm>
#include <array>
#include <climits>
#include <string>
#include <utility>

#include <fmt/format.h>

#include <snapmc/formats/pvtp.hpp>
#include <snapmc/formats/surface_stream.hpp>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

/// The bytes of one rank's file sections, in file order: header, vertices, normals (OBJ's `vn`),
/// triangles, footer. Only rank 0 has a header, only the last rank a footer.
using Sections = std::array<std::string, 5>;

Sections encode(const formats::SurfaceEncoder& enc, const RankMesh& part, const Ranks& rk) {
  Sections s;
  const auto& m = part.slab.mesh;
  const std::span<const Point3> points(m.points.data(), part.owned);
  const std::span<const std::array<float, 3>> normals =
      m.normals.empty() ? std::span<const std::array<float, 3>>{} : std::span(m.normals.data(), part.owned);
  if (rk.rank == 0) enc.header(s[0], part.total_vertices, part.total_triangles);
  enc.vertices(s[1], points, normals);
  enc.normals(s[2], normals);
  enc.triangles(s[3], m, part.ids);
  if (rk.rank == rk.size - 1) enc.footer(s[4]);
  return s;
}

/// Where each section of this rank goes: section i starts after every rank's sections < i and
/// the lower ranks' section i.
std::array<std::uint64_t, 5> offsets(MPI_Comm comm, const Sections& s) {
  std::array<std::uint64_t, 5> at{};
  std::uint64_t before_section = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    at[i] = before_section + exclusive_sum(comm, s[i].size());
    before_section += total(comm, s[i].size());
  }
  return at;
}

/// An open MPI file, closed (collectively) however the scope is left.
class File {
 public:
  File(MPI_Comm comm, const std::string& path) {
    const int rc = MPI_File_open(comm, path.c_str(), MPI_MODE_WRONLY | MPI_MODE_CREATE, MPI_INFO_NULL, &fh_);
    if (rc != MPI_SUCCESS) throw std::runtime_error(fmt::format("{}: cannot open for writing: {}", path, message(rc)));
  }
  ~File() {
    if (fh_ != MPI_FILE_NULL) MPI_File_close(&fh_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  MPI_File get() const { return fh_; }
  static std::string message(int rc) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    return {text, static_cast<std::size_t>(len)};
  }

 private:
  MPI_File fh_ = MPI_FILE_NULL;
};

/// Every rank's regions written with MPI_File_write_at_all, in pieces below 1 GiB (MPI counts are
/// ints); ranks with fewer pieces join the later calls with nothing to write.
void write_regions(MPI_Comm comm, MPI_File fh, const std::vector<std::pair<std::uint64_t, std::string_view>>& regions,
                   const std::string& path) {
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  std::vector<std::pair<std::uint64_t, std::string_view>> pieces;
  for (const auto& [at, bytes] : regions)
    for (std::size_t o = 0; o < bytes.size(); o += kPiece) pieces.emplace_back(at + o, bytes.substr(o, kPiece));
  std::uint64_t calls = pieces.size();
  MPI_Allreduce(MPI_IN_PLACE, &calls, 1, MPI_UINT64_T, MPI_MAX, comm);
  int failed = 0;
  for (std::uint64_t c = 0; c < calls; ++c) {
    const auto [at, bytes] = c < pieces.size() ? pieces[c] : std::pair<std::uint64_t, std::string_view>{0, {}};
    const int rc = MPI_File_write_at_all(fh, static_cast<MPI_Offset>(at), bytes.data(), static_cast<int>(bytes.size()),
                                         MPI_BYTE, MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS && !failed) failed = rc;
  }
  if (failed) throw std::runtime_error(fmt::format("{}: write failed (disk full?): {}", path, File::message(failed)));
}

std::string broadcast_string(MPI_Comm comm, std::string s) {
  int len = static_cast<int>(s.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  s.resize(static_cast<std::size_t>(len));
  MPI_Bcast(s.data(), len, MPI_CHAR, 0, comm);
  return s;
}

}  // namespace

void write_surface_collective(MPI_Comm comm, const RankMesh& part, const std::filesystem::path& path,
                              const std::filesystem::path& format_path, const formats::WriteOptions& options) {
  const Ranks rk = ranks(comm);
  const std::string file = broadcast_string(comm, path.string());
  const std::string shown = broadcast_string(comm, format_path.string());
  Sections s;
  agree(comm, [&] {
    const auto enc = formats::SurfaceEncoder::make(formats::surface_format_from_path(format_path), options, part.normals);
    s = encode(*enc, part, rk);
  });
  const std::array<std::uint64_t, 5> at = offsets(comm, s);
  std::uint64_t size = at[4] + s[4].size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, rk.size - 1, comm);
  agree(comm, [&] {
    File f(comm, file);
    const int rc = MPI_File_set_size(f.get(), static_cast<MPI_Offset>(size));  // an old temporary's tail goes
    if (rc != MPI_SUCCESS) throw std::runtime_error(fmt::format("{}: cannot size the file: {}", shown, File::message(rc)));
    std::vector<std::pair<std::uint64_t, std::string_view>> regions;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (!s[i].empty()) regions.emplace_back(at[i], s[i]);
    write_regions(comm, f.get(), regions, shown);
  });
}

void write_pieces(MPI_Comm comm, const RankMesh& part, const std::filesystem::path& index,
                  const std::filesystem::path& index_tmp, const formats::WriteOptions& options) {
  const Ranks rk = ranks(comm);
  const std::filesystem::path idx = broadcast_string(comm, index.string());
  const std::filesystem::path piece = formats::pvtp_piece_path(idx, rk.rank);
  // Ranks without a vertex write no piece: ParaView wants every piece to carry the arrays the
  // index declares, and an empty .vtp has none.
  const int has = part.slab.mesh.points.empty() ? 0 : 1;
  std::vector<int> have(static_cast<std::size_t>(rk.size));
  MPI_Allgather(&has, 1, MPI_INT, have.data(), 1, MPI_INT, comm);
  agree(comm, [&] {
    if (rk.rank == 0) std::filesystem::create_directories(piece.parent_path());
  });
  try {
    agree(comm, [&] {
      if (has) formats::write_surface(piece, part.slab.mesh, options);
    });
    agree(comm, [&] {
      if (rk.rank != 0) return;
      std::vector<std::string> names;
      for (int r = 0; r < rk.size; ++r)
        if (have[static_cast<std::size_t>(r)]) names.push_back(formats::pvtp_piece_name(idx, r));
      formats::write_pvtp_index(index_tmp, names, part.normals && !names.empty());
    });
  } catch (...) {
    std::error_code ec;
    if (has) std::filesystem::remove(piece, ec);
    throw;
  }
}

}  // namespace snapmc::mpi
