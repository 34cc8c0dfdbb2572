// MCGIM files (§3 representation stored losslessly): OpenEXR scanline image, FLOAT X, Y, Z and UINT chart,
// ZIP compression (lossless, keeps NaN), header attributes mcgim.*. OpenEXR 3.1 C++ API, FrameBuffer slices.
#include "mcgim_file.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStdIO.h>
#include <ImfStringAttribute.h>
#include <ImfVersion.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include "mcz.h"

namespace mcgim {

namespace {

constexpr const char* kChannels[4] = {"X", "Y", "Z", "chart"};
constexpr const char* kVersionKey = "mcgim.version";
constexpr const char* kChartsKey = "mcgim.charts";
constexpr const char* kSourceKey = "mcgim.source";
// "BITS ORIGIN_X ORIGIN_Y ORIGIN_Z STEP", floats in hexadecimal (exact): GeometryImage::quantization.
constexpr const char* kQuantizationKey = "mcgim.quantization";
// "RMS MAX SAMPLES": GeometryImage::error.
constexpr const char* kErrorKey = "mcgim.error";
// A chain of levels (multi-part files): the part's level and the chain's level count, both int.
constexpr const char* kLevelKey = "mcgim.level";
constexpr const char* kLevelsKey = "mcgim.levels";
constexpr std::string_view kPrefix = "mcgim.";

bool reservedKey(const std::string& name) {
  return name == kVersionKey || name == kChartsKey || name == kSourceKey || name == kQuantizationKey ||
         name == kErrorKey || name == kLevelKey || name == kLevelsKey;
}

Error badInput(const std::string& path, const std::string& problem) {
  return makeError(ErrorCode::BadInput, path + ": " + problem);
}

std::string sampleName(const GeometryImage& image, size_t i) {
  return "sample (" + std::to_string(i % size_t(image.width)) + ", " + std::to_string(i / size_t(image.width)) + ")";
}

std::string formatQuantization(const PositionQuantization& q) {
  char text[160];
  std::snprintf(text, sizeof(text), "%d %a %a %a %a", q.bits, double(q.origin[0]), double(q.origin[1]),
                double(q.origin[2]), double(q.step));
  return text;
}

std::optional<PositionQuantization> parseQuantization(const std::string& text) {
  PositionQuantization q;
  double o[3], step;
  int used = 0;
  if (std::sscanf(text.c_str(), "%d %la %la %la %la%n", &q.bits, &o[0], &o[1], &o[2], &step, &used) != 5 ||
      size_t(used) != text.size())
    return std::nullopt;
  for (int k = 0; k < 3; ++k) q.origin[size_t(k)] = float(o[k]);
  q.step = float(step);
  if (q.bits < 1 || q.bits > kMaxQuantizationBits || !(q.step > 0) || !std::isfinite(q.step) ||
      !std::isfinite(q.origin[0]) || !std::isfinite(q.origin[1]) || !std::isfinite(q.origin[2]))
    return std::nullopt;
  return q;
}

// The first defined sample whose position is not on image.quantization's grid; image.size() when none is.
size_t offGrid(const GeometryImage& image) {
  const PositionQuantization& q = *image.quantization;
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i))
      for (size_t k = 0; k < 3; ++k) {
        const float p = image.position[i][k];
        const uint32_t code = quantizeCoordinate(p, q.origin[k], q.step, q.bits);
        if (dequantizeCoordinate(code, q.origin[k], q.step) != p) return i;
      }
  return image.size();
}

