// The `_snapmc` extension module: the compiled core of the `snapmc` Python package. Each binding
// file registers one family (grid meshing, unstructured meshing, tables, I/O, quality); this file
// owns the module, the exception mapping and the array helpers they share.
//
// Exceptions: formats::FormatError (a file that cannot be read, or written, or holds something
// else than expected) -> snapmc.FormatError, a subclass of both OSError and ValueError (like
// io.UnsupportedOperation), so `except OSError` and `except ValueError` both catch a bad file;
// std::invalid_argument (a bad argument) -> ValueError, std::length_error -> ValueError,
// std::runtime_error -> RuntimeError (pybind11's defaults). Every message is the library's own.

#include "common.hpp"

#include <cstring>
#include <exception>

#include <snapmc/formats/error.hpp>

namespace snapmc::python {

py::array_t<std::int32_t> triangles_array(const std::vector<std::array<std::uint32_t, 3>>& tris) {
  auto a = new_array<std::int32_t>({static_cast<py::ssize_t>(tris.size()), 3});
  if (!tris.empty()) {
    for (const auto& t : tris)
      for (const auto v : t)
        if (v > 0x7fffffffu) throw py::value_error("more than 2^31 - 1 vertices: indices do not fit int32");
    std::memcpy(a.mutable_data(), tris.data(), tris.size() * sizeof(tris[0]));
  }
  return a;
}

SurfaceMesh surface_from_arrays(const py::array& points, const py::array& triangles, const std::string& what) {
  const auto pts = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  const auto tri = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(triangles);
  if (!pts || pts.ndim() != 2 || pts.shape(1) != 3)
    throw py::value_error(what + ": points must be an (n, 3) array of numbers");
  if (!tri || tri.ndim() != 2 || tri.shape(1) != 3)
    throw py::value_error(what + ": faces must be an (m, 3) array of vertex indices");
  SurfaceMesh m;
  const auto n = pts.shape(0);
  m.points.resize(static_cast<std::size_t>(n));
  if (n > 0) std::memcpy(m.points.data(), pts.data(), static_cast<std::size_t>(n) * sizeof(Point3));
  m.triangles.resize(static_cast<std::size_t>(tri.shape(0)));
  const std::int64_t* t = tri.data();
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const std::int64_t v = t[3 * i + static_cast<std::size_t>(c)];
      if (v < 0 || v >= n)
        throw py::value_error(what + ": face " + std::to_string(i) + " uses vertex " + std::to_string(v) +
                              ", outside [0, " + std::to_string(n) + ")");
      m.triangles[i][static_cast<std::size_t>(c)] = static_cast<std::uint32_t>(v);
    }
  return m;
}

py::object normals_array(const SurfaceMesh& mesh) {
  if (mesh.normals.empty()) return py::none();
  auto a = new_array<float>({static_cast<py::ssize_t>(mesh.normals.size()), 3});
  std::memcpy(a.mutable_data(), mesh.normals.data(), mesh.normals.size() * sizeof(mesh.normals[0]));
  return a;
}

}  // namespace snapmc::python

PYBIND11_MODULE(_snapmc, m) {
  namespace sp = snapmc::python;
  m.doc() = "Compiled core of the snapmc package (bindings only wire the C++ libraries); use the `snapmc` package.";
  m.attr("__version__") = SNAPMC_VERSION;
  // snapmc.FormatError(OSError, ValueError); re-exported by the package.
  static PyObject* format_error = [] {
    pybind11::tuple bases = pybind11::make_tuple(pybind11::handle(PyExc_OSError), pybind11::handle(PyExc_ValueError));
    return PyErr_NewExceptionWithDoc("snapmc.FormatError",
                                     "A file snapmc cannot read or write, or whose content is not what its format "
                                     "requires; the message names the file and the field. Both an OSError and a "
                                     "ValueError.",
                                     bases.ptr(), nullptr);
  }();
  m.attr("FormatError") = pybind11::handle(format_error);
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const snapmc::formats::FormatError& e) {
      PyErr_SetString(format_error, e.what());
    }
  });
  sp::bind_grid(m);
  sp::bind_unstructured(m);
  sp::bind_tables(m);
  sp::bind_io(m);
  sp::bind_quality(m);
}
