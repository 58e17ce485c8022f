// A partitioned unstructured mesh meshed by P processes (mesh_partitioned.hpp): the driver and
// its steps — read and label, halo, extract, number, write — each ending in `agree`.

#include <snapmc/mpi/mesh_partitioned.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <set>
#include <stdexcept>
#include <tuple>

#include <fmt/format.h>

#include <snapmc/formats/surface_stream.hpp>
#include <snapmc/mesher/partitioned.hpp>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {

using i64 = std::int64_t;
using u64 = std::uint64_t;
using u32 = std::uint32_t;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// A point as its home sees it (halo step).
struct PointRec {
  i64 gid;
  double xyz[3];
  u64 values;  // a hash of the point's field values' bits
  u32 star_own;  // own cells of the sender around it
  std::uint8_t in_own, label, pad[2];
};
/// The home's answer.
struct PointReply {
  u32 total_star;  // own cells around it over all processes
  std::uint8_t label, has_owner, is_owner, pad;
};
/// A used vertex as its home sees it (numbering step): lo == hi for a mesh point.
struct VertexRec {
  i64 lo, hi;
  double xyz[3];
};

/// What one process holds from reading to writing.
struct Part {
  std::size_t first = 0, end = 0;  // its pieces
  std::vector<std::string> sources;
  mesher::MergedPieces merged;
  std::unique_ptr<mesher::UnstructuredMesher> mesher;  // none without points
  mesher::UnstructuredMeshOptions options;
  std::vector<std::array<i64, 2>> vertex_sources;
  SurfaceMesh surface;
  mesher::UnstructuredMeshStats stats;
  std::vector<u32> ids;  // output id of each surface vertex
  std::vector<Point3> home_points, home_edges;  // the vertices this process writes, in output order
  u64 total_vertices = 0, total_triangles = 0;

  [[nodiscard]] std::size_t num_points() const { return merged.grid.num_points(); }
  [[nodiscard]] std::string pieces_named() const {
    if (first == end) return "no pieces";
    return end - first == 1 ? fmt::format("piece {} ({})", first, sources.front())
                            : fmt::format("pieces {}-{} ({} ...)", first, end - 1, sources.front());
  }
};

u64 value_hash(const UnstructuredGrid& g, std::size_t p) {
  u64 h = 1469598103934665603ull;
  for (const auto& f : g.point_fields)
    for (int c = 0; c < f.components; ++c) {
      u64 bits = 0;
      std::memcpy(&bits, &f.values[p * static_cast<std::size_t>(f.components) + static_cast<std::size_t>(c)], sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
    }
  return h;
}

// ---- step 1: read, merge, label

/// The pieces [first, end) of process `rank` of `size`: consecutive runs, as even as can be.
std::pair<std::size_t, std::size_t> piece_range(std::size_t pieces, std::size_t rank, std::size_t size) {
  return {pieces * rank / size, pieces * (rank + 1) / size};
}

void read_and_label(Part& part, MPI_Comm comm, std::size_t pieces, const std::function<GridPiece(std::size_t)>& read) {
  const Ranks rk = ranks(comm);
  std::tie(part.first, part.end) = piece_range(pieces, static_cast<std::size_t>(rk.rank), static_cast<std::size_t>(rk.size));
  std::vector<GridPiece> mine;
  for (std::size_t i = part.first; i < part.end; ++i) {
    mine.push_back(read(i));
    part.sources.push_back(mine.back().source);
  }
  part.merged = mesher::merge_pieces(mine, rk.size == 1);
  mine.clear();
  if (part.num_points() == 0) return;
  part.options.emit_cells = part.merged.own_cells;
  part.options.vertex_sources = &part.vertex_sources;
  part.mesher = std::make_unique<mesher::UnstructuredMesher>(part.merged.grid, part.options);
  part.mesher->label();
}

/// The polyhedron types of every process's own cells (collective; call between agree steps).
std::set<std::string> all_polyhedron_types(MPI_Comm comm, const Part& part) {
  std::string mine;
  if (part.mesher)
    for (const auto& n : part.mesher->polyhedron_types()) mine += n + '\n';
  const Ranks rk = ranks(comm);
  std::vector<std::vector<char>> send(static_cast<std::size_t>(rk.size), std::vector<char>(mine.begin(), mine.end()));
  std::set<std::string> names;
  for (const auto& b : all_to_all(comm, send)) {
    std::string s(b.begin(), b.end());
    for (std::size_t at = 0, nl; (nl = s.find('\n', at)) != std::string::npos; at = nl + 1) names.insert(s.substr(at, nl - at));
  }
  return names;
}

// ---- step 2: halo

/// Per point: cells around it (all, and own), and whether an own cell has it.
struct Stars {
  std::vector<u32> all, own;
  std::vector<std::uint8_t> in_own;
};

Stars stars_of(const mesher::MergedPieces& m) {
  const auto& g = m.grid;
  Stars s;
  s.all.assign(g.num_points(), 0);
  s.own.assign(g.num_points(), 0);
  s.in_own.assign(g.num_points(), 0);
  std::vector<i64> pts;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    pts.assign(g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]);
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    for (i64 p : pts) {
      const auto q = static_cast<std::size_t>(p);
      ++s.all[q];
      if (c < m.own_cells) {
        ++s.own[q];
        s.in_own[q] = 1;
      }
    }
  }
  return s;
}

