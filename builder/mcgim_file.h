// MCGIM files: OpenEXR with FLOAT channels X, Y, Z (NaN in all three = undefined), UINT channel `chart`
// (0xFFFFFFFF = undefined), ZIP compression, and header attributes mcgim.version, mcgim.charts,
// mcgim.source and mcgim.options (plus every entry of GeometryImage::attributes as mcgim.<key>), and
// mcgim.quantization for an image whose positions lie on a grid of codes (GeometryImage::quantization).
#pragma once

#include <string>

#include "geometry_image.h"

namespace mcgim {

constexpr int kMcgimFormatVersion = 1;
// Largest image the reader accepts (checked before anything is allocated): per side and in total.
constexpr int kMaxMcgimDimension = 1 << 16;
constexpr int64_t kMaxMcgimSamples = int64_t(1) << 26;

// Reads a .mcz file (mcz.h; its first level) as well, recognised by its magic whatever the extension.
// Rejects anything but the layout above, and inconsistent samples (a defined position with an undefined
// chart, or the reverse; a chart id >= the chart count) with ErrorCode::BadInput "PATH: problem".
Result<GeometryImage> readMcgim(const std::string& path);
// Writes PATH.tmp-XXXX next to PATH and renames it on success; nothing is left behind on failure.
Status writeMcgim(const GeometryImage& image, const std::string& path);
// True for the .exr and .mcz extensions (case-insensitive).
bool isMcgimPath(const std::string& path);
// True for the .mcz extension (case-insensitive).
bool isMczPath(const std::string& path);

}  // namespace mcgim
