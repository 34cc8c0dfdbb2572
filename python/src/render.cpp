// mcgim.render: an MCGIM (or a chain's level) expanded on the GPU (§3) and drawn headless to an RGBA array, the
// GIL released while the engine works.
#include <pybind11/stl.h>

#include <cmath>

#include "bindings.h"
#include "renderer.h"
#include "texture.h"
#include "texture_mapping.h"

namespace mcgim::python {
namespace {

// The render's parameters, as mcgim.render takes them (the flags of `mcgim render`).
struct RenderRequest {
  int width = 1024, height = 768;
  std::string mode = "shaded", filter = "anisotropic";
  double yaw = 30, pitch = 20, fov = 40, zoom = 1, pixel_error = 1;
  std::optional<std::string> up;  // none: the one level 0 records, else +y
  int level = 0;                  // kAutoLevel: the coarsest within pixel_error pixels
  int supersample = 1;
  std::string device;
  bool validation = false;
};

RenderOptions renderOptionsOf(const RenderRequest& r, const GeometryImage& finest) {
  if (r.width < 1 || r.height < 1 || r.width > 16384 || r.height > 16384)
    raise(ErrorCode::BadUsage, "width and height must be in [1, 16384]");
  if (r.supersample < 1 || r.supersample > kMaxSupersample) raise(ErrorCode::BadUsage, "supersample must be in [1, 8]");
  if (!(r.fov >= 1 && r.fov <= 170)) raise(ErrorCode::BadUsage, "fov must be in [1, 170] degrees");
  if (!(r.zoom >= 0.01 && r.zoom <= 1000)) raise(ErrorCode::BadUsage, "zoom must be in [0.01, 1000]");
  if (!std::isfinite(r.yaw) || !std::isfinite(r.pitch)) raise(ErrorCode::BadUsage, "view must be finite degrees");
  RenderOptions o;
  o.width = r.width;
  o.height = r.height;
  o.mode = unwrap(parseRenderMode(r.mode));
  o.texture_filter = unwrap(parseTextureFilter(r.filter));
  o.supersample = r.supersample;
  o.camera.yaw_deg = r.yaw;
  o.camera.pitch_deg = r.pitch;
  o.camera.up = r.up ? unwrap(parseUpOption(*r.up)) : recordedUp(finest);
  o.camera.fov_deg = r.fov;
  o.camera.margin /= r.zoom;
  o.level = r.level;
  o.pixel_error = r.pixel_error;
  o.device = r.device;
  o.validation = r.validation;
  return o;
}

// A texture argument: a path (PNG, JPEG, ...) or an (h, w, 4) uint8 array; BadInput otherwise.
RgbaImage textureOf(py::handle texture) {
  if (py::isinstance<py::str>(texture) || py::isinstance<py::bytes>(texture) || py::hasattr(texture, "__fspath__"))
    return unwrap(readImage(pathOf(texture)));
  using Bytes = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;
  Bytes a = Bytes::ensure(texture);
  if (!a || a.ndim() != 3 || a.shape(2) != 4 || a.shape(0) < 1 || a.shape(1) < 1)
    raise(ErrorCode::BadInput, "texture: expected a path or an array of shape (height, width, 4) of uint8");
  RgbaImage image;
  image.width = int(a.shape(1));
  image.height = int(a.shape(0));
  image.rgba.assign(a.data(), a.data() + a.size());
  return image;
}

// The render of `levels` (a chain, finest first) under `options`, on a fresh engine; with validation on, a
// validation message is an error (ErrorCode::Vulkan naming the first).
Result<RenderedImage> renderLevels(const std::vector<GeometryImage>& levels, const RenderOptions& options,
                                   size_t& drawn) {
  DeviceOptions device_options;
  device_options.name = options.device;
  device_options.validation = options.validation;
  auto engine = createEngine(device_options);
  if (!engine) return engine.error();
  auto rendered = renderMcgimLevels(**engine, levels, options, &drawn);
  const Device& device = *(*engine)->device;
  if (rendered && device.messageCount() > 0) {
    const std::vector<std::string> messages = device.messages();
    return makeError(ErrorCode::Vulkan, std::to_string(device.messageCount()) + " Vulkan validation message(s): " +
                                            (messages.empty() ? std::string("?") : messages.front()));
  }
  if (rendered) rendered->device = device.name();
  return rendered;
}

py::tuple renderImages(py::handle images, const RenderRequest& request, py::handle texture) {
  const std::vector<GeometryImage> levels = imageCopies(images);
  RenderOptions options = renderOptionsOf(request, levels.front());
  std::vector<RgbaImage> mips;
  if (!texture.is_none()) {
    const RgbaImage image = textureOf(texture);
    unwrap(textureScaleFor(levels.front(), image, "texture"));
    mips = mcgimMipChain(image);
    options.texture = &mips;
  }
  size_t drawn = 0;
  Result<RenderedImage> rendered = makeError(ErrorCode::Internal, "not rendered");
  {
    py::gil_scoped_release release;
    rendered = renderLevels(levels, options, drawn);
  }
  RenderedImage image = unwrap(std::move(rendered));
  const py::ssize_t h = image.height, w = image.width;
  py::dict info(py::arg("device") = text(image.device), py::arg("level") = drawn);
  return py::make_tuple(ownedArray<uint8_t>(std::move(image.rgba), {h, w, 4}), info);
}

}  // namespace

void bindRender(py::module_& m) {
  m.def(
      "_render",
      [](py::handle images, int width, int height, const std::string& mode, double yaw, double pitch,
         std::optional<std::string> up, double fov, double zoom, int level, double pixel_error, int supersample,
         py::handle texture, const std::string& filter, const std::string& device, bool validation) {
        RenderRequest r{width, height,      mode,          filter, yaw,         pitch,  fov,
                        zoom,  pixel_error, std::move(up), level,  supersample, device, validation};
        return renderImages(images, r, texture);
      },
      py::arg("images"), py::arg("width"), py::arg("height"), py::arg("mode"), py::arg("yaw"), py::arg("pitch"),
      py::arg("up"), py::arg("fov"), py::arg("zoom"), py::arg("level"), py::arg("pixel_error"), py::arg("supersample"),
      py::arg("texture"), py::arg("filter"), py::arg("device"), py::arg("validation"));
  m.attr("_AUTO_LEVEL") = kAutoLevel;
}

}  // namespace mcgim::python