// The consistency rules of the format; empty when the image satisfies them.
std::string checkConsistency(const GeometryImage& image) {
  for (size_t i = 0; i < image.size(); ++i) {
    const Float3& p = image.position[i];
    const int nans = int(std::isnan(p[0])) + int(std::isnan(p[1])) + int(std::isnan(p[2]));
    if (nans != 0 && nans != 3) return sampleName(image, i) + ": NaN in some but not all of X, Y, Z";
    if (nans == 0 && !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
      return sampleName(image, i) + ": infinite coordinate";
    const uint32_t c = image.chart[i];
    if (nans == 0 && c == kUndefinedChart) return sampleName(image, i) + ": defined position with undefined chart";
    if (nans == 3 && c != kUndefinedChart)
      return sampleName(image, i) + ": undefined position with chart " + std::to_string(c);
    if (c != kUndefinedChart && c >= image.chart_count)
      return sampleName(image, i) + ": chart " + std::to_string(c) + " >= chart count " +
             std::to_string(image.chart_count);
  }
  return {};
}

Imf::FrameBuffer frameBuffer(GeometryImage& image) {
  Imf::FrameBuffer fb;
  const size_t ps = sizeof(Float3), cs = sizeof(uint32_t);
  for (int k = 0; k < 3; ++k)
    fb.insert(kChannels[k],
              Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&image.position[0][k]), ps, ps * size_t(image.width)));
  fb.insert(kChannels[3],
            Imf::Slice(Imf::UINT, reinterpret_cast<char*>(image.chart.data()), cs, cs * size_t(image.width)));
  return fb;
}

