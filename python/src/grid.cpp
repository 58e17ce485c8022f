// Regular grids: a NumPy array meshed in place by mesher::mesh_grid (through a VolumeView, no
// copy), the vertex values, the optional manifold repair, and the result turned into arrays in the
// array's own axis order. The scikit-image conventions (argument checks, dtypes, orientation names)
// are the Python layer's (snapmc/_marching_cubes.py); this file only wires.
//
// Axes. A Volume is x fastest. A C-ordered array a[i0, i1, i2] has axis 2 fastest, so it is the
// grid with x = axis 2, y = axis 1, z = axis 0; a Fortran-ordered one has x = axis 0. Points come
// back as (axis 0, axis 1, axis 2) coordinates either way; for a C-ordered array that swaps x and
// z, a reflection, so the triangles' orientation is flipped back where asked.

#include "common.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <snapmc/core/iso_table.hpp>
#include <snapmc/core/threads.hpp>
#include <snapmc/core/volume.hpp>
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>
#include <snapmc/mesher/value_range.hpp>
#include <snapmc/mesher/vertex_values.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>

namespace snapmc::python {
namespace {

/// A 3-D array seen as a volume: the view and how its axes map to x, y, z.
struct ArrayVolume {
  VolumeView view;
  bool reversed = false;                   ///< C order: x = axis 2 (else F order: x = axis 0)
  std::array<py::ssize_t, 3> shape{};      ///< array axes
  std::array<py::ssize_t, 3> strides{};    ///< array axes, in elements
};

template <class T>
ScalarSpan span_of(const py::array& a) {
  return std::span<const T>(static_cast<const T*>(a.data()), static_cast<std::size_t>(a.size()));
}

ScalarSpan values_span(const py::array& a) {
  const py::dtype dt = a.dtype();
  const char kind = dt.kind();
  const auto size = dt.itemsize();
  if (kind == 'u' && size == 1) return span_of<std::uint8_t>(a);
  if (kind == 'i' && size == 1) return span_of<std::int8_t>(a);
  if (kind == 'u' && size == 2) return span_of<std::uint16_t>(a);
  if (kind == 'i' && size == 2) return span_of<std::int16_t>(a);
  if (kind == 'u' && size == 4) return span_of<std::uint32_t>(a);
  if (kind == 'i' && size == 4) return span_of<std::int32_t>(a);
  if (kind == 'u' && size == 8) return span_of<std::uint64_t>(a);
  if (kind == 'i' && size == 8) return span_of<std::int64_t>(a);
  if (kind == 'f' && size == 4) return span_of<float>(a);
  if (kind == 'f' && size == 8) return span_of<double>(a);
  throw py::value_error("volume dtype " + py::str(py::handle(dt)).cast<std::string>() +
                        " is not one of int8, uint8, int16, uint16, int32, uint32, int64, uint64, float32, float64");
}

ArrayVolume array_volume(const py::array& a, const std::array<double, 3>& spacing, const std::array<double, 3>& origin) {
  if (a.ndim() != 3) throw py::value_error("the volume must be a 3-D array, got " + std::to_string(a.ndim()) + "-D");
  if (!a.dtype().attr("isnative").cast<bool>())
    throw py::value_error("the volume's byte order is not the machine's: convert it first (a.astype(a.dtype.newbyteorder('=')))");
  ArrayVolume v;
  const bool c = (a.flags() & py::array::c_style) != 0, f = (a.flags() & py::array::f_style) != 0;
  if (!c && !f) throw py::value_error("the volume must be C- or Fortran-contiguous (np.ascontiguousarray copies it)");
  v.reversed = c;
  for (int i = 0; i < 3; ++i) {
    v.shape[i] = a.shape(i);
    v.strides[i] = a.strides(i) / a.itemsize();
  }
  for (int i = 0; i < 3; ++i) {
    const int ax = v.reversed ? 2 - i : i;  // array axis of grid axis i
    v.view.dims[i] = a.shape(ax);
    v.view.spacing[i] = spacing[ax];
    v.view.origin[i] = origin[ax];
  }
  v.view.values = values_span(a);
  return v;
}

/// The cell mask in the volume's layout (GridMeshOptions::cell_mask): `mask` has one entry per
/// cell (the volume's shape minus one along every axis), cell = its lowest corner. Borrowed when
/// it is laid out like the volume (e.g. m[1:, 1:, 1:] of a mask ordered like it), else copied
/// into `copy`.
const std::uint8_t* cell_mask_of(const py::array& mask, const ArrayVolume& v, std::vector<std::uint8_t>& copy) {
  if (mask.ndim() != 3 || mask.itemsize() != 1)
    throw py::value_error("cell_mask must be a 3-D bool or uint8 array");
  bool same_layout = true;
  for (int i = 0; i < 3; ++i) {
    if (mask.shape(i) != std::max<py::ssize_t>(v.shape[i] - 1, 0))
      throw py::value_error("cell_mask must have one entry per cell: shape " + std::to_string(v.shape[0] - 1) + "x" +
                            std::to_string(v.shape[1] - 1) + "x" + std::to_string(v.shape[2] - 1));
    same_layout &= mask.shape(i) <= 1 || mask.strides(i) == v.strides[i];
  }
  if (same_layout) return static_cast<const std::uint8_t*>(mask.data());
  copy.assign(static_cast<std::size_t>(v.shape[0] * v.shape[1] * v.shape[2]), 0);
  const auto* src = static_cast<const std::uint8_t*>(mask.data());
  for (py::ssize_t i = 0; i < mask.shape(0); ++i)
    for (py::ssize_t j = 0; j < mask.shape(1); ++j)
      for (py::ssize_t k = 0; k < mask.shape(2); ++k)
        copy[static_cast<std::size_t>(i * v.strides[0] + j * v.strides[1] + k * v.strides[2])] =
            src[i * mask.strides(0) + j * mask.strides(1) + k * mask.strides(2)] != 0;
  return copy.data();
}

const tablegen::IsoTable& table_of(const py::object& table) {
  if (py::isinstance<py::str>(table)) {
    const auto name = table.cast<std::string>();
    if (name == "extended") return mesher::cube_table(tablegen::Labels::Ternary);
    if (name == "classic") return mesher::cube_table(tablegen::Labels::Binary);
    throw py::value_error("table must be 'extended', 'classic' or a cube IsoTable, got '" + name + "'");
  }
  return table.cast<const tablegen::IsoTable&>();
}

/// A NumPy array of `shape` (C order) over the memory of `v`, which it takes over: an element
/// type of the same size and layout as T (e.g. std::array<std::uint32_t, 3> for int32 rows).
template <class T, class V>
py::array adopt(std::vector<V>&& v, std::vector<py::ssize_t> shape) {
  static_assert(sizeof(V) % sizeof(T) == 0);
  auto* owned = new std::vector<V>(std::move(v));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<V>*>(p); });
  return py::array(py::dtype::of<T>(), std::move(shape), reinterpret_cast<const T*>(owned->data()), owner);
}