/// A home's answers to the points it was sent (recv[r] from rank r): checks that the copies
/// agree, sums the own cells around each point, and picks the label and the counting process.
std::vector<std::vector<char>> answer_points(const std::vector<std::vector<char>>& recv, std::size_t pieces) {
  const auto pieces_of = [&](int rank) {
    const auto [a, b] = piece_range(pieces, static_cast<std::size_t>(rank), recv.size());
    return b - a == 1 ? fmt::format("piece {} (process {})", a, rank) : fmt::format("pieces {}-{} (process {})", a, b - 1, rank);
  };
  struct At {
    i64 gid;
    int rank;
    std::size_t index;
  };
  std::vector<std::vector<PointRec>> in(recv.size());
  std::vector<At> all;
  for (std::size_t r = 0; r < recv.size(); ++r) {
    in[r] = records_of<PointRec>(recv[r]);
    for (std::size_t i = 0; i < in[r].size(); ++i) all.push_back({in[r][i].gid, static_cast<int>(r), i});
  }
  std::sort(all.begin(), all.end(), [](const At& a, const At& b) { return a.gid != b.gid ? a.gid < b.gid : a.rank < b.rank; });
  std::vector<std::vector<PointReply>> out(recv.size());
  for (std::size_t r = 0; r < recv.size(); ++r) out[r].resize(in[r].size());
  for (std::size_t i = 0; i < all.size();) {
    std::size_t j = i;
    const PointRec& first = in[static_cast<std::size_t>(all[i].rank)][all[i].index];
    u32 total = 0;
    int owner = -1;
    std::uint8_t label = 0;
    for (; j < all.size() && all[j].gid == all[i].gid; ++j) {
      const PointRec& p = in[static_cast<std::size_t>(all[j].rank)][all[j].index];
      if (std::memcmp(p.xyz, first.xyz, sizeof p.xyz) != 0 || p.values != first.values)
        throw std::invalid_argument(fmt::format("global point id {} has different {} in {} and {}", p.gid,
                                                std::memcmp(p.xyz, first.xyz, sizeof p.xyz) != 0 ? "coordinates" : "field values",
                                                pieces_of(all[i].rank), pieces_of(all[j].rank)));
      total += p.star_own;
      if (p.in_own && owner < 0) {
        owner = all[j].rank;
        label = p.label;
      }
    }
    for (std::size_t k = i; k < j; ++k)
      out[static_cast<std::size_t>(all[k].rank)][all[k].index] =
          PointReply{total, label, static_cast<std::uint8_t>(owner >= 0), static_cast<std::uint8_t>(all[k].rank == owner), 0};
    i = j;
  }
  std::vector<std::vector<char>> bytes(recv.size());
  for (std::size_t r = 0; r < recv.size(); ++r) append_records<PointReply>(bytes[r], out[r]);
  return bytes;
}

