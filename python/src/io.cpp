// Files: volumes (formats::read_volume: raw, NRRD, VTK legacy, VTI), surfaces
// (formats::read_surface / write_surface: PLY, OFF, OBJ, STL, VTP). A volume is handed to NumPy
// without a copy: the array's memory is the Volume's own vector, kept alive by the array.

#include "common.hpp"

#include <cstring>
#include <memory>
#include <optional>

#include <snapmc/core/volume.hpp>
#include <snapmc/formats/surface_io.hpp>
#include <snapmc/formats/volume_io.hpp>

namespace snapmc::python {
namespace {

/// The volume's values as a Fortran-ordered (nx, ny, nz) array (a[x, y, z], x fastest: the file's
/// own layout), owning `vol` through a capsule.
py::array volume_array(std::unique_ptr<Volume> vol) {
  const auto dims = vol->dims;
  py::array out = std::visit(
      [&](auto& vals) -> py::array {
        using T = typename std::decay_t<decltype(vals)>::value_type;
        const std::vector<py::ssize_t> shape{dims[0], dims[1], dims[2]};
        const std::vector<py::ssize_t> strides{static_cast<py::ssize_t>(sizeof(T)),
                                               static_cast<py::ssize_t>(sizeof(T)) * dims[0],
                                               static_cast<py::ssize_t>(sizeof(T)) * dims[0] * dims[1]};
        T* data = vals.data();
        py::capsule owner(vol.get(), [](void* p) { delete static_cast<Volume*>(p); });
        vol.release();
        return py::array(py::dtype::of<T>(), shape, strides, data, owner);
      },
      vol->values);
  return out;
}

py::tuple read_volume(const std::filesystem::path& path, const std::string& field, const std::optional<std::array<std::int64_t, 3>>& dims,
                      const std::string& type, const std::string& endian, const std::optional<std::array<double, 3>>& spacing,
                      const std::optional<std::array<double, 3>>& origin, std::int64_t header_bytes) {
  formats::RawOptions raw;
  raw.dims = dims;
  if (!type.empty()) {
    raw.type = formats::parse_scalar_type(type);
    if (!raw.type) throw py::value_error("dtype: unknown scalar type '" + type + "'");
  }
  if (endian != "little" && endian != "big") throw py::value_error("endian must be 'little' or 'big'");
  raw.endian = endian == "big" ? formats::Endian::Big : formats::Endian::Little;
  if (spacing) raw.spacing = *spacing;
  if (origin) raw.origin = *origin;
  raw.header_bytes = header_bytes;
  auto vol = std::make_unique<Volume>();
  {
    py::gil_scoped_release nogil;
    *vol = formats::read_volume(path, raw, field);
  }
  const auto sp = vol->spacing, org = vol->origin;
  const std::string name = vol->field_name;
  return py::make_tuple(volume_array(std::move(vol)), py::make_tuple(sp[0], sp[1], sp[2]),
                        py::make_tuple(org[0], org[1], org[2]), name);
}

py::tuple read_surface(const std::filesystem::path& path) {
  SurfaceMesh m;
  {
    py::gil_scoped_release nogil;
    m = formats::read_surface(path);
  }
  return py::make_tuple(points_array(m.points), triangles_array(m.triangles), normals_array(m));
}

void write_surface(const std::filesystem::path& path, const py::array& points, const py::array& faces, const py::object& normals,
                   bool ascii) {
  (void)formats::surface_format_from_path(path);  // an unknown extension before any work
  SurfaceMesh m = surface_from_arrays(points, faces, "write_surface");
  if (!normals.is_none()) {
    const auto n = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(normals);
    if (!n || n.ndim() != 2 || n.shape(1) != 3 || n.shape(0) != static_cast<py::ssize_t>(m.points.size()))
      throw py::value_error("write_surface: normals must be an (n, 3) array, one per point");
    m.normals.resize(m.points.size());
    if (!m.normals.empty()) std::memcpy(m.normals.data(), n.data(), m.normals.size() * sizeof(m.normals[0]));
  }
  formats::WriteOptions o;
  o.ascii = ascii;
  py::gil_scoped_release nogil;
  formats::write_surface(path, m, o);
}

}  // namespace

void bind_io(py::module_& m) {
  m.def("read_volume", &read_volume, py::arg("path"), py::kw_only(), py::arg("field") = "",
        py::arg("dims") = py::none(), py::arg("dtype") = "", py::arg("endian") = "little",
        py::arg("spacing") = py::none(), py::arg("origin") = py::none(), py::arg("header_bytes") = 0,
        R"doc(formats::read_volume: .raw .nrrd .nhdr .vtk .vti. Returns (array, spacing, origin, field name); the
array is the volume's own memory (no copy), Fortran-ordered with shape (nx, ny, nz): a[x, y, z].
dims/dtype/endian/spacing/origin/header_bytes apply to headerless .raw files.)doc");
  m.def("read_surface", &read_surface, py::arg("path"),
        "formats::read_surface (.ply .off .obj .stl .vtp): (points (n, 3) float64, faces (m, 3) int32, normals or None)");
  m.def("write_surface", &write_surface, py::arg("path"), py::arg("points"), py::arg("faces"), py::kw_only(),
        py::arg("normals") = py::none(), py::arg("ascii") = false,
        "formats::write_surface by extension (.ply .off .obj .stl .vtp), through a temporary file.");
}

}  // namespace snapmc::python
