// MCGIM files (§3 representation stored losslessly): OpenEXR scanline image, FLOAT X, Y, Z and UINT chart,
// ZIP compression (lossless, keeps NaN), header attributes mcgim.*. OpenEXR 3.1 C++ API, FrameBuffer slices.
#include "mcgim_file.h"

#include "mcz.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>
#include <ImfStringAttribute.h>
#include <ImfVersion.h>
#include <unistd.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

namespace mcgim {

namespace {

constexpr const char* kChannels[4] = {"X", "Y", "Z", "chart"};
constexpr const char* kVersionKey = "mcgim.version";
constexpr const char* kChartsKey = "mcgim.charts";
constexpr const char* kSourceKey = "mcgim.source";
// "BITS ORIGIN_X ORIGIN_Y ORIGIN_Z STEP", floats in hexadecimal (exact): GeometryImage::quantization.
constexpr const char* kQuantizationKey = "mcgim.quantization";
constexpr std::string_view kPrefix = "mcgim.";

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
    if (nans == 3 && c != kUndefinedChart) return sampleName(image, i) + ": undefined position with chart " + std::to_string(c);
    if (c != kUndefinedChart && c >= image.chart_count)
      return sampleName(image, i) + ": chart " + std::to_string(c) + " >= chart count " + std::to_string(image.chart_count);
  }
  return {};
}

Imf::FrameBuffer frameBuffer(GeometryImage& image) {
  Imf::FrameBuffer fb;
  const size_t ps = sizeof(Float3), cs = sizeof(uint32_t);
  for (int k = 0; k < 3; ++k)
    fb.insert(kChannels[k], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&image.position[0][k]), ps,
                                       ps * size_t(image.width)));
  fb.insert(kChannels[3], Imf::Slice(Imf::UINT, reinterpret_cast<char*>(image.chart.data()), cs,
                                     cs * size_t(image.width)));
  return fb;
}