/// Parallel loop over [0, n) (the conversions of big outputs).
template <class Fn>
void parallel(std::size_t n, Fn&& fn) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) fn(i);
  });
}

/// Per-point values after a step that renumbered the points: new point i was old point src[i].
void follow_points(std::vector<float>& vals, const std::vector<std::uint32_t>& src) {
  std::vector<float> v2(src.size());
  for (std::size_t i = 0; i < v2.size(); ++i) v2[i] = vals[src[i]];
  vals = std::move(v2);
}

/// The quality pass on the finished mesh (mesher::improve_mesh against the array's trilinear
/// interpolant, which also turns the normals of the vertices it moves); vertex values follow
/// their vertices. With `reference` (keep_components: the unsnapped surface) the pass keeps it
/// within `reference_distance` of the output, as `snapmc mesh --keep-components --improve`.
mesher::ImproveStats improve_in_place(const VolumeView& view, double isovalue, double target_angle, int threads,
                                      SurfaceMesh& mesh, std::vector<float>* vals, const SurfaceMesh* reference,
                                      double reference_distance) {
  const auto field = mesher::grid_iso_field(view, isovalue);
  mesher::ImproveOptions io;
  io.target_angle_deg = target_angle;
  io.threads = threads;
  io.reference = reference;
  io.reference_distance = reference_distance;
  std::vector<std::uint32_t> src;
  io.source_point = &src;
  mesher::ImproveStats is;
  mesh = mesher::improve_mesh(std::move(mesh), *field, io, &is);
  if (vals) follow_points(*vals, src);
  return is;
}

