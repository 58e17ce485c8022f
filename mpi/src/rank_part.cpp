// RankPart (internal.hpp): one rank's streamed surface, spilled as it comes (steps 1-2 of
// mesh_mpi.hpp), its seams joined with the neighbours' and its vertices numbered (steps 3-4).

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include <snapmc/mpi/mesh_mpi.hpp>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

/// A seam's vertices as one byte message: count, normals flag, keys, points, normals.
std::vector<char> pack(const mesher::SeamVertices& s) {
  const std::uint64_t head[2] = {s.keys.size(), s.normals.empty() ? 0u : 1u};
  std::vector<char> b(sizeof head + s.keys.size() * 8 + s.points.size() * sizeof(Point3) +
                      s.normals.size() * sizeof(s.normals[0]));
  char* p = b.data();
  const auto put = [&](const void* src, std::size_t n) {
    if (n) std::memcpy(p, src, n);
    p += n;
  };
  put(head, sizeof head);
  put(s.keys.data(), s.keys.size() * 8);
  put(s.points.data(), s.points.size() * sizeof(Point3));
  put(s.normals.data(), s.normals.size() * sizeof(s.normals[0]));
  return b;
}

mesher::SeamVertices unpack(const std::vector<char>& b) {
  mesher::SeamVertices s;
  if (b.empty()) return s;
  std::uint64_t head[2];
  std::memcpy(head, b.data(), sizeof head);
  const char* p = b.data() + sizeof head;
  s.keys.resize(head[0]);
  s.points.resize(head[0]);
  if (head[1]) s.normals.resize(head[0]);
  const auto get = [&](void* dst, std::size_t n) {
    if (n) std::memcpy(dst, p, n);
    p += n;
  };
  get(s.keys.data(), s.keys.size() * 8);
  get(s.points.data(), s.points.size() * sizeof(Point3));
  get(s.normals.data(), s.normals.size() * sizeof(s.normals[0]));
  return s;
}

}  // namespace

RankPart::RankPart(const formats::SurfaceEncoder& enc, const std::filesystem::path& near, int rank,
                   std::int64_t first_plane, std::int64_t last_plane, const std::array<std::int64_t, 3>& dims)
    : enc_(enc), rank_(rank), first_plane_(first_plane), last_plane_(last_plane), dims_(dims),
      vbytes_(near, "vertices", rank), nbytes_(near, "normals", rank), tris_(near, "triangles", rank) {}

void RankPart::keys(std::span<const std::uint64_t> k) { next_keys_.assign(k.begin(), k.end()); }

/// The range's first plane's vertices can only open the first call, its last plane's only close
/// the last one (the other slabs own neither): those are set aside as the seams, the rest encoded.
void RankPart::vertices(std::span<const Point3> points, std::span<const std::array<float, 3>> normals) {
  const std::vector<std::uint64_t>& k = next_keys_;
  if (k.size() != points.size()) throw std::logic_error("RankPart: vertices without their keys");
  std::size_t b = 0, e = k.size();
  if (local_ == 0 && first_plane_ > 0)
    while (b < e && mesher::key_plane(k[b], dims_) == first_plane_) ++b;
  if (last_plane_ < dims_[2] - 1)
    while (e > b && mesher::key_plane(k[e - 1], dims_) == last_plane_) --e;
  if (b > 0) {
    bottom_.keys.assign(k.begin(), k.begin() + static_cast<std::ptrdiff_t>(b));
    bottom_.mesh.points.assign(points.begin(), points.begin() + static_cast<std::ptrdiff_t>(b));
    if (!normals.empty()) bottom_.mesh.normals.assign(normals.begin(), normals.begin() + static_cast<std::ptrdiff_t>(b));
    bottom_.seam_below = bottom_.seam_above = b;
    nbottom_ = b;
  }
  if (e < k.size()) {
    top_.keys.assign(k.begin() + static_cast<std::ptrdiff_t>(e), k.end());
    top_.points.assign(points.begin() + static_cast<std::ptrdiff_t>(e), points.end());
    if (!normals.empty()) top_.normals.assign(normals.begin() + static_cast<std::ptrdiff_t>(e), normals.end());
  }
  encode_vertices(points.subspan(b, e - b), normals.empty() ? normals : normals.subspan(b, e - b));
  local_ += points.size();
}