// Value size of the OpenEXR 3.1 attribute types whose readers read a fixed number of bytes whatever the
// declared size (a mismatch would desynchronize OpenEXR's parse from the walk below); 0 for other types.
int fixedAttributeSize(const std::string& type) {
  static const std::pair<const char*, int> kSizes[] = {
      {"box2i", 16}, {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"double", 8}, {"envmap", 1},
      {"float", 4},  {"int", 4},    {"keycode", 28},        {"lineOrder", 1},   {"m33f", 36},  {"m33d", 72},
      {"m44f", 64},  {"m44d", 128}, {"rational", 8},        {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
      {"v2f", 8},    {"v2d", 16},   {"v3i", 12},            {"v3f", 12},        {"v3d", 24},   {"deepImageState", 1}};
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

// Walks the attribute list of a single-part header (name\0 type\0 int32 size, value; an empty name ends it)
// and checks every size against the file size and, where OpenEXR reads by type or content instead of by
// size, against the type and the content, so that OpenEXR never allocates for a corrupt size.
std::string checkAttributeSizes(const std::string& path) {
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
  for (int count = 0; count < 10000; ++count) {
    if (!readName(name)) return "truncated or corrupt header";
    if (name.empty()) return {};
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

// Checks the header before OpenEXR sizes anything by it: the magic number, attribute sizes, then the data
// window.
std::string checkHeaderFirst(const std::string& path) {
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
  if (Imf::getVersion(version) != Imf::EXR_VERSION) return "unsupported OpenEXR version " + std::to_string(Imf::getVersion(version));
  if (Imf::isMultiPart(version)) return "multi-part OpenEXR files are not MCGIMs";
  if (Imf::isNonImage(version)) return "deep OpenEXR files are not MCGIMs";
  if (std::string problem = checkAttributeSizes(path); !problem.empty()) return problem;
  Imf::Header header;
  header.readFrom(is, version);
  const Imath::Box2i dw = header.dataWindow();
  if (dw.min.x != 0 || dw.min.y != 0) return "data window must start at (0, 0)";
  const int64_t w = int64_t(dw.max.x) + 1, h = int64_t(dw.max.y) + 1;
  if (w < 1 || h < 1) return "empty data window";
  if (w > kMaxMcgimDimension || h > kMaxMcgimDimension || w * h > kMaxMcgimSamples)
    return "absurd dimensions " + std::to_string(w) + "x" + std::to_string(h);
  return {};
}

Result<GeometryImage> readChecked(const std::string& path) {
  if (std::string problem = checkHeaderFirst(path); !problem.empty()) return badInput(path, problem);
  Imf::InputFile file(path.c_str());
  const Imf::Header& header = file.header();
  const Imath::Box2i dw = header.dataWindow();
  // Only lossless compression keeps positions and NaN exact (PXR24 and DWA damage FLOAT data).
  switch (header.compression()) {
    case Imf::NO_COMPRESSION:
    case Imf::RLE_COMPRESSION:
    case Imf::ZIPS_COMPRESSION:
    case Imf::ZIP_COMPRESSION:
    case Imf::PIZ_COMPRESSION: break;
    default: return badInput(path, "lossy compression (" + std::to_string(int(header.compression())) + ") cannot store an MCGIM");
  }
  const Imf::ChannelList& channels = header.channels();
  for (auto it = channels.begin(); it != channels.end(); ++it) {
    const std::string name = it.name();
    if (std::find_if(std::begin(kChannels), std::end(kChannels), [&](const char* c) { return name == c; }) ==
        std::end(kChannels))
      return badInput(path, "unexpected channel '" + name + "'");
  }
  for (int k = 0; k < 4; ++k) {
    const Imf::Channel* c = channels.findChannel(kChannels[k]);
    if (!c) return badInput(path, std::string("missing channel '") + kChannels[k] + "'");
    const Imf::PixelType want = k < 3 ? Imf::FLOAT : Imf::UINT;
    if (c->type != want)
      return badInput(path, std::string("channel '") + kChannels[k] + "' must be " + (k < 3 ? "FLOAT" : "UINT"));
    if (c->xSampling != 1 || c->ySampling != 1)
      return badInput(path, std::string("channel '") + kChannels[k] + "' is subsampled");
  }
  const auto* version = header.findTypedAttribute<Imf::IntAttribute>(kVersionKey);
  if (!version) return badInput(path, "missing int attribute mcgim.version");
  if (version->value() != kMcgimFormatVersion)
    return badInput(path, "unsupported mcgim.version " + std::to_string(version->value()));
  const auto* charts = header.findTypedAttribute<Imf::IntAttribute>(kChartsKey);
  if (!charts) return badInput(path, "missing int attribute mcgim.charts");
  if (charts->value() < 0) return badInput(path, "negative mcgim.charts");

  GeometryImage image = makeGeometryImage(dw.max.x + 1, dw.max.y + 1);
  image.chart_count = uint32_t(charts->value());
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string name = it.name();
    if (name.compare(0, kPrefix.size(), kPrefix) != 0 || name == kVersionKey || name == kChartsKey) continue;
    const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
    if (!text) return badInput(path, "attribute " + name + " must be a string");
    if (name == kSourceKey) image.source = text->value();
    else if (name == kQuantizationKey) {
      auto q = parseQuantization(text->value());
      if (!q) return badInput(path, "malformed mcgim.quantization '" + text->value() + "'");
      image.quantization = *q;
    } else image.attributes[name.substr(kPrefix.size())] = text->value();
  }
  file.setFrameBuffer(frameBuffer(image));
  file.readPixels(dw.min.y, dw.max.y);
  if (std::string problem = checkConsistency(image); !problem.empty()) return badInput(path, problem);
  if (image.quantization)
    if (const size_t i = offGrid(image); i < image.size())
      return badInput(path, sampleName(image, i) + ": position off the grid of mcgim.quantization");
  return image;
}

}  // namespace

Result<GeometryImage> readMcgim(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) return makeError(ErrorCode::BadInput, path + ": cannot open: " + std::strerror(errno));
    std::string magic(8, '\0');
    probe.read(magic.data(), 8);
    magic.resize(size_t(probe.gcount()));
    if (hasMczMagic(magic)) {
      auto levels = readMcz(path);
      if (!levels) return levels.error();
      return std::move(levels->front());
    }
  }
  try {
    return readChecked(path);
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

Status writeMcgim(const GeometryImage& image, const std::string& path) {
  if (image.width < 1 || image.height < 1) return makeError(ErrorCode::BadInput, path + ": empty geometry image");
  if (image.width > kMaxMcgimDimension || image.height > kMaxMcgimDimension ||
      int64_t(image.width) * image.height > kMaxMcgimSamples)
    return makeError(ErrorCode::BadInput, path + ": geometry image too large to store");
  if (image.position.size() != image.size() || image.chart.size() != image.size())
    return makeError(ErrorCode::Internal, path + ": geometry image arrays do not match its size");
  if (image.chart_count > uint32_t(std::numeric_limits<int>::max()))
    return makeError(ErrorCode::BadInput, path + ": chart count too large to store");
  if (std::string problem = checkConsistency(image); !problem.empty())
    return makeError(ErrorCode::BadInput, path + ": " + problem);
  for (const auto& [key, value] : image.attributes) {
    const std::string name = std::string(kPrefix) + key;
    if (key.empty() || key.find('\0') != std::string::npos || name.size() > 255)
      return makeError(ErrorCode::BadInput, path + ": invalid attribute key '" + key + "'");
    if (name == kVersionKey || name == kChartsKey || name == kSourceKey || name == kQuantizationKey)
      return makeError(ErrorCode::BadInput, path + ": attribute key '" + key + "' is reserved");
    (void)value;
  }

  std::string tmp = path + ".tmp-XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) return makeError(ErrorCode::Io, path + ": cannot create temporary file: " + std::strerror(errno));
  fchmod(fd, 0644);
  close(fd);
  auto fail = [&](ErrorCode code, const std::string& why) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return makeError(code, path + ": " + why);
  };
  try {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) return fail(ErrorCode::Io, std::string("cannot write: ") + std::strerror(errno));
    {
      Imf::StdOFStream stream(os, tmp.c_str());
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
      for (const auto& [key, value] : image.attributes)
        header.insert(std::string(kPrefix) + key, Imf::StringAttribute(value));
      Imf::OutputFile file(stream, header);
      // OpenEXR only reads from the slices; the const_cast never writes.
      file.setFrameBuffer(frameBuffer(const_cast<GeometryImage&>(image)));
      file.writePixels(image.height);
    }
    os.flush();
    os.close();
    if (os.fail()) return fail(ErrorCode::Io, "write failed");
  } catch (const std::exception& e) {
    return fail(ErrorCode::Io, std::string("cannot write OpenEXR: ") + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return fail(ErrorCode::Io, "cannot rename temporary file: " + ec.message());
  return okStatus();
}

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