/// The answers applied: every point of an own cell has all its cells here; the outer points of
/// the ghost cells take their owners' labels; the counted points are this process's.
void apply_answers(Part& part, const Stars& s, const Homes& homes, const std::vector<std::vector<char>>& back) {
  const std::size_t P = part.num_points();
  std::vector<std::vector<PointReply>> rep(back.size());
  for (std::size_t r = 0; r < back.size(); ++r) rep[r] = records_of<PointReply>(back[r]);
  std::vector<std::size_t> next(back.size(), 0);
  std::vector<std::uint8_t> counted(P, 0);
  const auto labels = part.mesher->labels();
  for (std::size_t p = 0; p < P; ++p) {
    const i64 gid = part.merged.point_ids[p];
    const auto h = static_cast<std::size_t>(homes.of(gid));
    if (next[h] >= rep[h].size()) throw std::logic_error("halo: a home answered fewer points than it was sent");
    const PointReply& a = rep[h][next[h]++];
    if (s.all[p] == 0) continue;  // in no cell: neither an own point nor an outer one, never meshed
    if (s.in_own[p]) {
      if (a.total_star > s.all[p])
        throw std::invalid_argument(fmt::format(
            "{}: global point id {} lies in {} cells of all pieces but in {} of this process's: the pieces need a "
            "layer of ghost cells (ParaView: Ghost Cells Generator), each cell the own cell of one piece only; or "
            "mesh them on one process", part.pieces_named(), gid, a.total_star, s.all[p]));
      if (a.total_star < s.all[p])
        throw std::invalid_argument(fmt::format(
            "{}: global point id {} lies in {} cells of this process's pieces but in {} own cells of all pieces: a "
            "ghost cell there is no piece's own cell", part.pieces_named(), gid, s.all[p], a.total_star));
      counted[p] = a.is_owner;
    } else {
      if (!a.has_owner)
        throw std::invalid_argument(fmt::format("{}: global point id {} of a ghost cell is in no piece's own cells",
                                                part.pieces_named(), gid));
      labels[p] = a.label;
    }
  }
  part.mesher->count_points(std::move(counted));
}

/// Step 2 (collective, with its own agree steps).
void halo(Part& part, MPI_Comm comm, std::size_t pieces) {
  const Ranks rk = ranks(comm);
  const Homes homes(comm, part.merged.point_ids);
  Stars s;
  std::vector<std::vector<char>> send(static_cast<std::size_t>(rk.size));
  agree(comm, [&] {
    if (!part.mesher) return;
    s = stars_of(part.merged);
    const auto labels = part.mesher->labels();
    const auto& g = part.merged.grid;
    for (std::size_t p = 0; p < part.num_points(); ++p) {
      PointRec r{};
      r.gid = part.merged.point_ids[p];
      std::memcpy(r.xyz, g.points[p].data(), sizeof r.xyz);
      r.values = value_hash(g, p);
      r.star_own = s.own[p];
      r.in_own = s.in_own[p];
      r.label = labels[p];
      append_records<PointRec>(send[static_cast<std::size_t>(homes.of(r.gid))], std::span<const PointRec>(&r, 1));
    }
  });
  const auto recv = all_to_all(comm, send);
  std::vector<std::vector<char>> answers(static_cast<std::size_t>(rk.size));
  agree(comm, [&] { answers = answer_points(recv, pieces); });
  const auto back = all_to_all(comm, answers);
  agree(comm, [&] {
    if (part.mesher) apply_answers(part, s, homes, back);
  });
}

// ---- step 4: numbering

/// A home's vertices (recv[r] from rank r) made unique in output order (mesh points by id, then
/// crossings by their endpoints' ids): their positions kept in `part`, the counts returned.
struct HomeVertices {
  std::vector<std::vector<VertexRec>> in;
  std::vector<std::vector<u32>> local_index;  // per record: its index among the home's points or edges
};

HomeVertices unique_vertices(Part& part, const std::vector<std::vector<char>>& recv) {
  struct At {
    const VertexRec* v;
    std::size_t rank, index;
  };
  HomeVertices hv;
  hv.in.resize(recv.size());
  hv.local_index.resize(recv.size());
  std::vector<At> all;
  for (std::size_t r = 0; r < recv.size(); ++r) {
    hv.in[r] = records_of<VertexRec>(recv[r]);
    hv.local_index[r].resize(hv.in[r].size());
    for (std::size_t i = 0; i < hv.in[r].size(); ++i) all.push_back({&hv.in[r][i], r, i});
  }
  const auto key = [](const VertexRec& v) { return std::tuple(v.lo != v.hi, v.lo, v.hi); };
  std::sort(all.begin(), all.end(), [&](const At& a, const At& b) { return key(*a.v) < key(*b.v); });
  for (std::size_t i = 0; i < all.size(); ++i) {
    const VertexRec& v = *all[i].v;
    const bool fresh = i == 0 || key(*all[i - 1].v) != key(v);
    if (!fresh && std::memcmp(all[i - 1].v->xyz, v.xyz, sizeof v.xyz) != 0)
      throw std::logic_error(fmt::format("numbering: vertex {}-{} has different positions on processes {} and {}", v.lo,
                                         v.hi, all[i - 1].rank, all[i].rank));
    auto& list = v.lo == v.hi ? part.home_points : part.home_edges;
    if (fresh) list.push_back({v.xyz[0], v.xyz[1], v.xyz[2]});
    hv.local_index[all[i].rank][all[i].index] = static_cast<u32>(list.size() - 1);
  }
  return hv;
}