/// Runs of this many elements keep the scratch buffer small (a first touch of a page is dear).
constexpr std::size_t kRun = std::size_t{1} << 16;

void RankPart::encode_vertices(std::span<const Point3> p, std::span<const std::array<float, 3>> n) {
  for (std::size_t b = 0; b < p.size(); b += kRun) {
    const std::size_t m = std::min(kRun, p.size() - b);
    const auto nn = n.empty() ? n : n.subspan(b, m);
    scratch_.clear();
    enc_.vertices(scratch_, p.subspan(b, m), nn);
    vbytes_.append(scratch_);
    scratch_.clear();
    enc_.normals(scratch_, nn);
    nbytes_.append(scratch_);
  }
}

void RankPart::triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) {
  ntriangles_ += piece.triangles.size();
  const std::span<const std::array<std::uint32_t, 3>> all(piece.triangles);
  for (std::size_t b = 0; b < all.size(); b += kRun) {
    const auto run = all.subspan(b, std::min(kRun, all.size() - b));
    scratch_.clear();
    if (!enc_.stores_vertices()) {  // STL: positions per triangle, no ids: final bytes now
      enc_.triangles(scratch_, run, piece.points, ids);
    } else {  // rank-local ids; their output ids are known after number()
      scratch_.resize(run.size() * 12);
      char* d = scratch_.data();
      for (const auto& t : run)
        for (const auto v : t) {
          const std::uint32_t id = ids[v];
          std::memcpy(d, &id, 4);
          d += 4;
        }
    }
    tris_.append(scratch_);
  }
}

/// Collectives only between `agree` steps, so a rank that fails in local work never leaves the
/// others waiting in a collective it skipped.
void RankPart::number(MPI_Comm comm) {
  const Ranks rk = ranks(comm);
  const int up = rk.rank + 1 < rk.size ? rk.rank + 1 : MPI_PROC_NULL;
  const int down = rk.rank > 0 ? rk.rank - 1 : MPI_PROC_NULL;
  std::vector<char> msg;
  agree(comm, [&] { msg = pack(top_); });
  msg = exchange(comm, msg, up, down);
  std::vector<std::uint32_t> from_below;
  agree(comm, [&] {
    from_below = mesher::join_seam(unpack(msg), bottom_, dims_, &bottom_moved_to_);
    owned_ = bottom_.keys.size() + (local_ - nbottom_ - top_.keys.size());
  });
  first_id_ = exclusive_sum(comm, owned_);
  total_vertices_ = total(comm, owned_);
  total_triangles_ = total(comm, ntriangles_);
  agree(comm, [&] {  // the same on every rank: all throw together
    if (total_vertices_ > 0xffffffffu)
      throw std::length_error(fmt::format("the mesh has {} vertices, more than 2^32-1", total_vertices_));
    msg.assign(from_below.size() * 4, 0);
    for (std::size_t i = 0; i < from_below.size(); ++i) {
      const auto id = static_cast<std::uint32_t>(first_id_ + from_below[i]);
      std::memcpy(msg.data() + 4 * i, &id, 4);
    }
  });
  msg = exchange(comm, msg, down, up);
  agree(comm, [&] {
    if (msg.size() != top_.keys.size() * 4) throw std::logic_error("seam ids: the rank above sent a wrong count");
    top_ids_.resize(top_.keys.size());
    if (!msg.empty()) std::memcpy(top_ids_.data(), msg.data(), msg.size());
  });
}

std::uint32_t RankPart::output_id(std::uint32_t local) const {
  const std::uint64_t middle_end = local_ - top_.keys.size();
  if (local < nbottom_) return static_cast<std::uint32_t>(first_id_ + bottom_moved_to_[local]);
  if (local < middle_end) return static_cast<std::uint32_t>(first_id_ + bottom_.keys.size() + (local - nbottom_));
  return top_ids_[local - middle_end];
}

}  // namespace snapmc::mpi
