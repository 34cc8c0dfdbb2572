// mcgim.read and mcgim.write: MCGIM files (OpenEXR, or the compact .mcz by extension), atomically written.
#include <pybind11/stl.h>

#include "bindings.h"
#include "mcgim_file.h"
#include "mcz.h"
#include "mcz_bits.h"

namespace mcgim::python {
namespace {

// The .mcz options of write(): bits, else the image's own codes, else the fewest bits within max_loss dB of
// `reference` (chooseBits); as the CLI's chooseMczOptions, refusing bits that change the topology.
struct MczRequest {
  std::optional<int> bits;
  const Mesh* reference = nullptr;
  BitsOptions bits_options;
  EncodeOptions encode;
};

Result<EncodeOptions> chooseEncoding(const MczRequest& r, const GeometryImage& image, const std::string& name) {
  EncodeOptions options = r.encode;
  bool topology_checked = false;
  if (r.bits) {
    options.bits = *r.bits;
  } else if (image.quantization) {
    options.bits = image.quantization->bits;
  } else {
    if (!r.reference)
      return makeError(ErrorCode::BadUsage,
                       name + ": no source mesh to choose the bits against (give bits= or reference=)");
    const BitsReport chosen = chooseBits(*r.reference, image, r.bits_options);
    options.bits = chosen.bits;
    for (const BitsTry& t : chosen.tried) topology_checked |= t.bits == chosen.bits && t.topology_kept;
  }
  if (!topology_checked && (!image.quantization || image.quantization->bits != options.bits)) {
    const GeometryImage quantized = quantizePositions(image, quantizationFor(image, options.bits));
    if (std::string change = topologyChange(image, quantized); !change.empty())
      return makeError(ErrorCode::BadInput, name + ": " + std::to_string(options.bits) +
                                                " bits change the reconstruction's topology (" + change +
                                                "): distinct samples closer than a step share a code; use more bits");
  }
  return options;
}

// Every level quantized at the chosen bits (each on its own grid unless already on one of those bits), written
// to `path` atomically.
Status writeMczFile(const std::vector<const GeometryImage*>& levels, const std::string& path, const MczRequest& r) {
  if (r.bits && (*r.bits < 1 || *r.bits > kMaxQuantizationBits))
    return makeError(ErrorCode::BadUsage, "bits must be in [1, 24]");
  if (r.encode.zstd_level < 1 || r.encode.zstd_level > 22)
    return makeError(ErrorCode::BadUsage, "zstd_level must be in [1, 22]");
  if (!(r.bits_options.max_loss_db > 0)) return makeError(ErrorCode::BadUsage, "max_loss must be positive");
  auto options = chooseEncoding(r, *levels.front(), path);
  if (!options) return options.error();
  std::vector<GeometryImage> quantized;
  for (const GeometryImage* level : levels)
    quantized.push_back(level->quantization && level->quantization->bits == options->bits
                            ? *level
                            : quantizePositions(*level, quantizationFor(*level, options->bits)));
  return writeMcz(quantized, path, *options);
}

py::list readFile(py::handle path) {
  const std::string file = pathOf(path);
  Result<std::vector<GeometryImage>> levels = makeError(ErrorCode::Internal, file + ": not read");
  {
    py::gil_scoped_release release;
    levels = readMcgimLevels(file);
  }
  return imageList(unwrap(std::move(levels)));
}

void writeFile(py::handle images, py::handle path, std::optional<int> bits, py::handle reference, double max_loss,
               size_t metric_samples, bool seams, int zstd_level) {
  const std::string file = pathOf(path);
  if (!isMcgimPath(file)) raise(ErrorCode::BadUsage, file + ": the output must be an .exr or .mcz file");
  const std::vector<const GeometryImage*> levels = imagesOf(images);
  MczRequest request;
  request.bits = bits;
  if (!reference.is_none()) {
    if (!py::isinstance<PyMesh>(reference)) raise(ErrorCode::BadUsage, "reference must be an mcgim.Mesh");
    request.reference = &reference.cast<const PyMesh&>().mesh;
  }
  request.bits_options.max_loss_db = max_loss;
  if (metric_samples > 0) request.bits_options.samples = metric_samples;
  request.encode.seam_prediction = seams;
  request.encode.zstd_level = zstd_level;
  Status written = okStatus();
  {
    py::gil_scoped_release release;
    if (isMczPath(file)) {
      written = writeMczFile(levels, file, request);
    } else {
      std::vector<GeometryImage> copies;
      for (const GeometryImage* level : levels) copies.push_back(*level);
      written = writeMcgimLevels(copies, file);
    }
  }
  unwrap(written);
}

}  // namespace

void bindFiles(py::module_& m) {
  m.def("_read", &readFile, py::arg("path"));
  m.def("_write", &writeFile, py::arg("images"), py::arg("path"), py::kw_only(), py::arg("bits") = py::none(),
        py::arg("reference") = py::none(), py::arg("max_loss") = 0.5, py::arg("metric_samples") = size_t(1000000),
        py::arg("seams") = false, py::arg("zstd_level") = 19);
}

}  // namespace mcgim::python
