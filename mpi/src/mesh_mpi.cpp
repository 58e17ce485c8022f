// MPI meshing, steps 1-4 of mesh_mpi.hpp: each rank's slab, the seam exchange with its
// neighbours, the exclusive scans that number the vertices; plus `agree` and the stats reduction.

#include <snapmc/mpi/mesh_mpi.hpp>

#include <chrono>
#include <climits>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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

/// Reads this rank's planes and meshes its slab.
void mesh_own_slab(PlaneSource& source, const mesher::GridMeshOptions& options, RankMesh& out) {
  if (options.keep_components) throw std::invalid_argument("keep_components needs the whole grid on one process");
  if (options.cell_mask) throw std::invalid_argument("a cell mask needs the whole grid on one process");
  const VolumeInfo& info = source.info();
  std::vector<std::byte> planes;
  if (out.range.c1 > out.range.c0) {
    planes.resize(static_cast<std::size_t>((out.range.p1 - out.range.p0) * info.plane_bytes()));
    const auto t0 = Clock::now();
    source.read_planes(out.range.p0, out.range.p1, planes);
    out.read_s = seconds_since(t0);
  }
  const auto t0 = Clock::now();
  mesher::GridMeshOptions o = options;
  o.progress = {};
  out.slab = mesher::mesh_slab(info, out.range, planes, o);
  out.mesh_s = seconds_since(t0);
}

/// Step 3-4: seams up, scans, ids back down.
void number_vertices(MPI_Comm comm, const VolumeInfo& info, RankMesh& out) {
  const Ranks rk = ranks(comm);
  const int up = rk.rank + 1 < rk.size ? rk.rank + 1 : MPI_PROC_NULL;
  const int down = rk.rank > 0 ? rk.rank - 1 : MPI_PROC_NULL;
  const std::vector<char> mine = pack(mesher::seam_above(out.slab));
  const mesher::SeamVertices below = unpack(exchange(comm, mine, up, down));
  const std::vector<std::uint32_t> in_mine = mesher::join_seam(below, out.slab, info.dims);
  out.owned = out.slab.seam_above;
  out.slab.stats.vertices = out.owned;
  out.first_vertex = exclusive_sum(comm, out.owned);
  out.total_vertices = total(comm, out.owned);
  out.total_triangles = total(comm, out.slab.mesh.triangles.size());
  if (out.total_vertices > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error(fmt::format("the mesh has {} vertices, more than 2^32-1", out.total_vertices));
  // the ids of the seam vertices the rank below sent, in its order
  std::vector<std::uint32_t> ids_below(in_mine.size());
  for (std::size_t i = 0; i < in_mine.size(); ++i) ids_below[i] = static_cast<std::uint32_t>(out.first_vertex + in_mine[i]);
  std::vector<char> back(ids_below.size() * 4);
  if (!back.empty()) std::memcpy(back.data(), ids_below.data(), back.size());
  const std::vector<char> mine_back = exchange(comm, back, down, up);
  const std::size_t n = out.slab.keys.size();
  if (mine_back.size() != (n - out.owned) * 4) throw std::logic_error("seam ids: the rank above sent a wrong count");
  out.ids.resize(n);
  for (std::size_t i = 0; i < out.owned; ++i) out.ids[i] = static_cast<std::uint32_t>(out.first_vertex + i);
  if (n > out.owned) std::memcpy(out.ids.data() + out.owned, mine_back.data(), mine_back.size());
}

}  // namespace

Ranks ranks(MPI_Comm comm) {
  Ranks r;
  MPI_Comm_rank(comm, &r.rank);
  MPI_Comm_size(comm, &r.size);
  return r;
}

std::vector<char> exchange(MPI_Comm comm, const std::vector<char>& send, int to, int from) {
  if (send.size() > static_cast<std::size_t>(INT_MAX)) throw std::length_error("a seam message over 2 GiB");
  int n_send = static_cast<int>(send.size()), n_recv = 0;
  MPI_Sendrecv(&n_send, 1, MPI_INT, to, 1, &n_recv, 1, MPI_INT, from, 1, comm, MPI_STATUS_IGNORE);
  std::vector<char> recv(static_cast<std::size_t>(from == MPI_PROC_NULL ? 0 : n_recv));
  MPI_Sendrecv(send.data(), n_send, MPI_BYTE, to, 2, recv.data(), static_cast<int>(recv.size()), MPI_BYTE, from, 2, comm,
               MPI_STATUS_IGNORE);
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
  int mine = failed ? rk.rank : INT_MAX, first = INT_MAX;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == INT_MAX) return;
  int len = rk.rank == first ? static_cast<int>(msg.size()) : 0;
  MPI_Bcast(&len, 1, MPI_INT, first, comm);
  msg.resize(static_cast<std::size_t>(len));
  MPI_Bcast(msg.data(), len, MPI_CHAR, first, comm);
  throw Failure(first, rk.size > 1 ? fmt::format("rank {}: {}", first, msg) : msg);
}

RankMesh mesh_grid_mpi(MPI_Comm comm, PlaneSource& source, const mesher::GridMeshOptions& options) {
  const Ranks rk = ranks(comm);
  RankMesh out;
  out.normals = options.normals;
  agree(comm, [&] {
    out.range = mesher::split_slabs(source.info().dims[2], rk.size)[static_cast<std::size_t>(rk.rank)];
    mesh_own_slab(source, options, out);
  });
  const auto t0 = Clock::now();
  agree(comm, [&] { number_vertices(comm, source.info(), out); });
  out.exchange_s = seconds_since(t0);
  return out;
}

mesher::GridMeshStats reduce_stats(MPI_Comm comm, const mesher::GridMeshStats& s) {
  std::uint64_t c[10] = {s.triangles,          s.vertices,           s.snapped_vertices,     s.skipped_nonfinite_cells,
                         s.duplicate_pairs,    s.boundary_triangles, s.protected_components, s.reconnected_components,
                         s.protected_vertices, s.lifted_vertices};
  double t[8] = {s.label_s, s.snap_s, s.count_s, s.prefix_s, s.write_s, s.position_s, s.normals_s, s.mesh_s};
  MPI_Allreduce(MPI_IN_PLACE, c, 10, MPI_UINT64_T, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, t, 8, MPI_DOUBLE, MPI_MAX, comm);
  mesher::GridMeshStats r;
  r.triangles = c[0];
  r.vertices = c[1];
  r.snapped_vertices = c[2];
  r.skipped_nonfinite_cells = c[3];
  r.duplicate_pairs = c[4];
  r.boundary_triangles = c[5];
  r.protected_components = c[6];
  r.reconnected_components = c[7];
  r.protected_vertices = c[8];
  r.lifted_vertices = c[9];
  r.label_s = t[0];
  r.snap_s = t[1];
  r.count_s = t[2];
  r.prefix_s = t[3];
  r.write_s = t[4];
  r.position_s = t[5];
  r.normals_s = t[6];
  r.mesh_s = t[7];
  return r;
}

}  // namespace snapmc::mpi
