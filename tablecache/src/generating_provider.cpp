#include <snapmc/tablecache/generating_provider.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <snapmc/cells/catalogue.hpp>
#include <snapmc/formats/xit.hpp>
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/tablegen/generate.hpp>

namespace snapmc::tablecache {

GeneratingTableProvider::GeneratingTableProvider(std::filesystem::path cache_dir, int threads)
    : dir_(std::move(cache_dir)), threads_(threads) {}

std::size_t GeneratingTableProvider::generated() const {
  std::lock_guard lock(mutex_);
  return generated_;
}
std::size_t GeneratingTableProvider::loaded() const {
  std::lock_guard lock(mutex_);
  return loaded_;
}

cells::Cell polyhedron_reference_cell(const mesher::CellSignature& sig) {
  const auto n = static_cast<std::size_t>(sig.num_vertices);
  if (sig.sample_points.size() != n || n < 4)
    throw std::invalid_argument("polyhedron type " + sig.name + ": expected " + std::to_string(n) +
                                " sample points, got " + std::to_string(sig.sample_points.size()));
  std::array<double, 3> lo{}, hi{};
  for (int d = 0; d < 3; ++d) {
    lo[d] = hi[d] = sig.sample_points[0][d];
    for (const auto& p : sig.sample_points) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  if (!(extent > 0) || !std::isfinite(extent))
    throw std::invalid_argument("polyhedron type " + sig.name + ": sample cell has no extent");
  std::string last_error = "faces differ from the polyhedron's";
  for (double steps : {64.0, 256.0, 1024.0, 4096.0, 65536.0, 1048576.0}) {
    std::vector<cells::IPoint> pts;
    for (const auto& p : sig.sample_points) {
      cells::IPoint q{};
      for (int d = 0; d < 3; ++d) q[d] = 2 * static_cast<std::int64_t>(std::llround((p[d] - lo[d]) / extent * steps));
      pts.push_back(q);
    }
    try {
      cells::Cell cell = cells::make_cell(sig.name, pts);
      if (cell.num_vertices() == sig.num_vertices && mesher::same_faces_up_to_orientation(cell.facets, sig.faces))
        return cell;
    } catch (const std::invalid_argument& e) {
      last_error = e.what();
    }
  }
  throw std::invalid_argument("polyhedron type " + sig.name + " (" + std::to_string(n) +
                              " vertices): cannot build an exact convex reference cell with the same faces from "
                              "the cell's rounded coordinates (" + last_error + ")");
}

const tablegen::IsoTable& GeneratingTableProvider::table_for(const mesher::CellSignature& sig) const {
  if (!sig.is_polyhedron_type())
    if (const auto* t = mesher::builtin_table(sig.name, tablegen::Labels::Ternary)) return *t;
  std::lock_guard lock(mutex_);
  if (auto it = cache_.find(sig.name); it != cache_.end()) return *it->second;

  cells::Cell cell;
  if (sig.is_polyhedron_type()) {
    cell = polyhedron_reference_cell(sig);
  } else {
    cells::CellKind kind{};
    try {
      kind = cells::parse_cell_kind(sig.name);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("no isosurface table for cell type '" + sig.name + "': " + e.what());
    }
    cell = cells::reference_cell(kind);
  }
  const auto expected = tablegen::num_entries(tablegen::Labels::Ternary, cell.num_vertices());
  const auto usable = [&](const tablegen::IsoTable& t) {
    return t.labels == tablegen::Labels::Ternary && t.num_entries() == expected &&
           t.cell.num_vertices() == cell.num_vertices() && mesher::same_faces_up_to_orientation(t.cell.facets, cell.facets);
  };
  std::unique_ptr<tablegen::IsoTable> table;
  const std::filesystem::path file = dir_.empty() ? std::filesystem::path{} : dir_ / (sig.name + ".xit");
  if (!file.empty() && std::filesystem::exists(file)) {
    try {
      auto t = std::make_unique<tablegen::IsoTable>(formats::read_xit(file));
      if (usable(*t)) {
        table = std::move(t);
        ++loaded_;
      }
    } catch (const std::exception&) {
      // an unreadable cache file is regenerated and overwritten below
    }
  }
  if (!table) {
    tablegen::GenerateOptions go;
    go.labels = tablegen::Labels::Ternary;
    go.orientation = tablegen::Orientation::TowardNegative;
    go.threads = threads_;
    table = std::make_unique<tablegen::IsoTable>(tablegen::generate_table(cell, go));
    ++generated_;
    if (!file.empty()) {
      std::filesystem::create_directories(dir_);
      formats::write_xit(file, *table);
    }
  }
  return *cache_.emplace(sig.name, std::move(table)).first->second;
}

}  // namespace snapmc::tablecache
