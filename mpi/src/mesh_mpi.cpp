// MPI meshing (mesh_mpi.hpp): the driver, `agree`, the statistics reduction and the small MPI
// helpers the other files share.

#include <snapmc/mpi/mesh_mpi.hpp>

#include <chrono>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>

#include <fmt/format.h>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// A .pvtp piece: the rank's surface in its own numbering, whole in memory (VTP cannot be
/// written in pieces; the volume is still streamed).
class PieceSink final : public SurfaceSink {
 public:
  void vertices(std::span<const Point3> p, std::span<const std::array<float, 3>> n) override {
    mesh.points.insert(mesh.points.end(), p.begin(), p.end());
    mesh.normals.insert(mesh.normals.end(), n.begin(), n.end());
  }
  void triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) override {
    for (const auto& t : piece.triangles) mesh.triangles.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
  }
  SurfaceMesh mesh;
};

mesher::GridMeshStats reduce(MPI_Comm comm, const mesher::GridMeshStats& s) {
  std::uint64_t c[10] = {s.triangles,          s.vertices,           s.snapped_vertices,     s.skipped_nonfinite_cells,
                         s.duplicate_pairs,    s.boundary_triangles, s.protected_components, s.reconnected_components,
                         s.protected_vertices, s.lifted_vertices};
  double t[8] = {s.label_s, s.snap_s, s.count_s, s.prefix_s, s.write_s, s.position_s, s.normals_s, s.mesh_s};
  MPI_Allreduce(MPI_IN_PLACE, c, 10, MPI_UINT64_T, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, t, 8, MPI_DOUBLE, MPI_MAX, comm);
  mesher::GridMeshStats r;
  std::uint64_t* counts[10] = {&r.triangles,          &r.vertices,           &r.snapped_vertices,     &r.skipped_nonfinite_cells,
                               &r.duplicate_pairs,    &r.boundary_triangles, &r.protected_components, &r.reconnected_components,
                               &r.protected_vertices, &r.lifted_vertices};
  double* times[8] = {&r.label_s, &r.snap_s, &r.count_s, &r.prefix_s, &r.write_s, &r.position_s, &r.normals_s, &r.mesh_s};
  for (int i = 0; i < 10; ++i) *counts[i] = c[i];
  for (int i = 0; i < 8; ++i) *times[i] = t[i];
  return r;
}

}  // namespace

Ranks ranks(MPI_Comm comm) {
  Ranks r;
  MPI_Comm_rank(comm, &r.rank);
  MPI_Comm_size(comm, &r.size);
  return r;
}

std::vector<char> exchange(MPI_Comm comm, const std::vector<char>& send, int to, int from) {
  // 64-bit counts, then the message in pieces below 1 GiB (a seam plane of a big label volume can
  // pass 2 GiB). Each side posts exactly the pieces of its own messages: a receiver knows from the
  // count how many pieces its sender posts, so every piece is matched.
  constexpr std::uint64_t kPiece = std::uint64_t{1} << 30;
  std::uint64_t n_send = send.size(), n_recv = 0;
  MPI_Sendrecv(&n_send, 1, MPI_UINT64_T, to, 1, &n_recv, 1, MPI_UINT64_T, from, 1, comm, MPI_STATUS_IGNORE);
  if (from == MPI_PROC_NULL) n_recv = 0;
  std::vector<char> recv(n_recv);
  std::vector<MPI_Request> req;
  for (std::uint64_t at = 0; at < n_recv; at += kPiece)
    MPI_Irecv(recv.data() + at, static_cast<int>(std::min(kPiece, n_recv - at)), MPI_BYTE, from, 2, comm, &req.emplace_back());
  for (std::uint64_t at = 0; at < n_send && to != MPI_PROC_NULL; at += kPiece)
    MPI_Isend(send.data() + at, static_cast<int>(std::min(kPiece, n_send - at)), MPI_BYTE, to, 2, comm, &req.emplace_back());
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  return recv;
}

std::uint64_t exclusive_sum(MPI_Comm comm, std::uint64_t mine) {
  std::uint64_t before = 0;
  MPI_Exscan(&mine, &before, 1, MPI_UINT64_T, MPI_SUM, comm);
  return ranks(comm).rank == 0 ? 0 : before;
}

std::uint64_t total(MPI_Comm comm, std::uint64_t mine) {
  std::uint64_t all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_UINT64_T, MPI_SUM, comm);
  return all;
}