// Value size of the OpenEXR 3.1 attribute types whose readers read a fixed number of bytes whatever the
// declared size (a mismatch would desynchronize OpenEXR's parse from the walk below); 0 for other types.
int fixedAttributeSize(const std::string& type) {
  static const std::pair<const char*, int> kSizes[] = {{"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
                                                       {"compression", 1}, {"double", 8},   {"envmap", 1},
                                                       {"float", 4},       {"int", 4},      {"keycode", 28},
                                                       {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
                                                       {"m44f", 64},       {"m44d", 128},   {"rational", 8},
                                                       {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
                                                       {"v2f", 8},         {"v2d", 16},     {"v3i", 12},
                                                       {"v3f", 12},        {"v3d", 24},     {"deepImageState", 1}};
  for (const auto& [name, size] : kSizes)
    if (type == name) return size;
  return 0;
}

// True when a variable-size value that OpenEXR parses by its content rather than its size ends exactly at its
// declared size: chlist (channel names, 16 bytes each, an empty name last) and preview (width, height, then
// 4 bytes per pixel).
bool contentMatchesSize(const std::string& type, const std::vector<char>& v) {
  if (type == "chlist") {
    size_t p = 0;
    for (;;) {
      if (p >= v.size()) return false;
      const void* end = std::memchr(v.data() + p, 0, v.size() - p);
      if (!end) return false;
      const size_t name_end = size_t(static_cast<const char*>(end) - v.data());
      if (name_end == p) return name_end + 1 == v.size();
      p = name_end + 1 + 16;
      if (p > v.size()) return false;
    }
  }
  if (type == "preview") {
    if (v.size() < 8) return false;
    uint32_t w = 0, h = 0;
    std::memcpy(&w, v.data(), 4);  // little-endian, as the file (and every platform OpenEXR 3.1 runs on)
    std::memcpy(&h, v.data() + 4, 4);
    return uint64_t(w) * h * 4 + 8 == v.size();
  }
  return true;
}

// Walks the attribute lists of the headers (name\0 type\0 int32 size, value; an empty name ends a header; in a
// multi-part file an empty header ends the list, at most kMaxLevels parts) and checks every size against the
// file size and, where OpenEXR reads by type or content instead of by size, against the type and the content,
// so that OpenEXR never allocates for a corrupt size.
std::string checkAttributeSizes(const std::string& path, bool multipart) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff file_size = in.tellg();
  in.seekg(8);
  auto readName = [&](std::string& out) {
    out.clear();
    for (int k = 0; k < 256; ++k) {
      const int c = in.get();
      if (c == EOF) return false;
      if (c == 0) return true;
      out.push_back(char(c));
    }
    return false;
  };
  std::string name, type;
  // The name as the message shows it: as is when printable ASCII, else its length only.
  auto shown = [&] {
    bool printable = std::all_of(name.begin(), name.end(), [](char c) { return c >= 0x20 && c < 0x7F; });
    return printable ? "'" + name + "'" : "with an unreadable " + std::to_string(name.size()) + "-byte name";
  };
  size_t parts = 0;
  for (int count = 0; count < 10000; ++count) {
    if (!readName(name)) return "truncated or corrupt header";
    if (name.empty()) {
      if (!multipart) return {};
      if (++parts > kMaxLevels) return "more than " + std::to_string(kMaxLevels) + " parts";
      const int next = in.peek();
      if (next == EOF) return "truncated header";
      if (next == 0) return {};
      continue;
    }
    if (!readName(type) || type.empty()) return "corrupt header attribute " + shown();
    unsigned char b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) return "truncated header";
    const int64_t size = int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
    if (size < 0 || size > file_size - std::streamoff(in.tellg()))
      return "header attribute " + shown() + " has an impossible size";
    if (const int fixed = fixedAttributeSize(type); fixed > 0 && size != fixed)
      return "header attribute " + shown() + " of type " + type + " has size " + std::to_string(size) + ", not " +
             std::to_string(fixed);
    if (type == "chlist" || type == "preview") {
      std::vector<char> value(static_cast<size_t>(size));
      if (!in.read(value.data(), size)) return "truncated header";
      if (!contentMatchesSize(type, value)) return "header attribute " + shown() + " (" + type + ") is corrupt";
      continue;
    }
    in.seekg(size, std::ios::cur);
  }
  return "too many header attributes";
}

// Checks the headers before OpenEXR sizes anything by them: the magic number, attribute sizes, then each data
// window. `multipart`: whether the file has several parts (one per level).
std::string checkHeaderFirst(const std::string& path, bool& multipart) {
  Imf::StdIFStream is(path.c_str());
  char magic[4], vbytes[4];
  try {
    is.read(magic, 4);
  } catch (const std::exception&) {
    return "not an OpenEXR file";
  }
  if (!Imf::isImfMagic(magic)) return "not an OpenEXR file";
  try {
    is.read(vbytes, 4);
  } catch (const std::exception&) {
    return "truncated header";
  }
  int version = int(uint32_t(uint8_t(vbytes[0])) | uint32_t(uint8_t(vbytes[1])) << 8 |
                    uint32_t(uint8_t(vbytes[2])) << 16 | uint32_t(uint8_t(vbytes[3])) << 24);
  if (Imf::getVersion(version) != Imf::EXR_VERSION)
    return "unsupported OpenEXR version " + std::to_string(Imf::getVersion(version));
  if (Imf::isNonImage(version)) return "deep OpenEXR files are not MCGIMs";
  multipart = Imf::isMultiPart(version);
  if (std::string problem = checkAttributeSizes(path, multipart); !problem.empty()) return problem;
  for (size_t part = 0;; ++part) {
    Imf::Header header;
    header.readFrom(is, version);
    const std::string where = multipart ? "part " + std::to_string(part) + ": " : "";
    const Imath::Box2i dw = header.dataWindow();
    if (dw.min.x != 0 || dw.min.y != 0) return where + "data window must start at (0, 0)";
    const int64_t w = int64_t(dw.max.x) + 1, h = int64_t(dw.max.y) + 1;
    if (w < 1 || h < 1) return where + "empty data window";
    if (w > kMaxMcgimDimension || h > kMaxMcgimDimension || w * h > kMaxMcgimSamples)
      return where + "absurd dimensions " + std::to_string(w) + "x" + std::to_string(h);
    if (multipart && header.hasType() && header.type() != Imf::SCANLINEIMAGE)
      return where + "only scanline parts hold MCGIM levels";
    if (!multipart) return {};
    char next = 0;
    is.read(&next, 1);  // checkAttributeSizes found the empty header that ends the list
    if (next == 0) return {};
    is.seekg(is.tellg() - 1);
  }
}

// The problem with `header`'s compression, channels, mcgim.version and mcgim.charts; empty when none.
std::string layoutProblem(const Imf::Header& header) {
  // Only lossless compression keeps positions and NaN exact (PXR24 and DWA damage FLOAT data).
  switch (header.compression()) {
    case Imf::NO_COMPRESSION:
    case Imf::RLE_COMPRESSION:
    case Imf::ZIPS_COMPRESSION:
    case Imf::ZIP_COMPRESSION:
    case Imf::PIZ_COMPRESSION:
      break;
    default:
      return "lossy compression (" + std::to_string(int(header.compression())) + ") cannot store an MCGIM";
  }
  const Imf::ChannelList& channels = header.channels();
  for (auto it = channels.begin(); it != channels.end(); ++it) {
    const std::string channel = it.name();
    if (std::find_if(std::begin(kChannels), std::end(kChannels), [&](const char* c) { return channel == c; }) ==
        std::end(kChannels))
      return "unexpected channel '" + channel + "'";
  }
  for (int k = 0; k < 4; ++k) {
    const Imf::Channel* c = channels.findChannel(kChannels[k]);
    if (!c) return std::string("missing channel '") + kChannels[k] + "'";
    const Imf::PixelType want = k < 3 ? Imf::FLOAT : Imf::UINT;
    if (c->type != want) return std::string("channel '") + kChannels[k] + "' must be " + (k < 3 ? "FLOAT" : "UINT");
    if (c->xSampling != 1 || c->ySampling != 1) return std::string("channel '") + kChannels[k] + "' is subsampled";
  }
  const auto* version = header.findTypedAttribute<Imf::IntAttribute>(kVersionKey);
  if (!version) return "missing int attribute mcgim.version";
  if (version->value() != kMcgimFormatVersion) return "unsupported mcgim.version " + std::to_string(version->value());
  const auto* charts = header.findTypedAttribute<Imf::IntAttribute>(kChartsKey);
  if (!charts) return "missing int attribute mcgim.charts";
  if (charts->value() < 0) return "negative mcgim.charts";
  return {};
}

// The header's mcgim.* text attributes into `image`: source, quantization, error, and the others as
// GeometryImage::attributes; the problem with them, empty when none.
std::string readTextAttributes(const Imf::Header& header, GeometryImage& image) {
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string key = it.name();
    if (key.compare(0, kPrefix.size(), kPrefix) != 0 || key == kVersionKey || key == kChartsKey || key == kLevelKey ||
        key == kLevelsKey)
      continue;
    const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
    if (!text) return "attribute " + key + " must be a string";
    if (key == kSourceKey)
      image.source = text->value();
    else if (key == kQuantizationKey) {
      auto q = parseQuantization(text->value());
      if (!q) return "malformed mcgim.quantization '" + text->value() + "'";
      image.quantization = *q;
    } else if (key == kErrorKey) {
      auto e = parseSourceError(text->value());
      if (!e) return "malformed mcgim.error '" + text->value() + "'";
      image.error = *e;
    } else
      image.attributes[key.substr(kPrefix.size())] = text->value();
  }
  return {};
}

