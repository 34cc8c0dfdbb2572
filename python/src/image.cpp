// mcgim.GeometryImage: an MCGIM level (geometry_image.h) with its grids as read-only NumPy views.
#include <pybind11/stl.h>

#include <cmath>

#include "bindings.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "reconstruct.h"

namespace mcgim::python {
namespace {

// Rejects positions and charts whose shapes disagree or whose samples are neither defined (finite position,
// chart < chart_count) nor undefined (NaN in X, Y and Z, chart 0xFFFFFFFF): BadInput "positions: ...".
void checkSamples(const GeometryImage& image) {
  auto where = [&](size_t i) {
    return "sample (" + std::to_string(i % size_t(image.width)) + ", " + std::to_string(i / size_t(image.width)) + ")";
  };
  for (size_t i = 0; i < image.size(); ++i) {
    const Float3& p = image.position[i];
    const bool nan = std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]);
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    if (image.chart[i] == kUndefinedChart) {
      if (!nan) raise(ErrorCode::BadInput, "positions: " + where(i) + " has no chart but a position that is not NaN");
    } else if (!finite) {
      raise(ErrorCode::BadInput, "positions: " + where(i) + " has a chart but a position that is not finite");
    } else if (image.chart[i] >= image.chart_count) {
      raise(ErrorCode::BadInput, "charts: " + where(i) + " has chart " + std::to_string(image.chart[i]) +
                                     ", not below the chart count " + std::to_string(image.chart_count));
    }
  }
}

// An image from a (h, w, 3) array of positions (NaN where undefined) and a (h, w) array of chart ids
// (0xFFFFFFFF where undefined); chart_count None: one more than the largest chart id.
GeometryImage imageFromArrays(py::handle positions, py::handle charts, std::optional<uint32_t> chart_count,
                              const std::map<std::string, std::string>& attributes, const std::string& source) {
  using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;
  using Ids = py::array_t<uint32_t, py::array::c_style | py::array::forcecast>;
  Floats p = Floats::ensure(positions);
  if (!p || p.ndim() != 3 || p.shape(2) != 3)
    raise(ErrorCode::BadInput, "positions: expected an array of shape (height, width, 3) of numbers");
  if (p.shape(0) < 1 || p.shape(1) < 1 || p.shape(0) > kMaxMcgimDimension || p.shape(1) > kMaxMcgimDimension ||
      p.shape(0) * p.shape(1) > kMaxMcgimSamples)
    raise(ErrorCode::BadInput, "positions: the image must have 1 to 65536 samples a side, 2^26 in all");
  py::array any = py::array::ensure(charts);
  if (!any || (any.dtype().kind() != 'i' && any.dtype().kind() != 'u'))
    raise(ErrorCode::BadInput, "charts: expected an array of integer chart ids");
  Ids c = Ids::ensure(any);
  if (!c || c.ndim() != 2 || c.shape(0) != p.shape(0) || c.shape(1) != p.shape(1))
    raise(ErrorCode::BadInput, "charts: expected an array of shape (height, width) matching the positions");
  GeometryImage image = makeGeometryImage(int(p.shape(1)), int(p.shape(0)));
  std::copy_n(reinterpret_cast<const Float3*>(p.data()), image.size(), image.position.begin());
  std::copy_n(c.data(), image.size(), image.chart.begin());
  uint32_t largest = 0;
  for (uint32_t id : image.chart)
    if (id != kUndefinedChart) largest = std::max(largest, id + 1);
  image.chart_count = chart_count.value_or(largest);
  image.attributes = attributes;
  image.source = source;
  checkSamples(image);
  return image;
}

py::object quantizationDict(const GeometryImage& image) {
  if (!image.quantization) return py::none();
  const PositionQuantization& q = *image.quantization;
  return py::dict(py::arg("bits") = q.bits, py::arg("origin") = py::make_tuple(q.origin[0], q.origin[1], q.origin[2]),
                  py::arg("step") = q.step);
}

py::object errorDict(const GeometryImage& image) {
  if (!image.error) return py::none();
  return py::dict(py::arg("rms") = image.error->rms, py::arg("max") = image.error->max,
                  py::arg("samples") = image.error->samples);
}