std::string broadcast_string(MPI_Comm comm, std::string s) {
  int len = static_cast<int>(s.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  s.resize(static_cast<std::size_t>(len));
  MPI_Bcast(s.data(), len, MPI_CHAR, 0, comm);
  return s;
}

void agree(MPI_Comm comm, const std::function<void()>& step) {
  std::string msg;
  bool failed = false;
  try {
    step();
  } catch (const std::exception& e) {
    failed = true;
    msg = e.what();
  } catch (...) {
    failed = true;
    msg = "unknown error";
  }
  const Ranks rk = ranks(comm);
  int mine[2] = {failed ? -rk.rank : -INT_MAX, failed ? 1 : 0};  // max of -rank: the lowest failing rank
  MPI_Allreduce(MPI_IN_PLACE, mine, 2, MPI_INT, MPI_MAX, comm);
  if (mine[1] == 0) return;
  const int first = -mine[0];
  int len = rk.rank == first ? static_cast<int>(msg.size()) : 0;
  MPI_Bcast(&len, 1, MPI_INT, first, comm);
  msg.resize(static_cast<std::size_t>(len));
  MPI_Bcast(msg.data(), len, MPI_CHAR, first, comm);
  int nfailed = failed ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &nfailed, 1, MPI_INT, MPI_SUM, comm);
  // where every rank failed (a bad argument, a missing file) the rank says nothing
  throw Failure(first, nfailed < rk.size ? fmt::format("rank {}: {}", first, msg) : msg);
}

MpiMeshStats mesh_grid_mpi(MPI_Comm comm, PlaneSource& source, const mesher::GridMeshOptions& options,
                           const mesher::StreamOptions& stream, const MpiOutput& output) {
  const Ranks rk = ranks(comm);
  const std::filesystem::path file = broadcast_string(comm, output.path.string());
  const std::filesystem::path& target = output.target;
  const VolumeInfo& info = source.info();
  const mesher::SlabRange range = mesher::split_slabs(info.dims[2], rk.size)[static_cast<std::size_t>(rk.rank)];
  mesher::StreamOptions so = stream;
  so.first_cell_plane = range.c0;
  so.end_cell_plane = range.c1;
  if (rk.rank != 0) so.progress = {};
  mesher::GridMeshStats st;
  mesher::StreamStats ss;
  const auto t_start = Clock::now();
  double t_exchange = 0, t_write = 0;
  if (is_pvtp(target)) {
    PieceSink sink;
    agree(comm, [&] { st = mesher::mesh_grid_streamed(source, options, so, sink, &ss); });
    const auto t0 = Clock::now();
    write_pieces(comm, sink.mesh, target, file, output.options, options.normals);
    t_write = seconds_since(t0);
    st.vertices = sink.mesh.points.size();  // pieces share their seam vertices
  } else {
    std::unique_ptr<formats::SurfaceEncoder> enc;
    std::unique_ptr<RankPart> part;
    agree(comm, [&] {
      enc = formats::SurfaceEncoder::make(formats::surface_format_from_path(target), output.options, options.normals);
      part = std::make_unique<RankPart>(*enc, target, rk.rank, range.c0, range.c1, info.dims);
      so.vertex_keys = [&](std::span<const std::uint64_t> k) { part->keys(k); };
      st = mesher::mesh_grid_streamed(source, options, so, *part, &ss);
    });
    auto t0 = Clock::now();
    part->number(comm);
    t_exchange = seconds_since(t0);
    st.vertices = part->owned();
    t0 = Clock::now();
    part->write(comm, file, target);
    t_write = seconds_since(t0);
  }
  st.mesh_s = seconds_since(t_start);
  MpiMeshStats out;
  out.mesh = reduce(comm, st);
  out.processes = rk.size;
  out.slab_cells = ss.slab_cells;
  double t[3] = {ss.read_s, t_exchange, t_write};
  MPI_Allreduce(MPI_IN_PLACE, t, 3, MPI_DOUBLE, MPI_MAX, comm);
  out.read_s = t[0];
  out.exchange_s = t[1];
  out.write_s = t[2];
  double vr[2] = {ss.value_range ? -ss.value_range->first : -HUGE_VAL, ss.value_range ? ss.value_range->second : -HUGE_VAL};
  MPI_Allreduce(MPI_IN_PLACE, vr, 2, MPI_DOUBLE, MPI_MAX, comm);  // max of -lo is -min of lo
  if (vr[1] != -HUGE_VAL) out.value_range = std::pair{-vr[0], vr[1]};
  return out;
}

}  // namespace snapmc::mpi