// An image of the size, chart count and attributes `header` gives, its samples not yet read; `name` prefixes
// problems ("PATH" or "PATH: level K"). `level` / `levels` receive mcgim.level and mcgim.levels (-1 where absent).
Result<GeometryImage> imageForHeader(const Imf::Header& header, const std::string& name, int& level, int& levels) {
  if (std::string problem = layoutProblem(header); !problem.empty()) return badInput(name, problem);
  level = levels = -1;
  for (const char* key : {kLevelKey, kLevelsKey}) {
    if (header.find(key) == header.end()) continue;
    const auto* value = header.findTypedAttribute<Imf::IntAttribute>(key);
    if (!value) return badInput(name, std::string("attribute ") + key + " must be an int");
    (key == kLevelKey ? level : levels) = value->value();
  }
  const Imath::Box2i dw = header.dataWindow();
  GeometryImage image = makeGeometryImage(dw.max.x + 1, dw.max.y + 1);
  image.chart_count = uint32_t(header.findTypedAttribute<Imf::IntAttribute>(kChartsKey)->value());
  if (std::string problem = readTextAttributes(header, image); !problem.empty()) return badInput(name, problem);
  return image;
}

// The checks after the samples are read.
Status checkSamples(const GeometryImage& image, const std::string& name) {
  if (std::string problem = checkConsistency(image); !problem.empty()) return badInput(name, problem);
  if (image.quantization)
    if (const size_t i = offGrid(image); i < image.size())
      return badInput(name, sampleName(image, i) + ": position off the grid of mcgim.quantization");
  return okStatus();
}