/// Step 4 (collective, with its own agree steps): every surface vertex's output id.
void number(Part& part, MPI_Comm comm) {
  const Ranks rk = ranks(comm);
  std::vector<i64> keys;  // the lower global point id of each vertex
  for (const auto& s : part.vertex_sources) keys.push_back(part.merged.point_ids[static_cast<std::size_t>(s[0])]);
  std::vector<i64> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  const Homes homes(comm, sorted);
  std::vector<std::vector<char>> send(static_cast<std::size_t>(rk.size));
  for (std::size_t v = 0; v < part.vertex_sources.size(); ++v) {
    const auto& s = part.vertex_sources[v];
    VertexRec r{keys[v], part.merged.point_ids[static_cast<std::size_t>(s[1])], {}};
    std::memcpy(r.xyz, part.surface.points[v].data(), sizeof r.xyz);
    append_records<VertexRec>(send[static_cast<std::size_t>(homes.of(r.lo))], std::span<const VertexRec>(&r, 1));
  }
  const auto recv = all_to_all(comm, send);
  HomeVertices hv;
  agree(comm, [&] { hv = unique_vertices(part, recv); });
  const u64 points_before = exclusive_sum(comm, part.home_points.size());
  const u64 all_points = total(comm, part.home_points.size());
  const u64 edges_before = exclusive_sum(comm, part.home_edges.size());
  part.total_vertices = all_points + total(comm, part.home_edges.size());
  part.total_triangles = total(comm, part.surface.triangles.size());
  std::vector<std::vector<char>> answers(static_cast<std::size_t>(rk.size));
  agree(comm, [&] {
    if (part.total_vertices >= 0xffffffffull)
      throw std::invalid_argument(fmt::format("{} isosurface vertices: more than the 2^32-1 the output formats hold",
                                              part.total_vertices));
    for (std::size_t r = 0; r < hv.in.size(); ++r) {
      std::vector<u32> ids(hv.in[r].size());
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const bool point = hv.in[r][i].lo == hv.in[r][i].hi;
        ids[i] = static_cast<u32>((point ? points_before : all_points + edges_before) + hv.local_index[r][i]);
      }
      append_records<u32>(answers[r], ids);
    }
  });
  const auto back = all_to_all(comm, answers);
  agree(comm, [&] {
    std::vector<std::vector<u32>> ids(back.size());
    for (std::size_t r = 0; r < back.size(); ++r) ids[r] = records_of<u32>(back[r]);
    std::vector<std::size_t> next(back.size(), 0);
    part.ids.resize(keys.size());
    for (std::size_t v = 0; v < keys.size(); ++v) {
      const auto h = static_cast<std::size_t>(homes.of(keys[v]));
      if (next[h] >= ids[h].size()) throw std::logic_error("numbering: a home answered fewer vertices than it was sent");
      part.ids[v] = ids[h][next[h]++];
    }
  });
}

// ---- step 5: the file

void write_file(Part& part, MPI_Comm comm, const MpiOutput& output, const std::filesystem::path& file) {
  const Ranks rk = ranks(comm);
  std::unique_ptr<formats::SurfaceEncoder> enc;
  std::array<Section, 5> s;  // header, the homes' points, the homes' crossings, triangles, footer
  agree(comm, [&] {
    enc = formats::SurfaceEncoder::make(formats::surface_format_from_path(output.target), output.options, false);
    if (rk.rank == 0) enc->header(s[0].head, part.total_vertices, part.total_triangles);
    enc->vertices(s[1].head, part.home_points, {});
    enc->vertices(s[2].head, part.home_edges, {});
    enc->triangles(s[3].head, part.surface, part.ids);
    if (rk.rank == rk.size - 1) enc->footer(s[4].head);
  });
  write_sections(comm, s, file, output.target);
}