py::dict mesh_array(const py::array& values, double isovalue, std::array<double, 3> spacing,
                    std::array<double, 3> origin, const py::object& table, double snap, const py::object& cell_mask,
                    bool normals, bool vertex_values, bool manifold, bool keep_pillows, bool keep_components,
                    bool improve, double target_angle, const std::string& points_dtype,
                    const std::string& faces_toward, int threads) {
  if (points_dtype != "float32" && points_dtype != "float64")
    throw py::value_error("points_dtype must be 'float32' or 'float64'");
  if (faces_toward != "negative" && faces_toward != "positive")
    throw py::value_error("faces_toward must be 'negative' or 'positive'");
  if (threads < 0) throw py::value_error("threads must be >= 0 (0 = all cores)");
  const ArrayVolume av = array_volume(values, spacing, origin);
  if (improve && !cell_mask.is_none())
    throw py::value_error("improve cannot be combined with a cell mask (the pass may move a vertex into a neighbouring cell)");
  if (keep_components && !(snap > 0)) throw py::value_error("keep_components applies with snap > 0 only");
  if (keep_components && !cell_mask.is_none())
    throw py::value_error("keep_components cannot be combined with a cell mask (it needs the whole grid)");
  std::vector<std::uint8_t> mask_copy;
  const std::uint8_t* mask = cell_mask.is_none() ? nullptr : cell_mask_of(cell_mask.cast<py::array>(), av, mask_copy);

  mesher::GridMeshOptions o;
  o.isovalue = isovalue;
  o.snap = snap;
  o.table = &table_of(table);
  o.normals = normals;
  o.cell_mask = mask;
  o.keep_components = keep_components;
  o.threads = threads;
  std::vector<std::uint64_t> keys;
  if (vertex_values) o.vertex_keys = &keys;
  mesher::GridMeshStats st;
  SurfaceMesh mesh;
  std::vector<float> vals;
  py::dict stats;
  repair::ManifoldResult mr;
  repair::PillowRemoval pr;
  mesher::ImproveStats is;
  std::optional<SurfaceMesh> unsnapped;  // keep_components + improve: what the pass keeps within one grid unit
  {
    py::gil_scoped_release nogil;
    mesh = mesher::mesh_grid(av.view, o, &st);
    if (keep_components && improve) {
      mesher::GridMeshOptions ref = o;  // (without this mesh's outputs: keys, progress)
      ref.snap = 0, ref.keep_components = false, ref.normals = false;
      ref.vertex_keys = nullptr;
      ref.progress = {};
      unsnapped = mesher::mesh_grid(av.view, ref);
    }
    if (vertex_values) vals = mesher::vertex_cell_ranges(av.view, keys, isovalue, mask, threads);
    if (manifold) {
      mr = with_threads(threads, [&] { return repair::make_manifold(std::move(mesh)); });
      mesh = std::move(mr.mesh);
      if (vertex_values) follow_points(vals, mr.source_point);
      if (!keep_pillows) {
        pr = repair::remove_pillows(std::move(mesh));
        mesh = std::move(pr.mesh);
        if (vertex_values) follow_points(vals, pr.kept_points);
      }
    }
    if (improve)
      is = improve_in_place(av.view, isovalue, target_angle, threads, mesh, vertex_values ? &vals : nullptr,
                            unsnapped ? &*unsnapped : nullptr, std::min({spacing[0], spacing[1], spacing[2]}));
  }
  const std::size_t nv = mesh.points.size(), nt = mesh.triangles.size();
  if (nv > 0x7fffffffu) throw py::value_error("more than 2^31 - 1 vertices: indices do not fit int32");
  // Outputs in the array's axis order, triangles wound as asked (right-hand rule, in that frame).
  // The mesh's own vectors become the arrays where the layout allows (no second copy of a big
  // output): triangles (uint32 -> int32), normals, values, float64 points; float32 points are a
  // conversion.
  // The mesh faces the side its table's orientation names (xyz frame); a C-ordered array's frame
  // is xyz reflected, which turns that side over. Normals point to the side the triangles face:
  // they are turned to '-' for a table oriented toward '+'.
  const bool table_positive = o.table->orientation == tablegen::Orientation::TowardPositive;
  const bool facing_positive = av.reversed != table_positive;
  const bool flip = (facing_positive ? "positive" : "negative") != faces_toward;
  const bool f32 = points_dtype == "float32";
  std::vector<std::array<float, 3>> points32;
  {
    py::gil_scoped_release nogil;
    with_threads(threads, [&] {
      if (f32) points32.resize(nv);
      parallel(nv, [&](std::size_t i) {
        Point3& p = mesh.points[i];
        if (av.reversed) std::swap(p[0], p[2]);
        if (f32) points32[i] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
        if (normals && av.reversed) std::swap(mesh.normals[i][0], mesh.normals[i][2]);
        if (normals && table_positive)
          for (auto& c : mesh.normals[i]) c = -c;
      });
      if (flip) parallel(nt, [&](std::size_t t) { std::swap(mesh.triangles[t][1], mesh.triangles[t][2]); });
    });
  }
  const auto nvs = static_cast<py::ssize_t>(nv), nts = static_cast<py::ssize_t>(nt);
  py::array points = f32 ? adopt<float>(std::move(points32), {nvs, 3}) : adopt<double>(std::move(mesh.points), {nvs, 3});
  py::array faces = adopt<std::int32_t>(std::move(mesh.triangles), {nts, 3});
  py::object normals_out = normals ? py::object(adopt<float>(std::move(mesh.normals), {nvs, 3})) : py::none();
  py::object values_out = vertex_values ? py::object(adopt<float>(std::move(vals), {nvs})) : py::none();
  stats["triangles"] = nt;
  stats["vertices"] = nv;
  stats["snapped_vertices"] = st.snapped_vertices;
  stats["skipped_nonfinite_cells"] = st.skipped_nonfinite_cells;
  stats["boundary_triangles"] = st.boundary_triangles;
  stats["duplicate_pairs"] = st.duplicate_pairs;
  stats["mesh_s"] = st.mesh_s;
  if (keep_components) {
    stats["protected_components"] = st.protected_components;
    stats["reconnected_components"] = st.reconnected_components;
    stats["protected_vertices"] = st.protected_vertices;
    stats["lifted_vertices"] = st.lifted_vertices;
  }
  if (manifold) {
    stats["manifold_vertices_split"] = mr.vertices_split;
    stats["manifold_edges_unglued"] = mr.edges_unglued;
    stats["manifold_unpaired_triangles"] = mr.unpaired_triangles;
    if (!keep_pillows) stats["pillow_triangles_removed"] = pr.triangles_removed;
  }
  if (improve) add_improve_stats(stats, is);
  py::dict out;
  out["points"] = points;
  out["faces"] = faces;
  out["normals"] = normals_out;
  out["values"] = values_out;
  out["stats"] = stats;
  return out;
}