// The rules that make levels one chain: level k in part k, as many parts as mcgim.levels (`numbering`, the
// parts' mcgim.level and mcgim.levels, -1 where absent; empty for a format that orders its levels itself),
// one chart set.
Status checkChain(const std::vector<GeometryImage>& levels, const std::vector<std::pair<int, int>>& numbering,
                  const std::string& path) {
  const int count = int(levels.size());
  for (int k = 0; k < count; ++k) {
    const auto [level, declared] = numbering.empty() ? std::pair<int, int>(k, count) : numbering[size_t(k)];
    const std::string where = "level " + std::to_string(k) + ": ";
    if (count > 1 && (level < 0 || declared < 0))
      return badInput(path, where + "missing int attribute mcgim.level or mcgim.levels");
    if (level >= 0 && level != k)
      return badInput(path, "part " + std::to_string(k) + " holds level " + std::to_string(level) + ": level " +
                                std::to_string(std::min(k, level)) + " is missing");
    if (declared >= 0 && declared != count)
      return badInput(path, "holds " + std::to_string(count) + " of " + std::to_string(declared) + " levels" +
                                (declared > count ? ": level " + std::to_string(count) + " is missing" : ""));
    if (k == 0) continue;
    if (levels[size_t(k)].chart_count != levels[0].chart_count)
      return badInput(path, where + std::to_string(levels[size_t(k)].chart_count) + " charts, level 0 has " +
                                std::to_string(levels[0].chart_count));
    auto id = [](const GeometryImage& image) {
      auto it = image.attributes.find("charts_id");
      return it == image.attributes.end() ? std::string("(none)") : it->second;
    };
    if (id(levels[size_t(k)]) != id(levels[0]))
      return badInput(path,
                      where + "charts " + id(levels[size_t(k)]) + " differ from level 0's (" + id(levels[0]) + ")");
  }
  return okStatus();
}

Result<std::vector<GeometryImage>> readChecked(const std::string& path) {
  bool multipart = false;
  if (std::string problem = checkHeaderFirst(path, multipart); !problem.empty()) return badInput(path, problem);
  std::vector<GeometryImage> levels;
  std::vector<std::pair<int, int>> numbering;
  if (!multipart) {
    Imf::InputFile file(path.c_str());
    int level = -1, count = -1;
    auto image = imageForHeader(file.header(), path, level, count);
    if (!image) return image.error();
    const Imath::Box2i dw = file.header().dataWindow();
    file.setFrameBuffer(frameBuffer(*image));
    file.readPixels(dw.min.y, dw.max.y);
    if (auto s = checkSamples(*image, path); !s) return s.error();
    levels.push_back(std::move(*image));
    numbering.push_back({level, count});
  } else {
    Imf::MultiPartInputFile file(path.c_str());
    for (int part = 0; part < file.parts(); ++part) {
      const std::string name = path + ": level " + std::to_string(part);
      int level = -1, count = -1;
      auto image = imageForHeader(file.header(part), name, level, count);
      if (!image) return image.error();
      Imf::InputPart input(file, part);
      const Imath::Box2i dw = file.header(part).dataWindow();
      input.setFrameBuffer(frameBuffer(*image));
      try {
        input.readPixels(dw.min.y, dw.max.y);
      } catch (const std::exception& e) {
        std::string what = e.what();
        std::replace(what.begin(), what.end(), '\n', ' ');
        return badInput(name, "truncated or corrupt samples: " + what);
      }
      if (auto s = checkSamples(*image, name); !s) return s.error();
      levels.push_back(std::move(*image));
      numbering.push_back({level, count});
    }
  }
  if (auto s = checkChain(levels, numbering, path); !s) return s.error();
  return levels;
}

// Level 0's text attributes from the headers alone, checked as readChecked checks them.
Result<std::map<std::string, std::string>> readExrAttributes(const std::string& path) {
  bool multipart = false;
  if (std::string problem = checkHeaderFirst(path, multipart); !problem.empty()) return badInput(path, problem);
  Imf::MultiPartInputFile file(path.c_str());
  if (file.parts() < 1) return badInput(path, "no parts");
  const Imf::Header& header = file.header(0);
  const std::string name = multipart ? path + ": level 0" : path;
  if (std::string problem = layoutProblem(header); !problem.empty()) return badInput(name, problem);
  GeometryImage image;
  if (std::string problem = readTextAttributes(header, image); !problem.empty()) return badInput(name, problem);
  return std::move(image.attributes);
}

