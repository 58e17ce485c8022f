// Unstructured meshes: snapmc::UnstructuredGrid as a Python class (read from a file by the
// formats readers, or built from VTK-convention arrays by formats::unstructured_from_vtk, which
// converts them exactly as the readers convert a file), and its isosurface by
// mesher::mesh_unstructured with the tables the CLI uses (tablecache::GeneratingTableProvider).

#include "common.hpp"

#include <cstring>
#include <memory>

#include <snapmc/core/threads.hpp>
#include <snapmc/core/unstructured_grid.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>
#include <snapmc/tablecache/generating_provider.hpp>

namespace snapmc::python {
namespace {

using GridPtr = std::shared_ptr<UnstructuredGrid>;

std::vector<std::int64_t> int64s(const py::object& a, const char* what) {
  if (a.is_none()) return {};
  const auto arr = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!arr || arr.ndim() != 1) throw py::value_error(std::string(what) + " must be a 1-D array of integers");
  return {arr.data(), arr.data() + arr.size()};
}

/// A read-only NumPy view of `data` kept alive by `owner` (the Python grid object).
template <class T>
py::array view_of(const T* data, std::vector<py::ssize_t> shape, const py::handle& owner) {
  py::array a(py::dtype::of<T>(), std::move(shape), data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// A read-only property: the NumPy view of one of the grid's 1-D vectors.
template <class T>
py::cpp_function vector_property(std::vector<T> UnstructuredGrid::*member) {
  return py::cpp_function([member](py::object self) {
    const auto& v = self.cast<const UnstructuredGrid&>().*member;
    return view_of(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
  });
}

GridPtr grid_from_vtk(const py::array& points, const py::object& cell_types, const py::object& offsets,
                      const py::object& connectivity, const py::object& point_data, const py::object& faces,
                      const py::object& faceoffsets, const std::string& source) {
  const auto pts = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!pts || pts.ndim() != 2 || pts.shape(1) != 3) throw py::value_error("points must be an (n, 3) array of numbers");
  std::vector<std::array<double, 3>> p(static_cast<std::size_t>(pts.shape(0)));
  if (!p.empty()) std::memcpy(p.data(), pts.data(), p.size() * sizeof(p[0]));
  formats::VtkCells cells{int64s(cell_types, "cell_types"), int64s(offsets, "offsets"),
                          int64s(connectivity, "connectivity"), int64s(faces, "faces"),
                          int64s(faceoffsets, "faceoffsets")};
  std::vector<PointField> fields;
  if (!point_data.is_none())
    for (const auto& [k, v] : point_data.cast<py::dict>()) {
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
      if (!a || a.ndim() < 1 || a.ndim() > 2)
        throw py::value_error("point_data['" + py::str(k).cast<std::string>() + "'] must be a 1-D or 2-D array of numbers");
      PointField f{py::str(k).cast<std::string>(), a.ndim() == 2 ? static_cast<int>(a.shape(1)) : 1,
                   std::vector<double>(a.data(), a.data() + a.size())};
      if (a.shape(0) != pts.shape(0))
        throw py::value_error("point_data['" + f.name + "'] has " + std::to_string(a.shape(0)) + " rows for " +
                              std::to_string(pts.shape(0)) + " points");
      fields.push_back(std::move(f));
    }
  return std::make_shared<UnstructuredGrid>(
      formats::unstructured_from_vtk(std::move(p), std::move(cells), std::move(fields), source));
}

py::dict contour_grid(const GridPtr& g, double isovalue, const std::string& field, double snap, bool manifold,
                      bool keep_pillows, bool improve, double target_angle, int threads,
                      const std::string& table_cache) {
  if (threads < 0) throw py::value_error("threads must be >= 0 (0 = all cores)");
  mesher::UnstructuredMeshStats st;
  SurfaceMesh mesh;
  std::uint64_t generated = 0;
  repair::ManifoldResult mr;
  repair::PillowRemoval pr;
  mesher::ImproveStats is;
  {
    py::gil_scoped_release nogil;
    tablecache::GeneratingTableProvider tables(table_cache, threads);
    mesher::UnstructuredMeshOptions o;
    o.isovalue = isovalue;
    o.field = field;
    o.snap = snap;
    o.tables = &tables;
    o.threads = threads;
    mesh = mesher::mesh_unstructured(*g, o, &st);
    generated = tables.generated();
    if (manifold) {
      mr = with_threads(threads, [&] { return repair::make_manifold(std::move(mesh)); });
      mesh = std::move(mr.mesh);
      if (!keep_pillows) {
        pr = repair::remove_pillows(std::move(mesh));
        mesh = std::move(pr.mesh);
      }
    }
    if (improve) {  // against the field's linear interpolant per tetrahedron (other cells' vertices stay)
      mesher::ImproveOptions io;
      io.target_angle_deg = target_angle;
      io.threads = threads;
      mesh = mesher::improve_mesh(std::move(mesh), *mesher::unstructured_iso_field(*g, field, isovalue), io, &is);
    }
  }
  py::dict stats;
  stats["triangles"] = mesh.triangles.size();
  stats["vertices"] = mesh.points.size();
  stats["snapped_vertices"] = st.snapped_vertices;
  stats["cells_meshed"] = st.cells_meshed;
  stats["mirrored_cells"] = st.mirrored_cells;
  stats["skipped_lower_dimensional_cells"] = st.skipped_lower_dimensional;
  stats["skipped_degenerate_cells"] = st.skipped_degenerate;
  stats["skipped_inverted_cells"] = st.skipped_inverted;
  stats["skipped_nonconvex_cells"] = st.skipped_nonconvex;
  stats["skipped_unsupported_cells"] = st.skipped_unsupported;
  stats["skipped_nonfinite_cells"] = st.skipped_nonfinite;
  stats["boundary_triangles"] = st.boundary_triangles;
  stats["duplicate_pairs"] = st.duplicate_pairs;
  stats["tables_generated"] = generated;
  stats["mesh_s"] = st.mesh_s;
  if (manifold) {
    stats["manifold_vertices_split"] = mr.vertices_split;
    stats["manifold_edges_unglued"] = mr.edges_unglued;
    if (!keep_pillows) stats["pillow_triangles_removed"] = pr.triangles_removed;
  }
  if (improve) add_improve_stats(stats, is);
  py::dict out;
  out["points"] = points_array(mesh.points);
  out["faces"] = triangles_array(mesh.triangles);
  out["stats"] = stats;
  return out;
}

}  // namespace

void bind_unstructured(py::module_& m) {
  py::class_<UnstructuredGrid, GridPtr>(m, "UnstructuredGrid", R"doc(An unstructured mesh with point fields
(snapmc::UnstructuredGrid), cells in snapmc's reference vertex orders: hexahedra in bit order
(VTK's 12 is reordered by {0,1,3,2,4,5,7,6}), quadratic cells reduced to their corners, other cells
as VTK lists them. Built by read_unstructured(path) or from_vtk(...). The arrays are read-only
views of the grid's own memory.)doc")
      .def_static("from_vtk", &grid_from_vtk, py::arg("points"), py::arg("cell_types"), py::arg("offsets"),
                  py::arg("connectivity"), py::kw_only(), py::arg("point_data") = py::none(),
                  py::arg("faces") = py::none(), py::arg("faceoffsets") = py::none(), py::arg("source") = "arrays",
                  R"doc(A grid from VTK-convention arrays (VTK cell type ids and vertex orders; offsets: the end of
each cell in connectivity, or num_cells + 1 prefix sums from 0; point_data: name -> (n,) or (n, k)
array; polyhedra by faces/faceoffsets as in a .vtu), checked and converted exactly as a .vtu file
is read (formats::unstructured_from_vtk). FormatError naming the cell otherwise.)doc")
      .def_property_readonly("num_points", &UnstructuredGrid::num_points)
      .def_property_readonly("num_cells", &UnstructuredGrid::num_cells)
      .def_property_readonly(
          "points",
          [](py::object self) {
            const auto& g = self.cast<const UnstructuredGrid&>();
            return view_of(g.points.empty() ? nullptr : g.points.front().data(),
                           {static_cast<py::ssize_t>(g.points.size()), 3}, self);
          },
          "(n, 3) float64")
      .def_property_readonly("cell_types", vector_property(&UnstructuredGrid::cell_types),
                             "(c,) uint8 VTK type ids (quadratic cells stored as their linear type)")
      .def_property_readonly("offsets", vector_property(&UnstructuredGrid::offsets),
                             "(c + 1,) int64 prefix sums into connectivity")
      .def_property_readonly("connectivity", vector_property(&UnstructuredGrid::connectivity),
                             "int64 point ids, reference vertex orders")
      .def_property_readonly(
          "point_data",
          [](py::object self) {
            const auto& g = self.cast<const UnstructuredGrid&>();
            py::dict d;
            for (const auto& f : g.point_fields) {
              const auto n = static_cast<py::ssize_t>(g.points.size());
              d[py::str(f.name)] = f.components == 1 ? view_of(f.values.data(), {n}, self)
                                                     : view_of(f.values.data(), {n, f.components}, self);
            }
            return d;
          },
          "name -> (n,) or (n, k) float64, in file order")
      .def(
          "with_field",
          [](const UnstructuredGrid& g, const std::string& name, const py::array& values) {
            const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
            if (!a || a.ndim() != 1 || a.shape(0) != static_cast<py::ssize_t>(g.points.size()))
              throw py::value_error("field: expected " + std::to_string(g.points.size()) +
                                    " values (one per point)");
            auto out = std::make_shared<UnstructuredGrid>(g);
            std::erase_if(out->point_fields, [&](const PointField& f) { return f.name == name; });  // replaced
            out->point_fields.push_back(PointField{name, 1, std::vector<double>(a.data(), a.data() + a.size())});
            return out;
          },
          py::arg("name"), py::arg("values"), "A copy of the grid with one more (scalar) point field (replacing one of that name).")
      .def_property_readonly("has_polyhedra", [](const UnstructuredGrid& g) { return !g.face_offsets.empty(); })
      .def("contour", &contour_grid, py::arg("isovalue"), py::kw_only(), py::arg("field") = "", py::arg("snap") = 0.0,
           py::arg("manifold") = false, py::arg("keep_pillows") = false, py::arg("improve") = false,
           py::arg("target_angle") = 20.0, py::arg("threads") = 0,
           py::arg("table_cache") = "",
           R"doc(Isosurface by mesher::mesh_unstructured (as `snapmc mesh FILE`): field by name ('' = the first
scalar one), SnapMC snap γ, tables for unusual cells generated on demand (cached as .xit in
table_cache if given); manifold: make_manifold then remove_pillows unless keep_pillows; improve:
then mesher::improve_mesh to target_angle degrees against the field's linear interpolant per
tetrahedron (as `snapmc mesh FILE --improve`). Returns a dict: points (n, 3) float64, faces (m, 3)
int32 facing '-', stats. The GIL is released.)doc");
  m.def("read_unstructured", [](const std::filesystem::path& path) { return std::make_shared<UnstructuredGrid>(formats::read_unstructured(path)); },
        py::arg("path"), "An UnstructuredGrid from .vtu, .vtk (UNSTRUCTURED_GRID) or .msh (formats::read_unstructured).");
}

}  // namespace snapmc::python