py::object value_range(const py::array& values, int threads) {
  if (threads < 0) throw py::value_error("threads must be >= 0 (0 = all cores)");
  const ArrayVolume av = array_volume(values, {1, 1, 1}, {0, 0, 0});
  std::optional<std::pair<double, double>> r;
  {
    py::gil_scoped_release nogil;
    r = mesher::finite_value_range(av.view, threads);
  }
  if (!r) return py::none();
  return py::make_tuple(r->first, r->second);
}

}  // namespace

void bind_grid(py::module_& m) {
  m.def("value_range", &value_range, py::arg("values"), py::kw_only(), py::arg("threads") = 0,
        "(min, max) of the finite values of a 3-D array (as mesh_array takes it), or None: "
        "mesher::finite_value_range, one parallel pass, the GIL released.");
  m.def("mesh_array", &mesh_array, py::arg("values"), py::arg("isovalue"), py::kw_only(),
        py::arg("spacing") = std::array<double, 3>{1, 1, 1}, py::arg("origin") = std::array<double, 3>{0, 0, 0},
        py::arg("table") = "extended", py::arg("snap") = 0.0, py::arg("cell_mask") = py::none(),
        py::arg("normals") = true, py::arg("vertex_values") = true, py::arg("manifold") = false,
        py::arg("keep_pillows") = false, py::arg("keep_components") = false, py::arg("improve") = false,
        py::arg("target_angle") = 20.0,
        py::arg("points_dtype") = "float64", py::arg("faces_toward") = "negative",
        py::arg("threads") = 0,
        R"doc(Isosurface of a 3-D NumPy array, meshed in place (C- or Fortran-contiguous, native byte order,
any of the ten scalar types of snapmc::Volume; no copy) by mesher::mesh_grid.

spacing and origin are per array axis. table: 'extended' ('-','=','+' cube table), 'classic'
(binary) or a cube IsoTable. cell_mask: None or a bool/uint8 array with one entry per cell
(shape minus one per axis; cell = its lowest corner), borrowed when laid out like the volume.
Returns a dict: points (n, 3) in array-axis order, float32 or float64; faces (m, 3) int32 wound
(right-hand rule, array frame) toward the 'negative' or 'positive' side, whatever the table's own
orientation; normals (n, 3) float32 toward '-' or None; values (n,) float32 (mesher::vertex_cell_ranges) or None; stats (counts).
manifold: repair::make_manifold, then repair::remove_pillows unless keep_pillows. keep_components
(with snap > 0, not with a cell_mask): GridMeshOptions::keep_components, snapping never makes a
component of either side vanish or split. improve: then mesher::improve_mesh to target_angle
degrees against the array's trilinear interpolant (not with a cell_mask; with keep_components
it keeps the unsnapped surface within the smallest spacing, as `snapmc mesh --keep-components
--improve`); values follow their vertices, moved vertices' normals are the interpolant's
gradient there. The GIL is released while meshing; threads = 0 uses every core.)doc");
}

}  // namespace snapmc::python