mesher::UnstructuredMeshStats reduce(MPI_Comm comm, const Part& part, std::size_t polyhedron_types) {
  const auto& s = part.stats;
  std::vector<u64> c = {s.cells_meshed,       s.mirrored_cells,   s.skipped_lower_dimensional, s.skipped_degenerate,
                        s.skipped_inverted,   s.skipped_nonconvex, s.skipped_unsupported,      s.skipped_nonfinite,
                        s.edges,              s.boundary_faces,   s.snapped_vertices,          s.triangles,
                        s.boundary_triangles, s.duplicate_pairs};
  c.insert(c.end(), s.cells_by_type.begin(), s.cells_by_type.end());
  double t[8] = {s.classify_s, s.tables_s, s.edges_s, s.faces_s, s.snap_s, s.extract_s, s.position_s, s.mesh_s};
  MPI_Allreduce(MPI_IN_PLACE, c.data(), static_cast<int>(c.size()), MPI_UINT64_T, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, t, 8, MPI_DOUBLE, MPI_MAX, comm);
  mesher::UnstructuredMeshStats r;
  u64* counts[] = {&r.cells_meshed,       &r.mirrored_cells,   &r.skipped_lower_dimensional, &r.skipped_degenerate,
                   &r.skipped_inverted,   &r.skipped_nonconvex, &r.skipped_unsupported,      &r.skipped_nonfinite,
                   &r.edges,              &r.boundary_faces,   &r.snapped_vertices,          &r.triangles,
                   &r.boundary_triangles, &r.duplicate_pairs};
  std::size_t i = 0;
  for (u64* x : counts) *x = c[i++];
  for (auto& x : r.cells_by_type) x = c[i++];
  double* times[] = {&r.classify_s, &r.tables_s, &r.edges_s, &r.faces_s, &r.snap_s, &r.extract_s, &r.position_s, &r.mesh_s};
  for (int k = 0; k < 8; ++k) *times[k] = t[k];
  r.vertices = part.total_vertices;
  r.polyhedron_types = polyhedron_types;
  return r;
}

}  // namespace

MpiUnstructuredStats mesh_partitioned_mpi(MPI_Comm comm, std::size_t pieces,
                                          const std::function<GridPiece(std::size_t)>& read_piece,
                                          const mesher::UnstructuredMeshOptions& options, const MpiOutput& output) {
  const Ranks rk = ranks(comm);
  const std::filesystem::path file = broadcast_string(comm, output.path.string());
  const auto t_start = Clock::now();
  Part part;
  part.options = options;
  if (rk.rank != 0) part.options.progress = {};
  agree(comm, [&] { read_and_label(part, comm, pieces, read_piece); });
  const double t_read = seconds_since(t_start);
  const std::set<std::string> ptypes = all_polyhedron_types(comm, part);
  agree(comm, [&] {
    if (rk.size == 1) return;
    for (const auto& n : ptypes)
      if (n.rfind("polyhedron-", 0) == 0)
        throw std::invalid_argument(
            "the mesh has polyhedra of a type with no catalogue table, whose generated table comes from the first such "
            "cell a process sees, so processes could differ: mesh it on one process");
  });
  auto t0 = Clock::now();
  halo(part, comm, pieces);
  double t_exchange = seconds_since(t0);
  agree(comm, [&] {
    if (part.mesher) part.surface = part.mesher->extract(&part.stats);
  });
  t0 = Clock::now();
  number(part, comm);
  t_exchange += seconds_since(t0);
  t0 = Clock::now();
  if (is_pvtp(output.target)) {
    write_pieces(comm, part.surface, output.target, file, output.options, false);
  } else {
    write_file(part, comm, output, file);
  }
  const double t_write = seconds_since(t0);
  MpiUnstructuredStats out;
  out.mesh = reduce(comm, part, ptypes.size());
  out.mesh.mesh_s = seconds_since(t_start);
  out.processes = rk.size;
  out.pieces = pieces;
  out.ghost_cells = total(comm, part.merged.grid.num_cells() - part.merged.own_cells);
  double t[3] = {t_read, t_exchange, t_write};
  MPI_Allreduce(MPI_IN_PLACE, t, 3, MPI_DOUBLE, MPI_MAX, comm);
  out.read_s = t[0];
  out.exchange_s = t[1];
  out.write_s = t[2];
  return out;
}

}  // namespace snapmc::mpi
