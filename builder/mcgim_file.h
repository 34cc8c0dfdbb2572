// MCGIM files: OpenEXR with FLOAT channels X, Y, Z (NaN in all three = undefined), UINT channel `chart`
// (0xFFFFFFFF = undefined), ZIP compression, and header attributes mcgim.version, mcgim.charts,
// mcgim.source and mcgim.options (plus every entry of GeometryImage::attributes as mcgim.<key>),
// mcgim.quantization for an image whose positions lie on a grid of codes (GeometryImage::quantization), and
// mcgim.error "RMS MAX SAMPLES" for an image with GeometryImage::error.
// A chain of levels of detail is a multi-part file, part k (named "levelK") holding level k as above plus int
// attributes mcgim.level = k and mcgim.levels = the level count; every level has the same mcgim.charts and
// mcgim.charts_id. A single-part file is a chain of one level.
#pragma once

#include <map>
#include <string>

#include "geometry_image.h"

namespace mcgim {

constexpr int kMcgimFormatVersion = 1;
// Largest image the reader accepts (checked before anything is allocated): per side and in total.
constexpr int kMaxMcgimDimension = 1 << 16;
constexpr int64_t kMaxMcgimSamples = int64_t(1) << 26;

// What keeps `image`'s size or arrays out of an MCGIM file (.exr or .mcz): empty, over the limits above, or
// arrays not of its size. Empty when none.
std::string checkStorableSize(const GeometryImage& image);

// Every level, finest first. Reads a .mcz file (mcz.h) as well, recognised by its magic whatever the
// extension. Rejects anything but the layout above, inconsistent samples (a defined position with an
// undefined chart, or the reverse; a chart id >= the chart count), a missing, truncated or misnumbered level
// and levels of different charts with ErrorCode::BadInput "PATH: problem" (or "PATH: level K: problem").
Result<std::vector<GeometryImage>> readMcgimLevels(const std::string& path);
// Level 0 of readMcgimLevels (every level is read and checked).
Result<GeometryImage> readMcgim(const std::string& path);
// Level 0's GeometryImage::attributes (the header's mcgim.<key> text attributes but the reserved ones) from the
// header alone, OpenEXR or .mcz (recognised by its magic): cheap whatever the image's size, as the samples are
// neither read nor checked (nor is a .mcz's checksum), so readMcgimLevels may still refuse a file this accepts.
// Errors: ErrorCode::BadInput "PATH: problem" for a file that cannot be opened, is no MCGIM, or whose header is
// corrupt.
Result<std::map<std::string, std::string>> readMcgimAttributes(const std::string& path);
// Writes PATH.tmp-XXXX next to PATH and renames it on success; nothing is left behind on failure. One level
// is written as a single-part file.
Status writeMcgimLevels(const std::vector<GeometryImage>& levels, const std::string& path);
Status writeMcgim(const GeometryImage& image, const std::string& path);
// True for the .exr and .mcz extensions (case-insensitive).
bool isMcgimPath(const std::string& path);
// True for the .mcz extension (case-insensitive).
bool isMczPath(const std::string& path);

}  // namespace mcgim