// Whether the file at `path` starts with the .mcz magic; BadInput when it cannot be opened.
Result<bool> startsWithMczMagic(const std::string& path) {
  std::ifstream probe(path, std::ios::binary);
  if (!probe) return makeError(ErrorCode::BadInput, path + ": cannot open: " + std::strerror(errno));
  std::string magic(8, '\0');
  probe.read(magic.data(), 8);
  magic.resize(size_t(probe.gcount()));
  return hasMczMagic(magic);
}

// read(path), OpenEXR's exceptions turned into BadInput "PATH: ..." errors.
template <class Read>
auto guardedExrRead(const std::string& path, Read read) -> decltype(read(path)) {
  try {
    return read(path);
  } catch (const std::bad_alloc&) {
    return badInput(path, "out of memory while reading (corrupt sizes?)");
  } catch (const std::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    return badInput(path, "invalid OpenEXR data: " + what);
  } catch (...) {
    return badInput(path, "invalid OpenEXR data");
  }
}

}  // namespace

Result<std::vector<GeometryImage>> readMcgimLevels(const std::string& path) {
  auto mcz = startsWithMczMagic(path);
  if (!mcz) return mcz.error();
  if (*mcz) {
    auto levels = readMcz(path);
    if (!levels) return levels.error();
    if (auto s = checkChain(*levels, {}, path); !s) return s.error();
    return levels;
  }
  return guardedExrRead(path, readChecked);
}

Result<std::map<std::string, std::string>> readMcgimAttributes(const std::string& path) {
  auto mcz = startsWithMczMagic(path);
  if (!mcz) return mcz.error();
  if (*mcz) return readMczAttributes(path);
  return guardedExrRead(path, readExrAttributes);
}

Result<GeometryImage> readMcgim(const std::string& path) {
  auto levels = readMcgimLevels(path);
  if (!levels) return levels.error();
  return std::move(levels->front());
}

std::string checkStorableSize(const GeometryImage& image) {
  if (image.width < 1 || image.height < 1) return "empty geometry image";
  if (image.width > kMaxMcgimDimension || image.height > kMaxMcgimDimension ||
      int64_t(image.width) * image.height > kMaxMcgimSamples)
    return "geometry image too large to store";
  if (image.position.size() != image.size() || image.chart.size() != image.size())
    return "geometry image arrays do not match its size";
  return {};
}

