// MPI meshing, step 5 of mesh_mpi.hpp: one file written collectively at offsets from exclusive
// scans of every rank's section byte counts; or one .vtp piece per rank and a .pvtp index.

#include <algorithm>
#include <array>
#include <climits>
#include <cstring>
#include <string>
#include <utility>

#include <fmt/format.h>

#include <snapmc/formats/pvtp.hpp>
#include <snapmc/mpi/mesh_mpi.hpp>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

/// An MPI file opened collectively; `rc` says whether this rank has it. Closed (collectively)
/// however the scope is left. Never throws: a rank that cannot open must still reach the
/// collectives the others make.
class File {
 public:
  File(MPI_Comm comm, const std::string& path) {
    rc = MPI_File_open(comm, path.c_str(), MPI_MODE_WRONLY | MPI_MODE_CREATE, MPI_INFO_NULL, &fh_);
  }
  ~File() {
    if (fh_ != MPI_FILE_NULL) MPI_File_close(&fh_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  [[nodiscard]] MPI_File get() const { return fh_; }
  static std::string message(int rc) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    return {text, static_cast<std::size_t>(len)};
  }
  int rc = MPI_SUCCESS;

 private:
  MPI_File fh_ = MPI_FILE_NULL;
};

/// One MPI_File_write_at_all's worth: `len` bytes at file offset `at`, from a section's string
/// (spill == nullptr) or from a spill at `from`.
struct Piece {
  std::uint64_t at = 0;
  const std::string* text = nullptr;
  Spill* spill = nullptr;
  std::uint64_t from = 0;
  std::size_t len = 0;
};

constexpr std::size_t kPiece = std::size_t{8} << 20;  // bounded memory (a first touch of a page is dear here), and MPI counts are ints

std::vector<Piece> pieces_of(std::span<const Section> s, const std::vector<std::uint64_t>& at) {
  std::vector<Piece> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::uint64_t o = 0; o < s[i].head.size(); o += kPiece)
      out.push_back({at[i] + o, &s[i].head, nullptr, o, std::min<std::size_t>(kPiece, s[i].head.size() - o)});
    if (!s[i].tail) continue;
    const std::uint64_t base = at[i] + s[i].head.size();
    for (std::uint64_t o = 0; o < s[i].tail->size(); o += kPiece)
      out.push_back({base + o, nullptr, s[i].tail, o, static_cast<std::size_t>(std::min<std::uint64_t>(kPiece, s[i].tail->size() - o))});
  }
  return out;
}

/// Every rank's pieces written with MPI_File_write_at_all; ranks with fewer pieces join the later
/// calls with nothing. Returns the first failure (empty: none), after the last collective call.
std::string write_all(MPI_Comm comm, MPI_File fh, const std::vector<Piece>& pieces, const std::string& shown) {
  std::uint64_t calls = pieces.size();
  MPI_Allreduce(MPI_IN_PLACE, &calls, 1, MPI_UINT64_T, MPI_MAX, comm);
  std::vector<char> buf;
  std::string failure;
  for (std::uint64_t c = 0; c < calls; ++c) {
    const Piece p = c < pieces.size() ? pieces[c] : Piece{};
    const char* data = nullptr;
    try {
      if (p.spill) {
        buf.resize(p.len);
        p.spill->read(p.from, p.len, buf.data());
        data = buf.data();
      } else if (p.text) {
        data = p.text->data() + p.from;
      }
    } catch (const std::exception& e) {
      if (failure.empty()) failure = e.what();
    }
    const int n = data ? static_cast<int>(p.len) : 0;
    const int rc = MPI_File_write_at_all(fh, static_cast<MPI_Offset>(p.at), data, n, MPI_BYTE, MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS && failure.empty()) failure = fmt::format("{}: write failed (disk full?): {}", shown, File::message(rc));
  }
  return failure;
}

}  // namespace