py::dict attributesDict(const GeometryImage& image) {
  py::dict out;
  for (const auto& [key, value] : image.attributes) out[text(key)] = text(value);
  return out;
}

void bindImageViews(py::class_<GeometryImage>& c) {
  c.def_property_readonly("positions",
                          [](py::object self) {
                            const GeometryImage& g = self.cast<const GeometryImage&>();
                            return readOnlyView(reinterpret_cast<const float*>(g.position.data()),
                                                {py::ssize_t(g.height), py::ssize_t(g.width), 3}, self);
                          })
      .def_property_readonly("charts",
                             [](py::object self) {
                               const GeometryImage& g = self.cast<const GeometryImage&>();
                               return readOnlyView(g.chart.data(), {py::ssize_t(g.height), py::ssize_t(g.width)}, self);
                             })
      .def_property_readonly("defined", [](const GeometryImage& g) {
        std::vector<uint8_t> mask(g.size());
        for (size_t i = 0; i < g.size(); ++i) mask[i] = g.defined(i) ? 1 : 0;
        py::array bytes = ownedArray<uint8_t>(std::move(mask), {py::ssize_t(g.height), py::ssize_t(g.width)});
        return bytes.attr("view")(py::dtype("bool"));
      });
}

void bindImageClass(py::module_& m) {
  py::class_<GeometryImage> c(m, "GeometryImage",
                              "One MCGIM level: positions (h, w, 3) float32 (NaN where undefined) and charts (h, w) "
                              "uint32 (0xFFFFFFFF where undefined), read-only views.");
  c.def(py::init(&imageFromArrays), py::arg("positions"), py::arg("charts"), py::kw_only(),
        py::arg("chart_count") = py::none(), py::arg("attributes") = std::map<std::string, std::string>{},
        py::arg("source") = "");
  bindImageViews(c);
  c.def_property_readonly("width", [](const GeometryImage& g) { return g.width; })
      .def_property_readonly("height", [](const GeometryImage& g) { return g.height; })
      .def_property_readonly("chart_count", [](const GeometryImage& g) { return g.chart_count; })
      .def_property_readonly("defined_samples", [](const GeometryImage& g) { return countDefined(g); })
      .def_property_readonly("source", [](const GeometryImage& g) { return text(g.source); })
      .def_property_readonly("attributes", &attributesDict)
      .def_property_readonly("quantization", &quantizationDict)
      .def_property_readonly("error", &errorDict)
      .def("reconstruction_stats", [](const GeometryImage& g) { return toPython(toJson(measureReconstruction(g))); })
      .def("__repr__", [](const GeometryImage& g) {
        return "<mcgim.GeometryImage " + std::to_string(g.width) + "x" + std::to_string(g.height) + ", " +
               std::to_string(g.chart_count) + " charts>";
      });
}

}  // namespace

std::vector<const GeometryImage*> imagesOf(py::handle images) {
  std::vector<const GeometryImage*> out;
  if (py::isinstance<GeometryImage>(images)) {
    out.push_back(&images.cast<const GeometryImage&>());
    return out;
  }
  if (!py::isinstance<py::sequence>(images) || py::isinstance<py::str>(images))
    raise(ErrorCode::BadUsage, "expected a GeometryImage or a list of them (levels, finest first)");
  for (py::handle item : py::reinterpret_borrow<py::sequence>(images)) {
    if (!py::isinstance<GeometryImage>(item))
      raise(ErrorCode::BadUsage, "expected a GeometryImage or a list of them (levels, finest first)");
    out.push_back(&item.cast<const GeometryImage&>());
  }
  if (out.empty()) raise(ErrorCode::BadUsage, "expected at least one GeometryImage");
  if (out.size() > kMaxLevels) raise(ErrorCode::BadUsage, "an MCGIM holds at most 16 levels");
  return out;
}

std::vector<GeometryImage> imageCopies(py::handle images) {
  std::vector<GeometryImage> out;
  for (const GeometryImage* image : imagesOf(images)) out.push_back(*image);
  return out;
}

py::list imageList(std::vector<GeometryImage>&& levels) {
  py::list out;
  for (GeometryImage& level : levels) out.append(py::cast(std::move(level)));
  levels.clear();
  return out;
}

void bindImage(py::module_& m) { bindImageClass(m); }

}  // namespace mcgim::python