namespace {

// The problem that keeps `image` out of a file; empty when none.
std::string checkWritable(const GeometryImage& image) {
  if (std::string problem = checkStorableSize(image); !problem.empty()) return problem;
  if (image.chart_count > uint32_t(std::numeric_limits<int>::max())) return "chart count too large to store";
  if (std::string problem = checkConsistency(image); !problem.empty()) return problem;
  for (const auto& [key, value] : image.attributes) {
    const std::string name = std::string(kPrefix) + key;
    if (key.empty() || key.find('\0') != std::string::npos || name.size() > 255)
      return "invalid attribute key '" + key + "'";
    if (reservedKey(name)) return "attribute key '" + key + "' is reserved";
    (void)value;
  }
  if (image.error && !parseSourceError(formatSourceError(*image.error))) return "invalid level error";
  return {};
}

Imf::Header headerFor(const GeometryImage& image) {
  Imf::Header header(image.width, image.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.channels().insert(kChannels[0], Imf::Channel(Imf::FLOAT));
  header.channels().insert(kChannels[1], Imf::Channel(Imf::FLOAT));
  header.channels().insert(kChannels[2], Imf::Channel(Imf::FLOAT));
  header.channels().insert(kChannels[3], Imf::Channel(Imf::UINT));
  header.insert(kVersionKey, Imf::IntAttribute(kMcgimFormatVersion));
  header.insert(kChartsKey, Imf::IntAttribute(int(image.chart_count)));
  header.insert(kSourceKey, Imf::StringAttribute(image.source));
  // Recorded only while it holds (positions moved after decoding leave the grid).
  if (image.quantization && offGrid(image) == image.size())
    header.insert(kQuantizationKey, Imf::StringAttribute(formatQuantization(*image.quantization)));
  if (image.error) header.insert(kErrorKey, Imf::StringAttribute(formatSourceError(*image.error)));
  for (const auto& [key, value] : image.attributes)
    header.insert(std::string(kPrefix) + key, Imf::StringAttribute(value));
  return header;
}

// writeMcgimLevels without copying the images.
Status writeLevels(const std::vector<const GeometryImage*>& levels, const std::string& path) {
  if (levels.empty() || levels.size() > kMaxLevels)
    return makeError(ErrorCode::BadUsage, path + ": a chain holds 1 to " + std::to_string(kMaxLevels) + " levels");
  for (size_t k = 0; k < levels.size(); ++k)
    if (std::string problem = checkWritable((*levels[k])); !problem.empty()) {
      const ErrorCode code =
          problem == "geometry image arrays do not match its size" ? ErrorCode::Internal : ErrorCode::BadInput;
      return makeError(code, path + ": " + (levels.size() > 1 ? "level " + std::to_string(k) + ": " : "") + problem);
    }
  if (levels.size() > 1) {
    std::vector<GeometryImage> heads;  // chart counts and attributes only: what checkChain compares
    for (size_t k = 0; k < levels.size(); ++k) {
      GeometryImage h;
      h.chart_count = (*levels[k]).chart_count;
      h.attributes = (*levels[k]).attributes;
      heads.push_back(std::move(h));
    }
    if (auto s = checkChain(heads, {}, path); !s) return s.error();
  }

  auto out = AtomicFile::create(path);
  if (!out) return out.error();
  const std::string& tmp = out->temporaryPath();
  auto fail = [&](ErrorCode code, const std::string& why) { return makeError(code, path + ": " + why); };
  try {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) return fail(ErrorCode::Io, std::string("cannot write: ") + std::strerror(errno));
    {
      Imf::StdOFStream stream(os, tmp.c_str());
      // OpenEXR only reads from the slices; the const_casts never write.
      if (levels.size() == 1) {
        Imf::OutputFile file(stream, headerFor((*levels[0])));
        file.setFrameBuffer(frameBuffer(const_cast<GeometryImage&>((*levels[0]))));
        file.writePixels((*levels[0]).height);
      } else {
        std::vector<Imf::Header> headers;
        for (size_t k = 0; k < levels.size(); ++k) {
          Imf::Header h = headerFor((*levels[k]));
          h.setName("level" + std::to_string(k));
          h.displayWindow() =
              Imath::Box2i({0, 0}, {(*levels[0]).width - 1, (*levels[0]).height - 1});  // shared by all parts
          h.setType(Imf::SCANLINEIMAGE);
          h.insert(kLevelKey, Imf::IntAttribute(int(k)));
          h.insert(kLevelsKey, Imf::IntAttribute(int(levels.size())));
          headers.push_back(std::move(h));
        }
        Imf::MultiPartOutputFile file(stream, headers.data(), int(headers.size()));
        for (size_t k = 0; k < levels.size(); ++k) {
          Imf::OutputPart part(file, int(k));
          part.setFrameBuffer(frameBuffer(const_cast<GeometryImage&>((*levels[k]))));
          part.writePixels((*levels[k]).height);
        }
      }
    }
    os.flush();
    os.close();
    if (os.fail()) return fail(ErrorCode::Io, "write failed");
  } catch (const std::exception& e) {
    return fail(ErrorCode::Io, std::string("cannot write OpenEXR: ") + e.what());
  }
  return out->commit();
}

}  // namespace

Status writeMcgimLevels(const std::vector<GeometryImage>& levels, const std::string& path) {
  std::vector<const GeometryImage*> p;
  for (const GeometryImage& level : levels) p.push_back(&level);
  return writeLevels(p, path);
}

Status writeMcgim(const GeometryImage& image, const std::string& path) { return writeLevels({&image}, path); }

namespace {
bool hasExtension(const std::string& path, std::string_view want) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](char c) { return char(std::tolower(uint8_t(c))); });
  return ext == want;
}
}  // namespace

bool isMcgimPath(const std::string& path) { return hasExtension(path, ".exr") || isMczPath(path); }
bool isMczPath(const std::string& path) { return hasExtension(path, ".mcz"); }

}  // namespace mcgim