void RankPart::write(MPI_Comm comm, const std::filesystem::path& path, const std::filesystem::path& shown) {
  const Ranks rk = ranks(comm);
  std::array<Section, 5> s;  // header, vertices, normals (OBJ's vn), triangles, footer
  std::unique_ptr<Spill> tbytes;
  agree(comm, [&] {
    if (rk.rank == 0) enc_.header(s[0].head, total_vertices_, total_triangles_);
    enc_.vertices(s[1].head, bottom_.mesh.points, bottom_.mesh.normals);
    s[1].tail = &vbytes_;
    enc_.normals(s[2].head, bottom_.mesh.normals);
    s[2].tail = &nbytes_;
    if (enc_.stores_vertices()) {  // local ids -> output ids, encoded
      tbytes = std::make_unique<Spill>(shown, "faces", rank_);
      std::vector<std::array<std::uint32_t, 3>> tri;
      constexpr std::uint64_t kChunk = 1u << 20;
      for (std::uint64_t t = 0; t < ntriangles_; t += kChunk) {
        tri.resize(std::min(kChunk, ntriangles_ - t));
        tris_.read(12 * t, 12 * tri.size(), reinterpret_cast<char*>(tri.data()));
        for (auto& x : tri)
          for (auto& v : x) v = output_id(v);
        scratch_.clear();
        enc_.triangles(scratch_, tri, {}, {});
        tbytes->append(scratch_);
      }
      s[3].tail = tbytes.get();
    } else {
      s[3].tail = &tris_;  // STL: encoded as it came
    }
    if (rk.rank == rk.size - 1) enc_.footer(s[4].head);
  });
  write_sections(comm, s, path, shown);
}

void write_sections(MPI_Comm comm, std::span<const Section> s, const std::filesystem::path& path,
                    const std::filesystem::path& shown) {
  std::vector<std::uint64_t> at(s.size());
  std::uint64_t before = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {  // section i follows all of section i-1
    at[i] = before + exclusive_sum(comm, s[i].size());
    before += total(comm, s[i].size());
  }
  const std::string file = broadcast_string(comm, path.string());
  File f(comm, file);
  agree(comm, [&] {
    if (f.rc != MPI_SUCCESS) throw std::runtime_error(fmt::format("{}: cannot open for writing: {}", shown.string(), File::message(f.rc)));
  });
  const int rc = MPI_File_set_size(f.get(), static_cast<MPI_Offset>(before));  // an old file's tail goes
  agree(comm, [&] {
    if (rc != MPI_SUCCESS) throw std::runtime_error(fmt::format("{}: cannot size the file: {}", shown.string(), File::message(rc)));
  });
  std::string failure = write_all(comm, f.get(), pieces_of(s, at), shown.string());
  agree(comm, [&] {
    if (!failure.empty()) throw std::runtime_error(failure);
  });
}

void write_pieces(MPI_Comm comm, const SurfaceMesh& mesh, const std::filesystem::path& index,
                  const std::filesystem::path& index_tmp, const formats::WriteOptions& options, bool normals) {
  const Ranks rk = ranks(comm);
  const std::filesystem::path piece = formats::pvtp_piece_path(index, rk.rank);
  std::filesystem::path tmp = piece;
  tmp += fmt::format(".tmp-{}.vtp", rk.rank);  // ends in .vtp: write_surface picks the format by it
  // Ranks without a vertex write no piece: ParaView wants every piece to carry the arrays the
  // index declares, and an empty .vtp has none.
  const int has = mesh.points.empty() ? 0 : 1;
  std::vector<int> have(static_cast<std::size_t>(rk.size));
  MPI_Allgather(&has, 1, MPI_INT, have.data(), 1, MPI_INT, comm);
  agree(comm, [&] {
    if (rk.rank == 0) std::filesystem::create_directories(piece.parent_path());
  });
  try {
    // every piece to a temporary first: an earlier run's pieces stay until this one succeeded
    agree(comm, [&] {
      if (has) formats::write_surface(tmp, mesh, options);
    });
    agree(comm, [&] {
      if (rk.rank != 0) return;
      std::vector<std::string> names;
      for (int r = 0; r < rk.size; ++r)
        if (have[static_cast<std::size_t>(r)]) names.push_back(formats::pvtp_piece_name(index, r));
      formats::write_pvtp_index(index_tmp, names, normals && !names.empty());
    });
    agree(comm, [&] {
      if (has) std::filesystem::rename(tmp, piece);
      else std::filesystem::remove(piece);  // an earlier run's piece of this rank
    });
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace snapmc::mpi
