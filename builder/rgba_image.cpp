#include "rgba_image.h"

#include <stb_image.h>
#include <stb_image_resize.h>
#include <stb_image_write.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

namespace mcgim {

std::string encodePng(const RgbaImage& image) {
  std::string bytes;
  if (!image.valid()) return bytes;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(append, &bytes, image.width, image.height, 4, image.rgba.data(), image.width * 4))
    bytes.clear();
  return bytes;
}

Status writePng(const RgbaImage& image, const std::string& path) {
  if (!image.valid()) return makeError(ErrorCode::Internal, path + ": image to write has no pixels or a wrong size");
  const std::string bytes = encodePng(image);
  if (bytes.empty()) return makeError(ErrorCode::Io, path + ": cannot write PNG");
  return writeFileAtomically(path, bytes);
}

Result<RgbaImage> decodeImage(std::string_view bytes, const std::string& name) {
  if (bytes.size() > size_t(std::numeric_limits<int>::max()))
    return makeError(ErrorCode::BadInput, name + ": cannot decode image (larger than 2 GiB)");
  int w = 0, h = 0, channels = 0;
  unsigned char* data =
      stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()), &w, &h, &channels, 4);
  if (!data) return makeError(ErrorCode::BadInput, name + ": cannot decode image (" + stbi_failure_reason() + ")");
  RgbaImage im;
  im.width = w;
  im.height = h;
  im.rgba.assign(data, data + size_t(w) * size_t(h) * 4);
  stbi_image_free(data);
  return im;
}

Result<RgbaImage> readImage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return makeError(ErrorCode::Io, path + ": cannot read (" + std::strerror(errno) + ")");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return makeError(ErrorCode::Io, path + ": cannot read (read error)");
  return decodeImage(bytes, path);
}

RgbaImage downsampleImage(const RgbaImage& image, int factor) {
  if (factor <= 1) return image;
  RgbaImage out;
  out.width = image.width / factor;
  out.height = image.height / factor;
  out.rgba.resize(size_t(out.width) * size_t(out.height) * 4);
  // The box filter is exact for integer ratios; no alpha channel, so colour is not weighted by alpha.
  stbir_resize_uint8_generic(image.rgba.data(), image.width, image.height, image.width * 4, out.rgba.data(), out.width,
                             out.height, out.width * 4, 4, STBIR_ALPHA_CHANNEL_NONE, 0, STBIR_EDGE_CLAMP,
                             STBIR_FILTER_BOX, STBIR_COLORSPACE_LINEAR, nullptr);
  return out;
}

}  // namespace mcgim
