// Compact MCGIM files (.mcz). A geometry image needs no connectivity (§3: the grid implies the triangles), so
// a file is the chart map and the positions, coded as an image:
//  - positions are quantized to `bits` per coordinate on one uniform grid over the bounding box of the
//    defined samples (PositionQuantization). One grid for every chart: a zippered sample shared by several
//    charts (§4.5) has one float position, hence one code, so the decoded surface stays watertight;
//  - each code is predicted from already decoded samples of the same chart (McgimPredictor); with seam
//    prediction (EncodeOptions::seam_prediction), a chart boundary sample whose prediction lies within the
//    seam radius of a decoded boundary sample of another chart is predicted by that sample (its zippered
//    twin, usually), the encoder picking the radius. The
//    prediction residuals, zigzag-mapped, split by the rule that predicted them into groups of like statistics
//    and into byte planes, are compressed with zstd, as is the chart map (chart + 1, 0 where undefined). The
//    round trip is lossless on the codes.
// File layout, little-endian:
//   magic "\x89MCZ\r\n\x1a\n", u32 format version (kMczFormatVersion), u32 header size H (<= kMaxMczHeader)
//   header, H bytes: u32 level count L (1..kMaxMczLevels), then per level:
//     u32 width, u32 height, u32 chart count, u8 bits, u8 predictor, u16 zero, f32 origin[3], f32 step,
//     u32 seam radius (codes; 0: no seam prediction),
//     string source, u32 attribute count, attribute count × (string key, string value),
//     4 × u32 sample count of each residual group, u32 stream count S, S × u64 compressed stream size
//     (a string is a u32 byte count and the bytes; the streams are the chart map's byte planes, low byte
//     first, then for each residual group its byte planes, each plane the group's X residuals, then Y, then Z)
//   the streams of level 0, of level 1, ...: each one zstd frame of known content size
//   u32 CRC-32 (zlib) of every byte before it
// The reader checks the magic, the version, the checksum and every size before it allocates by them, and
// refuses anything else with ErrorCode::BadInput "NAME: problem".
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "geometry_image.h"

namespace mcgim {

constexpr int kMczFormatVersion = 1;
constexpr uint32_t kMaxMczHeader = 1u << 20;  // bytes
constexpr uint32_t kMaxMczLevels = uint32_t(kMaxLevels);
constexpr int kMaxQuantizationBits = 24;  // codes stay exact in float

// The order in which samples are decoded and what each is predicted from (always samples of its own chart
// decoded before it).
enum class McgimPredictor : uint8_t {
  // Row by row: the parallelogram rule left + up − up-left, else linear extrapolation along a row or column.
  Parallelogram = 0,
  // Coarse to fine over a grid of spacing 8, 4, 2, 1: each new sample interpolated along x, then y, by the
  // 4-point cubic rule (-1, 9, 9, -1)/16 where its chart has those samples, else linearly or by the nearest.
  Hierarchical = 1,
};

struct EncodeOptions {
  int bits = 12;  // code bits per coordinate, 1..kMaxQuantizationBits; an image already quantized at these
                  // bits keeps its codes exactly
  McgimPredictor predictor = McgimPredictor::Hierarchical;
  // Predict chart boundary samples by their zippered twins (the seam radius); files get smaller, decoding
  // slower (a spatial index of the boundary samples).
  bool seam_prediction = false;
  int zstd_level = 19;  // 1..22 (zstd's levels; decoding speed hardly depends on it)
};

// The grid of `bits` per coordinate over the bounding box of the defined samples (largest extent), its step
// rounded up so that every code fits. An image without defined samples gets origin 0 and step 1.
PositionQuantization quantizationFor(const GeometryImage& image, int bits);
uint32_t quantizeCoordinate(float value, float origin, float step, int bits);
// origin + float(code) * step, rounded once per operation (no fused multiply-add), as the GPU computes it.
float dequantizeCoordinate(uint32_t code, float origin, float step);
// `image` with every defined position replaced by its dequantized code (|error| <= step / 2 per coordinate,
// plus the rounding of one float addition) and `quantization` set.
GeometryImage quantizePositions(const GeometryImage& image, const PositionQuantization& quantization);

// Every level coded as above. BadUsage for options out of range or no level; BadInput for an image the MCGIM
// format would refuse (mcgim_file.h's rules) or too large (kMaxMcgimDimension, kMaxMcgimSamples).
Result<std::string> encodeMcz(const std::vector<GeometryImage>& levels, const EncodeOptions& options = {});
// The levels of a .mcz file's bytes, each with `quantization` set; `name` prefixes error messages.
Result<std::vector<GeometryImage>> decodeMcz(std::string_view bytes, const std::string& name);

// True when `bytes` starts with the .mcz magic.
bool hasMczMagic(std::string_view bytes);
Result<std::vector<GeometryImage>> readMcz(const std::string& path);
// Level 0's attributes, from the start of the file up to the end of level 0's header fields (checked as
// decodeMcz checks them); no stream is read and the checksum is not checked. BadInput "PATH: problem".
Result<std::map<std::string, std::string>> readMczAttributes(const std::string& path);
// Writes PATH.tmp-XXXXXX next to PATH and renames it on success; nothing is left behind on failure.
Status writeMcz(const std::vector<GeometryImage>& levels, const std::string& path, const EncodeOptions& options = {});

}  // namespace mcgim
