// mcgim.Mesh: triangle meshes from files or NumPy arrays, their arrays as read-only views.
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>

#include "bindings.h"
#include "json_report.h"

namespace mcgim::python {
namespace {

std::string shapeText(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

// `vertices` as finite positions: an (n, 3) array of numbers. BadInput "vertices: ..." otherwise.
std::vector<Vec3> positionsOf(py::handle vertices) {
  using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
  Doubles v = Doubles::ensure(vertices);
  if (!v) raise(ErrorCode::BadInput, "vertices: expected an (n, 3) array of numbers");
  if (v.ndim() != 2 || v.shape(1) != 3)
    raise(ErrorCode::BadInput, "vertices: expected an array of shape (n, 3), got shape " + shapeText(v));
  if (v.shape(0) >= py::ssize_t(UINT32_MAX)) raise(ErrorCode::BadInput, "vertices: too many vertices");
  std::vector<Vec3> positions(size_t(v.shape(0)));
  const double* p = v.data();
  for (size_t i = 0; i < positions.size(); ++i) {
    positions[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
    if (!isFinite(positions[i])) raise(ErrorCode::BadInput, "vertices: vertex " + std::to_string(i) + " is not finite");
  }
  return positions;
}

// `faces` as triangles of vertex indices in [0, vertex_count): an (m, 3) array of integers. BadInput
// "faces: ..." otherwise.
std::vector<Face> facesOf(py::handle faces, size_t vertex_count) {
  py::array any = py::array::ensure(faces);
  if (!any) raise(ErrorCode::BadInput, "faces: expected an (m, 3) array of integers");
  const char kind = any.dtype().kind();
  if (kind != 'i' && kind != 'u' && any.size() > 0)
    raise(ErrorCode::BadInput, "faces: expected integer indices, got dtype " + std::string(py::str(any.dtype())));
  if (any.ndim() != 2 || any.shape(1) != 3)
    raise(ErrorCode::BadInput, "faces: expected an array of shape (m, 3), got shape " + shapeText(any));
  using Indices = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
  Indices f = Indices::ensure(any);
  if (!f) raise(ErrorCode::BadInput, "faces: expected an (m, 3) array of integers");
  std::vector<Face> out(size_t(f.shape(0)));
  const int64_t* p = f.data();
  for (size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const int64_t index = p[3 * i + size_t(k)];
      if (index < 0 || uint64_t(index) >= vertex_count)
        raise(ErrorCode::BadInput, "faces: face " + std::to_string(i) + " has vertex index " + std::to_string(index) +
                                       ", outside [0, " + std::to_string(vertex_count) + ")");
      out[i][size_t(k)] = uint32_t(index);
    }
  return out;
}

PyMesh meshFromArrays(py::handle vertices, py::handle faces, bool clean, const std::string& source) {
  PyMesh m;
  m.mesh.positions = positionsOf(vertices);
  m.mesh.faces = facesOf(faces, m.mesh.positions.size());
  m.mesh.source = source;
  if (clean) {
    py::gil_scoped_release release;
    LoadReport report;
    m.mesh = cleanMesh(std::move(m.mesh), {}, &report);
    m.load = report;
    m.clean = true;
  }
  return m;
}

PyMesh loadMeshFile(py::handle path, const LoadOptions& options) {
  const std::string file = pathOf(path);
  PyMesh m;
  LoadReport report;
  Result<Mesh> loaded = makeError(ErrorCode::Internal, file + ": not loaded");
  {
    py::gil_scoped_release release;
    loaded = loadMesh(file, options, &report);
  }
  m.mesh = unwrap(std::move(loaded));
  m.load = report;
  m.clean = options.weld && options.drop_unreferenced && options.drop_degenerate && options.drop_duplicate &&
            options.make_manifold && options.orient_outward;
  return m;
}

void bindMeshClass(py::module_& m) {
  py::class_<PyMesh>(m, "Mesh", "A triangle mesh: vertices (n, 3) float64 and faces (m, 3) uint32, read-only views.")
      .def(py::init(&meshFromArrays), py::arg("vertices"), py::arg("faces"), py::kw_only(), py::arg("clean") = true,
           py::arg("source") = "<arrays>")
      .def_property_readonly("vertices",
                             [](py::object self) {
                               const Mesh& mesh = self.cast<const PyMesh&>().mesh;
                               return readOnlyView(reinterpret_cast<const double*>(mesh.positions.data()),
                                                   {py::ssize_t(mesh.positions.size()), 3}, self);
                             })
      .def_property_readonly("faces",
                             [](py::object self) {
                               const Mesh& mesh = self.cast<const PyMesh&>().mesh;
                               return readOnlyView(reinterpret_cast<const uint32_t*>(mesh.faces.data()),
                                                   {py::ssize_t(mesh.faces.size()), 3}, self);
                             })
      .def_property_readonly("corner_uvs",
                             [](py::object self) -> py::object {
                               const Mesh& mesh = self.cast<const PyMesh&>().mesh;
                               if (mesh.corner_uvs.empty()) return py::none();
                               return readOnlyView(reinterpret_cast<const double*>(mesh.corner_uvs.data()),
                                                   {py::ssize_t(mesh.faces.size()), 3, 2}, self);
                             })
      .def_property_readonly("source", [](const PyMesh& self) { return text(self.mesh.source); })
      .def_property_readonly("is_clean", [](const PyMesh& self) { return self.clean; })
      .def_property_readonly("load_report",
                             [](const PyMesh& self) -> py::object {
                               if (!self.load) return py::none();
                               return toPython(toJson(*self.load));
                             })
      .def("stats", [](const PyMesh& self) { return toPython(toJson(measureMesh(self.mesh))); })
      .def("__repr__", [](const PyMesh& self) {
        return "<mcgim.Mesh " + std::to_string(self.mesh.positions.size()) + " vertices, " +
               std::to_string(self.mesh.faces.size()) + " faces>";
      });
}

}  // namespace

void bindMesh(py::module_& m) {
  bindMeshClass(m);
  m.def(
      "load_mesh",
      [](py::handle path, bool weld, bool drop_unreferenced, bool drop_degenerate, bool drop_duplicate,
         bool make_manifold, bool orient_outward) {
        return loadMeshFile(
            path, LoadOptions{weld, drop_unreferenced, drop_degenerate, drop_duplicate, make_manifold, orient_outward});
      },
      py::arg("path"), py::kw_only(), py::arg("weld") = true, py::arg("drop_unreferenced") = true,
      py::arg("drop_degenerate") = true, py::arg("drop_duplicate") = true, py::arg("make_manifold") = true,
      py::arg("orient_outward") = true);
}

}  // namespace mcgim::python
