// mcgim.reconstruct, mcgim.compare, mcgim.watertightness: the §3 reconstruction as arrays and the metrics
// (metrics.h, reconstruct.h) with the keys of `mcgim compare --json`.
#include <pybind11/stl.h>

#include "bindings.h"
#include "json_report.h"
#include "metrics.h"
#include "reconstruct.h"

namespace mcgim::python {
namespace {

// A surface to measure: a Mesh (its own angle-weighted normals), or an MCGIM's reconstruction with one vertex
// per defined sample and its §3 normal (the CLI's loadSurface).
struct Surface {
  const Mesh* borrowed = nullptr;  // a Mesh's, else `owned`
  Mesh owned;
  std::vector<Vec3> normals;
  const Mesh& mesh() const { return borrowed ? *borrowed : owned; }
};

Surface surfaceOf(py::handle object, const char* name) {
  Surface s;
  if (py::isinstance<PyMesh>(object)) {
    s.borrowed = &object.cast<const PyMesh&>().mesh;
    return s;
  }
  if (!py::isinstance<GeometryImage>(object))
    raise(ErrorCode::BadUsage, std::string(name) + ": expected an mcgim.Mesh or mcgim.GeometryImage");
  const GeometryImage& image = object.cast<const GeometryImage&>();
  std::vector<uint32_t> vertex_sample;
  s.owned = reconstructionMesh(image, /*weld=*/false, &vertex_sample);
  s.owned.source = image.source;
  s.normals = vertexSampleNormals(image, vertex_sample);
  return s;
}

py::dict compareObjects(py::handle reference, py::handle approx, size_t samples, uint64_t seed) {
  if (samples < 1000 || samples > (size_t(1) << 30)) raise(ErrorCode::BadUsage, "samples must be in [1000, 2^30]");
  const Surface ref = surfaceOf(reference, "reference");
  const Surface app = surfaceOf(approx, "approx");
  CompareOptions options;
  options.samples = samples;
  options.seed = seed;
  DistanceReport d;
  {
    py::gil_scoped_release release;
    d = compareSurfaces(ref.mesh(), ref.normals, app.mesh(), app.normals, options);
  }
  nlohmann::json out = toJson(d);
  out["reference"] = ref.mesh().source;
  out["approx"] = app.mesh().source;
  return toPython(out);
}

py::tuple reconstructImage(const GeometryImage& image, bool weld) {
  std::vector<uint32_t> vertex_sample;
  Mesh mesh;
  std::vector<Vec3> normals;
  {
    py::gil_scoped_release release;
    mesh = reconstructionMesh(image, weld, &vertex_sample);
    normals = vertexSampleNormals(image, vertex_sample);
  }
  const py::ssize_t n = py::ssize_t(mesh.positions.size()), m = py::ssize_t(mesh.faces.size());
  return py::make_tuple(
      ownedArray<double>(std::move(mesh.positions), {n, 3}), ownedArray<uint32_t>(std::move(mesh.faces), {m, 3}),
      ownedArray<double>(std::move(normals), {n, 3}), ownedArray<uint32_t>(std::move(vertex_sample), {n}));
}

py::dict watertightnessOf(const GeometryImage& image, const PyMesh& reference) {
  Watertightness w;
  {
    py::gil_scoped_release release;
    w = measureWatertightness(image, measureMesh(reference.mesh));
  }
  nlohmann::json out = {{"watertight", w.watertight},
                        {"reason", w.reason},
                        {"nonmanifold_edges", w.nonmanifold_edges},
                        {"nonmanifold_vertices", w.nonmanifold_vertices},
                        {"boundary_edges", w.boundary_edges},
                        {"mesh", toJson(w.stats)}};
  return toPython(out);
}

}  // namespace

void bindAnalysis(py::module_& m) {
  m.def("_compare", &compareObjects, py::arg("reference"), py::arg("approx"), py::arg("samples"), py::arg("seed"));
  m.def("_reconstruct", &reconstructImage, py::arg("image"), py::arg("weld"));
  m.def("_watertightness", &watertightnessOf, py::arg("image"), py::arg("mesh"));
}

}  // namespace mcgim::python
