// `snapmc info FILE`: what a file holds (volume, unstructured mesh, surface mesh or table).
#include "commands.hpp"
#include "input_kind.hpp"
#include "unstructured_input.hpp"

#include <snapmc/core/vtk_order.hpp>
#include <snapmc/formats/surface_io.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/formats/volume_io.hpp>
#include <snapmc/formats/volume_stream.hpp>
#include <snapmc/formats/xit.hpp>
#include <snapmc/mesher/value_range.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <type_traits>
#include <memory>
#include <variant>
#include <vector>

namespace snapmc::cli {

namespace {

const char* vtk_type_name(int t) {
  switch (t) {
    case cells::kVtkVertex: return "vertex";
    case cells::kVtkPolyVertex: return "poly-vertex";
    case cells::kVtkLine: return "line";
    case cells::kVtkPolyLine: return "poly-line";
    case cells::kVtkTriangle: return "triangle";
    case cells::kVtkTriangleStrip: return "triangle strip";
    case cells::kVtkPolygon: return "polygon";
    case cells::kVtkPixel: return "pixel";
    case cells::kVtkQuad: return "quad";
    case cells::kVtkTetra: return "tetra";
    case cells::kVtkVoxel: return "voxel";
    case cells::kVtkHexahedron: return "hexahedron";
    case cells::kVtkWedge: return "wedge";
    case cells::kVtkPyramid: return "pyramid";
    case cells::kVtkPentagonalPrism: return "pentagonal prism";
    case cells::kVtkHexagonalPrism: return "hexagonal prism";
    case cells::kVtkPolyhedron: return "polyhedron";
    default: return "other";
  }
}

/// The finite range (mesher::finite_value_range, in the values' own type) and the count of
/// NaN/Inf values, accumulated a run of planes at a time.
struct ValueRange {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t nonfinite = 0;
  void add(const VolumeView& run) {
    if (const auto r = mesher::finite_value_range(run)) {
      lo = std::min(lo, r->first);
      hi = std::max(hi, r->second);
    }
    std::visit(
        [&](const auto& vals) {
          using T = typename std::decay_t<decltype(vals)>::value_type;
          if constexpr (std::is_floating_point_v<T>)
            nonfinite += static_cast<std::size_t>(std::count_if(vals.begin(), vals.end(), [](T x) { return !std::isfinite(x); }));
        },
        run.values);
  }
};

void info_volume(const VolumeInfo& v, const ValueRange& r) {
  fmt::print("kind:       regular volume\n");
  fmt::print("dims:       {} x {} x {} ({} points)\n", v.dims[0], v.dims[1], v.dims[2], v.num_points());
  fmt::print("type:       {}\n", scalar_type_name(v.type));
  fmt::print("spacing:    {} {} {}\n", v.spacing[0], v.spacing[1], v.spacing[2]);
  fmt::print("origin:     {} {} {}\n", v.origin[0], v.origin[1], v.origin[2]);
  fmt::print("range:      [{}, {}]{}\n", r.lo, r.hi, r.nonfinite ? fmt::format(" ({} non-finite values)", r.nonfinite) : "");
  if (!v.field_name.empty()) fmt::print("field:      {}\n", v.field_name);
}

/// A volume of any size: read plane by plane where the encoding allows (64 MiB at a time), else whole.
void info_volume(const std::filesystem::path& p) {
  ValueRange r;
  std::unique_ptr<PlaneSource> src;
  try {
    src = formats::open_volume_stream(p);
  } catch (const formats::NotStreamable&) {
    const Volume v = formats::read_volume(p);
    r.add(view(v));
    info_volume(VolumeInfo{v.dims, v.spacing, v.origin, v.type(), v.field_name}, r);
    return;
  }
  const VolumeInfo& info = src->info();
  const std::int64_t step = std::max<std::int64_t>(1, (std::int64_t{64} << 20) / std::max<std::int64_t>(1, info.plane_bytes()));
  std::vector<std::byte> buf;
  for (std::int64_t k = 0; k < info.dims[2]; k += step) {
    const std::int64_t k1 = std::min(info.dims[2], k + step);
    buf.resize(static_cast<std::size_t>((k1 - k) * info.plane_bytes()));
    src->read_planes(k, k1, buf);
    r.add(VolumeView{{info.dims[0], info.dims[1], k1 - k}, info.spacing, info.origin, scalar_span(info.type, buf)});
  }
  info_volume(info, r);
}

void info_unstructured(const UnstructuredGrid& g) {
  fmt::print("kind:       unstructured mesh\n");
  fmt::print("points:     {}\n", g.num_points());
  fmt::print("cells:      {}\n", g.num_cells());
  std::map<int, std::size_t> by_type;
  for (auto t : g.cell_types) ++by_type[t];
  for (auto [t, c] : by_type) fmt::print("  {:>10} {} (VTK {})\n", c, vtk_type_name(t), t);
  for (const auto& f : g.point_fields) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < f.values.size(); i += static_cast<std::size_t>(f.components)) {
      if (!std::isfinite(f.values[i])) continue;
      lo = std::min(lo, f.values[i]);
      hi = std::max(hi, f.values[i]);
    }
    fmt::print("point field: {} ({} component{}), first component in [{}, {}]\n", f.name, f.components,
               f.components == 1 ? "" : "s", lo, hi);
  }
  for (const auto& a : g.other_arrays) fmt::print("other array: {}\n", a);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("info", "Print what a file holds: a volume, an unstructured mesh, a surface or a table");
  cmd->add_option("FILE", *file, "Input file")->required()->check(CLI::ExistingFile);
  cmd->callback([file] {
    const std::filesystem::path p(*file);
    const std::string e = lower_extension(p);
    fmt::print("file:       {}\n", p.string());
    if (e == ".xit") {
      const auto t = formats::read_xit(p);
      fmt::print("kind:       lookup table of a {} ({} entries, {} triangles)\n", t.cell.name, t.num_entries(), t.triangles.size());
    } else if (e == ".pvtu") {
      PiecesSummary ps;
      const UnstructuredGrid g = read_unstructured_input(p, &ps);
      fmt::print("partitioned: {} pieces, ghost level {}, {} ghost cells; global ids: points '{}', cells '{}'\n",
                 ps.pieces, ps.ghost_level, ps.ghost_cells, ps.point_ids.empty() ? "(by name)" : ps.point_ids,
                 ps.cell_ids.empty() ? "(none named)" : ps.cell_ids);
      info_unstructured(g);
    } else if (is_unstructured_input(p)) {
      info_unstructured(formats::read_unstructured(p));
    } else if (e == ".ply" || e == ".off" || e == ".obj" || e == ".stl" || e == ".vtp") {
      const auto m = formats::read_surface(p);
      fmt::print("kind:       surface mesh\npoints:     {}\ntriangles:  {}\n", m.num_points(), m.num_triangles());
    } else {
      info_volume(p);
    }
  });
}

}  // namespace snapmc::cli
