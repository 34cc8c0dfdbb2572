// Compact MCGIM files: quantization, prediction within charts, zstd-coded byte planes (mcz.h). Compiled with
// -ffp-contract=off: dequantizeCoordinate must round as shaders/expand.comp does.
#include "mcz.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>

#include "mcgim_file.h"

namespace mcgim {

namespace {

constexpr char kMagic[8] = {'\x89', 'M', 'C', 'Z', '\r', '\n', '\x1a', '\n'};
constexpr int kHierarchySpacing = 8;  // the coarsest grid of McgimPredictor::Hierarchical
// Largest file the reader takes: every sample's floats and chart id uncompressed, with room to spare.
constexpr uint64_t kMaxMczFile = uint64_t(kMaxMcgimSamples) * 32;
// The attribute key that holds GeometryImage::error (reserved: an image's own attribute of that key is refused).
constexpr const char* kErrorAttribute = "error";

using Code3 = std::array<int32_t, 3>;

int planeCount(uint64_t max_value) {
  int n = 1;
  while (n < 4 && (max_value >> (8 * n)) != 0) ++n;
  return n;
}
int residualPlanes(int bits) { return planeCount((uint64_t(1) << (bits + 1)) - 1); }

uint32_t zigzag(int32_t r) { return (uint32_t(r) << 1) ^ uint32_t(r >> 31); }
int32_t unzigzag(uint32_t u) { return int32_t(u >> 1) ^ -int32_t(u & 1); }

// ---- Prediction: one traversal for both directions. `visit(i, prediction)` sees the defined samples in
// decoding order and returns the code of sample i; codes[j] of every sample j visited before i is final when i
// is visited. Which rule predicts a sample depends on the chart map alone, so the decoder knows each
// residual's group before its value. ----

// Residuals are coded in groups of like statistics, each with its own zstd streams (entropy tables).
enum ResidualGroup : int {
  kGroupFar = 0,
  kGroupLinear = 1,
  kGroupSmooth = 2,
  kGroupFinest = 3,
  kGroupSeam = 4,
  kResidualGroups = 5
};

struct Prediction {
  std::array<int32_t, 3> code;
  int group;
};

struct PredictionGrid {
  int width, height;
  const std::vector<uint32_t>& chart;
  Code3* codes;  // width*height: a visited sample's code; read only where the chart map is defined
  int32_t max_code;
  Code3 last;  // the code of the sample visited last (mid-range before the first)

  bool same(int x, int y, uint32_t c) const {
    return x >= 0 && y >= 0 && x < width && y < height && chart[size_t(y) * size_t(width) + size_t(x)] == c;
  }
  const Code3& code(size_t i) const { return codes[i]; }
  void setCode(size_t i, const Code3& c) { codes[i] = c; }
  const Code3& at(int x, int y) const { return code(size_t(y) * size_t(width) + size_t(x)); }
  template <class F>
  Prediction make(F f, int group) const {
    Prediction p{{}, group};
    for (int k = 0; k < 3; ++k) p.code[size_t(k)] = int32_t(std::clamp<int64_t>(f(k), 0, max_code));
    return p;
  }
};

// Row-major traversal at spacing s over the samples whose coordinates are multiples of s: left + up −
// up-left, else linear extrapolation along the row or the column, else the nearest decoded neighbour.
Prediction parallelogramPrediction(const PredictionGrid& g, int x, int y, int s, uint32_t c) {
  const bool l = g.same(x - s, y, c), u = g.same(x, y - s, c), ul = g.same(x - s, y - s, c);
  const int group = s == 1 ? kGroupFinest : kGroupFar;
  if (l && u && ul) {
    const auto &a = g.at(x - s, y), &b = g.at(x, y - s), &d = g.at(x - s, y - s);
    return g.make([&](int k) { return int64_t(a[k]) + b[k] - d[k]; }, group);
  }
  for (const auto& [dx, dy] : {std::array<int, 2>{1, 0}, std::array<int, 2>{0, 1}})
    if (g.same(x - dx * s, y - dy * s, c) && g.same(x - 2 * dx * s, y - 2 * dy * s, c)) {
      const auto &a = g.at(x - dx * s, y - dy * s), &b = g.at(x - 2 * dx * s, y - 2 * dy * s);
      return g.make([&](int k) { return 2 * int64_t(a[k]) - b[k]; }, s == 1 ? kGroupLinear : kGroupFar);
    }
  for (const auto& [dx, dy] :
       {std::array<int, 2>{-1, 0}, std::array<int, 2>{0, -1}, std::array<int, 2>{-1, -1}, std::array<int, 2>{1, -1}})
    if (g.same(x + dx * s, y + dy * s, c)) return {g.at(x + dx * s, y + dy * s), kGroupFar};
  return {g.last, kGroupFar};
}

// Sample (x, y) from samples at ±s and ±3s along (dx, dy), all decoded before it: the cubic rule, else the
// midpoint, else quadratic extrapolation from one side, else the nearest along the line; else the first
// same-chart sample among `fallback` offsets (in units of s); else the last visited code.
Prediction interpolationPrediction(const PredictionGrid& g, int x, int y, int s, int dx, int dy, uint32_t c,
                                   const std::array<std::array<int, 2>, 5>& fallback, int fallback_count) {
  const int ax = x - dx * s, ay = y - dy * s, bx = x + dx * s, by = y + dy * s;
  const int aax = x - 3 * dx * s, aay = y - 3 * dy * s, bbx = x + 3 * dx * s, bby = y + 3 * dy * s;
  const bool a = g.same(ax, ay, c), b = g.same(bx, by, c);
  const bool aa = a && g.same(aax, aay, c), bb = b && g.same(bbx, bby, c);
  if (a && b) {
    const auto &pa = g.at(ax, ay), &pb = g.at(bx, by);
    if (aa && bb) {
      const auto &paa = g.at(aax, aay), &pbb = g.at(bbx, bby);
      return g.make([&](int k) { return (9 * (int64_t(pa[k]) + pb[k]) - paa[k] - pbb[k] + 8) >> 4; },
                    s == 1 ? kGroupFinest : kGroupSmooth);
    }
    if (aa || bb) {  // quadratic through -3s, -s, +s (or its mirror)
      const auto &near = aa ? pa : pb, &far_side = aa ? pb : pa, &outer = aa ? g.at(aax, aay) : g.at(bbx, bby);
      return g.make([&](int k) { return (6 * int64_t(near[k]) + 3 * far_side[k] - outer[k] + 4) >> 3; }, kGroupLinear);
    }
    return g.make([&](int k) { return (int64_t(pa[k]) + pb[k] + 1) >> 1; }, kGroupLinear);
  }
  if (aa || bb) {
    const auto &p1 = aa ? g.at(ax, ay) : g.at(bx, by), &p3 = aa ? g.at(aax, aay) : g.at(bbx, bby);
    return g.make([&](int k) { return (3 * int64_t(p1[k]) - p3[k] + 1) >> 1; }, kGroupLinear);
  }
  if (a) return {g.at(ax, ay), kGroupFar};
  if (b) return {g.at(bx, by), kGroupFar};
  for (int k = 0; k < fallback_count; ++k) {
    const int fx = x + fallback[size_t(k)][0] * s, fy = y + fallback[size_t(k)][1] * s;
    if (g.same(fx, fy, c)) return {g.at(fx, fy), kGroupFar};
  }
  return {g.last, kGroupFar};
}

// §4.5 zippering gives the samples along a cut-path the same position in both charts it separates. The
// decoded boundary samples (a 4-neighbour outside the chart) of every chart, by cell of side 2^shift codes:
// a boundary sample whose prediction has another chart's boundary sample within `radius` (L∞, in codes) is
// predicted by the nearest such sample instead (ties: the smaller L1 distance, then the smaller index).
struct SeamIndex {
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  struct Slot {
    uint64_t key = kEmpty;
    uint32_t head = UINT32_MAX;  // the entry inserted last into this cell
  };
  struct Entry {
    Code3 code;
    uint32_t chart, sample;
    uint32_t next;  // the entry inserted into the same cell before it (UINT32_MAX: none)
  };
  int32_t radius = 0;
  int shift = 0;  // cells of 2^shift >= 4 * radius codes: the box p ± radius meets one or two per axis
  int table_bits = 0;
  std::vector<Slot> slots;  // open addressing, linear probing
  std::vector<Entry> entries;

  SeamIndex(int32_t r, size_t capacity) : radius(r) {
    if (radius <= 0) return;
    while ((int32_t(1) << shift) < 4 * radius) ++shift;
    while ((size_t(1) << table_bits) < 2 * capacity + 2) ++table_bits;
    slots.assign(size_t(1) << table_bits, Slot{});
    entries.reserve(capacity);
  }
  static uint64_t key(int64_t cx, int64_t cy, int64_t cz) {
    return uint64_t(cx & 0x1FFFFF) | uint64_t(cy & 0x1FFFFF) << 21 | uint64_t(cz & 0x1FFFFF) << 42;
  }
  size_t slot(uint64_t k) const {
    size_t h = size_t((k * 0x9E3779B97F4A7C15ull) >> (64 - table_bits));
    while (slots[h].key != kEmpty && slots[h].key != k) h = (h + 1) & (slots.size() - 1);
    return h;
  }
  void insert(const Code3& code, uint32_t chart, uint32_t sample) {
    const uint64_t k = key(code[0] >> shift, code[1] >> shift, code[2] >> shift);
    Slot& s = slots[slot(k)];
    s.key = k;
    entries.push_back({code, chart, sample, s.head});
    s.head = uint32_t(entries.size() - 1);
  }
  // The nearest indexed sample of a chart other than c, or nullptr.
  const Entry* nearest(const Code3& p, uint32_t c) const {
    const Entry* best = nullptr;
    int64_t best_inf = 0, best_l1 = 0;
    std::array<int64_t, 3> lo, hi;
    for (size_t k = 0; k < 3; ++k) {
      lo[k] = (int64_t(p[k]) - radius) >> shift;
      hi[k] = (int64_t(p[k]) + radius) >> shift;
    }
    for (int64_t cz = lo[2]; cz <= hi[2]; ++cz)
      for (int64_t cy = lo[1]; cy <= hi[1]; ++cy)
        for (int64_t cx = lo[0]; cx <= hi[0]; ++cx) {
          const Slot& s = slots[slot(key(cx, cy, cz))];
          for (uint32_t e = s.head; e != UINT32_MAX; e = entries[e].next) {
            const Entry& entry = entries[e];
            if (entry.chart == c) continue;
            int64_t inf = 0, l1 = 0;
            for (size_t k = 0; k < 3; ++k) {
              const int64_t d = std::abs(int64_t(entry.code[k]) - p[k]);
              inf = std::max(inf, d);
              l1 += d;
            }
            if (inf > radius) continue;
            if (!best || inf < best_inf ||
                (inf == best_inf && (l1 < best_l1 || (l1 == best_l1 && entry.sample < best->sample)))) {
              best = &entry;
              best_inf = inf;
              best_l1 = l1;
            }
          }
        }
    return best;
  }
};

template <class Visit>
void forEachPrediction(PredictionGrid& g, McgimPredictor predictor, int32_t seam_radius, Visit visit) {
  auto chartOf = [&](int x, int y) { return g.chart[size_t(y) * size_t(g.width) + size_t(x)]; };
  // Chart boundary samples: a 4-neighbour outside the chart.
  std::vector<uint8_t> boundary;
  size_t boundary_count = 0;
  if (seam_radius > 0) {
    boundary.assign(g.chart.size(), 0);
    const size_t w = size_t(g.width);
    const size_t h = size_t(g.height);
    const std::vector<uint32_t>& ch = g.chart;
    for (size_t y = 0; y < h; ++y)
      for (size_t x = 0; x < w; ++x) {
        const size_t i = y * w + x;
        const uint32_t c = ch[i];
        const bool b = c != kUndefinedChart && (x == 0 || ch[i - 1] != c || x + 1 == w || ch[i + 1] != c || y == 0 ||
                                                ch[i - w] != c || y + 1 == h || ch[i + w] != c);
        boundary[i] = b;
        boundary_count += b;
      }
  }
  SeamIndex seams(seam_radius, boundary_count);
  auto step = [&](int x, int y, Prediction prediction) {
    const size_t i = size_t(y) * size_t(g.width) + size_t(x);
    const uint32_t c = chartOf(x, y);
    const bool on_boundary = seam_radius > 0 && boundary[i];
    if (on_boundary)
      if (const SeamIndex::Entry* twin = seams.nearest(prediction.code, c)) prediction = {twin->code, kGroupSeam};
    g.last = visit(i, prediction);
    if (on_boundary) seams.insert(g.last, c, uint32_t(i));
  };
  const int coarse = predictor == McgimPredictor::Parallelogram ? 1 : kHierarchySpacing;
  for (int y = 0; y < g.height; y += coarse)
    for (int x = 0; x < g.width; x += coarse)
      if (chartOf(x, y) != kUndefinedChart) step(x, y, parallelogramPrediction(g, x, y, coarse, chartOf(x, y)));
  // Spacing 2s -> s: first the new columns of the rows already decoded (along x), then the new rows (along y).
  static constexpr std::array<std::array<int, 2>, 5> kAlongX = {{{-1, -2}, {1, -2}, {-1, 2}, {1, 2}, {0, 0}}};
  static constexpr std::array<std::array<int, 2>, 5> kAlongY = {{{-1, 0}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}}};
  for (int s = coarse / 2; s >= 1; s /= 2) {
    for (int y = 0; y < g.height; y += 2 * s)
      for (int x = s; x < g.width; x += 2 * s)
        if (const uint32_t c = chartOf(x, y); c != kUndefinedChart)
          step(x, y, interpolationPrediction(g, x, y, s, 1, 0, c, kAlongX, 4));
    for (int y = s; y < g.height; y += 2 * s)
      for (int x = 0; x < g.width; x += s)
        if (const uint32_t c = chartOf(x, y); c != kUndefinedChart)
          step(x, y, interpolationPrediction(g, x, y, s, 0, 1, c, kAlongY, 5));
  }
}

// ---- Byte streams ----

void putU32(std::string& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(char(uint8_t(v >> (8 * k))));
}
void putU64(std::string& out, uint64_t v) {
  for (int k = 0; k < 8; ++k) out.push_back(char(uint8_t(v >> (8 * k))));
}
void putF32(std::string& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  putU32(out, v);
}
void putString(std::string& out, const std::string& s) {
  putU32(out, uint32_t(s.size()));
  out += s;
}

// A bounded reader: every read checks the bytes left; a failed read sets `ok` false and returns zeros.
struct Reader {
  std::string_view bytes;
  size_t pos = 0;
  bool ok = true;

  bool has(uint64_t n) const { return ok && n <= bytes.size() - pos; }
  uint64_t unsignedLE(int n) {
    if (!has(uint64_t(n))) return ok = false, 0;
    uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= uint64_t(uint8_t(bytes[pos + size_t(k)])) << (8 * k);
    pos += size_t(n);
    return v;
  }
  uint32_t u32() { return uint32_t(unsignedLE(4)); }
  uint64_t u64() { return unsignedLE(8); }
  uint8_t u8() { return uint8_t(unsignedLE(1)); }
  float f32() {
    const uint32_t v = u32();
    float f;
    std::memcpy(&f, &v, 4);
    return f;
  }
  std::string string() {
    const uint32_t n = u32();
    if (!has(n)) return ok = false, std::string();
    std::string s(bytes.substr(pos, n));
    pos += n;
    return s;
  }
};

// Byte k of every value.
std::string bytePlane(const std::vector<uint32_t>& values, int k) {
  std::string out(values.size(), '\0');
  for (size_t i = 0; i < values.size(); ++i) out[i] = char(uint8_t(values[i] >> (8 * k)));
  return out;
}

Result<std::string> compress(std::string_view raw, int level) {
  std::string out(ZSTD_compressBound(raw.size()), '\0');
  const size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) return makeError(ErrorCode::Internal, std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

// A zstd decompression context for every stream of one file.
struct Decompressor {
  ZSTD_DCtx* context = ZSTD_createDCtx();
  Decompressor() = default;
  Decompressor(const Decompressor&) = delete;
  Decompressor& operator=(const Decompressor&) = delete;
  ~Decompressor() { ZSTD_freeDCtx(context); }

  // One zstd frame whose declared and actual content size is exactly `size`, into out[0, size); false on any
  // mismatch.
  bool operator()(std::string_view frame, size_t size, uint8_t* out) const {
    if (!context) return false;
    if (ZSTD_getFrameContentSize(frame.data(), frame.size()) != size) return false;
    if (ZSTD_findFrameCompressedSize(frame.data(), frame.size()) != frame.size()) return false;
    const size_t n = ZSTD_decompressDCtx(context, out, size, frame.data(), frame.size());
    return !ZSTD_isError(n) && n == size;
  }
};

std::string checkImage(const GeometryImage& image) {
  if (std::string problem = checkStorableSize(image); !problem.empty()) return problem;
  for (size_t i = 0; i < image.size(); ++i) {
    const uint32_t c = image.chart[i];
    if (c != kUndefinedChart && c >= image.chart_count) return "chart id out of range";
    const Float3& p = image.position[i];
    if (c != kUndefinedChart && !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
      return "a defined sample has a non-finite position";
  }
  if (image.attributes.count(kErrorAttribute))
    return std::string("attribute key '") + kErrorAttribute + "' is reserved";
  if (image.error && !parseSourceError(formatSourceError(*image.error))) return "invalid level error";
  return {};
}

// One level's header fields (appended to `header`) and streams (returned), with this seam radius.
Result<std::string> encodeLevel(const GeometryImage& image, const EncodeOptions& options, int32_t seam_radius,
                                std::string& header) {
  const bool keep = image.quantization && image.quantization->bits == options.bits;
  const PositionQuantization q = keep ? *image.quantization : quantizationFor(image, options.bits);
  std::vector<Code3> codes(image.size(), {0, 0, 0});
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i))
      for (size_t k = 0; k < 3; ++k)
        codes[i][k] = int32_t(quantizeCoordinate(image.position[i][k], q.origin[k], q.step, q.bits));

  // residuals[g][axis]: zigzagged, in visiting order.
  std::array<std::array<std::vector<uint32_t>, 3>, kResidualGroups> residuals;
  PredictionGrid grid{image.width, image.height, image.chart, codes.data(), int32_t((uint64_t(1) << q.bits) - 1), {}};
  grid.last.fill(int32_t(1) << (q.bits - 1));
  forEachPrediction(grid, options.predictor, seam_radius, [&](size_t i, const Prediction& p) {
    for (size_t k = 0; k < 3; ++k) residuals[size_t(p.group)][k].push_back(zigzag(codes[i][k] - p.code[k]));
    return codes[i];
  });

  std::vector<std::string> streams;
  std::vector<uint32_t> chart_values(image.size());
  for (size_t i = 0; i < image.size(); ++i) chart_values[i] = image.defined(i) ? image.chart[i] + 1 : 0;
  const int chart_planes = planeCount(uint64_t(image.chart_count));
  for (int k = 0; k < chart_planes; ++k) streams.push_back(bytePlane(chart_values, k));
  for (const auto& group : residuals)
    for (int k = 0; k < residualPlanes(q.bits); ++k) {
      std::string plane;
      for (const auto& axis : group) plane += bytePlane(axis, k);
      streams.push_back(std::move(plane));
    }

  putU32(header, uint32_t(image.width));
  putU32(header, uint32_t(image.height));
  putU32(header, image.chart_count);
  header.push_back(char(q.bits));
  header.push_back(char(options.predictor));
  header.append(2, '\0');
  for (float o : q.origin) putF32(header, o);
  putF32(header, q.step);
  putU32(header, uint32_t(seam_radius));
  putString(header, image.source);
  putU32(header, uint32_t(image.attributes.size() + (image.error ? 1 : 0)));
  for (const auto& [key, value] : image.attributes) {
    putString(header, key);
    putString(header, value);
  }
  if (image.error) {
    putString(header, kErrorAttribute);
    putString(header, formatSourceError(*image.error));
  }
  for (const auto& group : residuals) putU32(header, uint32_t(group[0].size()));
  putU32(header, uint32_t(streams.size()));
  std::string payload;
  for (const std::string& raw : streams) {
    auto frame = compress(raw, options.zstd_level);
    if (!frame) return frame.error();
    putU64(header, frame->size());
    payload += *frame;
  }
  return payload;
}

// ---- Decoding one level. Every step returns the problem it found, empty when none; decodeLevel prefixes it
// with the file name and the level. ----

// One level's fixed header fields.
struct LevelFields {
  uint32_t width = 0, height = 0, chart_count = 0;
  uint8_t predictor = 0;
  uint32_t seam_radius = 0;
  PositionQuantization q;
};

// The level's fixed header fields, each checked: bits, seam radius, dimensions, chart count, predictor, reserved
// bytes, quantization grid.
std::string readLevelFields(Reader& header, LevelFields& f) {
  f.width = header.u32();
  f.height = header.u32();
  f.chart_count = header.u32();
  const int bits = header.u8();
  f.predictor = header.u8();
  const uint32_t zero = uint32_t(header.unsignedLE(2));
  f.q.bits = bits;
  for (float& o : f.q.origin) o = header.f32();
  f.q.step = header.f32();
  f.seam_radius = header.u32();
  if (!header.ok) return "truncated header";
  if (bits < 1 || bits > kMaxQuantizationBits) return "unsupported bits " + std::to_string(bits);
  if (f.seam_radius > (uint32_t(1) << bits))
    return "seam radius " + std::to_string(f.seam_radius) + " exceeds the code range";
  if (f.width < 1 || f.height < 1) return "empty grid";
  if (f.width > uint32_t(kMaxMcgimDimension) || f.height > uint32_t(kMaxMcgimDimension) ||
      uint64_t(f.width) * f.height > uint64_t(kMaxMcgimSamples))
    return "absurd dimensions " + std::to_string(f.width) + "x" + std::to_string(f.height);
  if (f.chart_count > uint32_t(std::numeric_limits<int>::max())) return "absurd chart count";
  if (f.predictor > uint8_t(McgimPredictor::Hierarchical)) return "unknown predictor " + std::to_string(f.predictor);
  if (zero != 0) return "reserved header bytes are not zero";
  const PositionQuantization& q = f.q;
  if (!(std::isfinite(q.origin[0]) && std::isfinite(q.origin[1]) && std::isfinite(q.origin[2]) &&
        std::isfinite(q.step) && q.step > 0))
    return "invalid quantization grid";
  return {};
}

// The level's source and attributes into `image`; the reserved key's value, parsed, into image.error.
std::string readLevelAttributes(Reader& header, GeometryImage& image) {
  image.source = header.string();
  const uint32_t attribute_count = header.u32();
  for (uint32_t k = 0; k < attribute_count && header.ok; ++k) {
    std::string key = header.string();
    std::string value = header.string();
    if (header.ok && (key.empty() || image.attributes.count(key) || (key == kErrorAttribute && image.error)))
      return "empty or repeated attribute key";
    if (header.ok && key == kErrorAttribute) {
      image.error = parseSourceError(value);
      if (!image.error) return "malformed level error '" + value + "'";
      continue;
    }
    image.attributes[std::move(key)] = std::move(value);
  }
  return {};
}

// One level's streams: the chart map's byte planes, then each residual group's.
struct LevelStreams {
  std::array<uint64_t, kResidualGroups> group_sizes{};  // residuals per group
  int chart_planes = 0, planes = 0;                     // byte planes of the chart map, of a residual group
  std::vector<std::string_view> frames;                 // one zstd frame per stream
};

// The level's residual group sizes and stream table, its stream count checked; the frames cut from `payload`
// at payload_pos on (payload_pos advanced past them).
std::string readStreams(Reader& header, const LevelFields& f, std::string_view payload, size_t& payload_pos,
                        LevelStreams& s) {
  for (uint64_t& n : s.group_sizes) n = header.u32();
  const uint32_t stream_count = header.u32();
  s.chart_planes = planeCount(uint64_t(f.chart_count));
  s.planes = residualPlanes(f.q.bits);
  if (!header.ok) return "truncated header";
  if (stream_count != uint32_t(s.chart_planes + kResidualGroups * s.planes))
    return std::to_string(stream_count) + " streams, not " +
           std::to_string(s.chart_planes + kResidualGroups * s.planes);
  for (uint32_t k = 0; k < stream_count; ++k) {
    const uint64_t size = header.u64();
    if (!header.ok) return "truncated header";
    if (size > payload.size() - payload_pos) return "stream " + std::to_string(k) + " runs past the end of the file";
    s.frames.push_back(payload.substr(payload_pos, size_t(size)));
    payload_pos += size_t(size);
  }
  return {};
}

// A buffer of n (at least 1) uninitialized bytes: every byte is written by the decompressor before it is read.
std::unique_ptr<uint8_t[]> uninitializedBytes(size_t n) {
  return std::unique_ptr<uint8_t[]>(new uint8_t[std::max<size_t>(n, 1)]);
}

// The chart map from its byte planes into image.chart (stored id 0: undefined, id + 1 otherwise), each id
// below the chart count; the number of defined samples into `defined`.
std::string decodeChartMap(const LevelStreams& s, uint32_t chart_count, const Decompressor& decompress,
                           GeometryImage& image, uint64_t& defined) {
  std::unique_ptr<uint8_t[]> raw = uninitializedBytes(image.size());
  if (s.chart_planes == 1) {
    if (!decompress(s.frames[0], image.size(), raw.get())) return "corrupt chart map";
    for (size_t i = 0; i < image.size(); ++i) {
      if (raw[i] == 0) continue;
      if (uint32_t(raw[i]) > chart_count) return "chart id " + std::to_string(raw[i] - 1) + " >= chart count";
      image.chart[i] = uint32_t(raw[i]) - 1;
      ++defined;
    }
    return {};
  }
  std::vector<uint32_t> chart_values(image.size(), 0);
  for (int k = 0; k < s.chart_planes; ++k) {
    if (!decompress(s.frames[size_t(k)], image.size(), raw.get())) return "corrupt chart map";
    for (size_t i = 0; i < image.size(); ++i) chart_values[i] |= uint32_t(raw[i]) << (8 * k);
  }
  for (size_t i = 0; i < image.size(); ++i) {
    if (chart_values[i] == 0) continue;
    if (chart_values[i] - 1 >= chart_count)
      return "chart id " + std::to_string(chart_values[i] - 1) + " >= chart count";
    image.chart[i] = chart_values[i] - 1;
    ++defined;
  }
  return {};
}

using Residuals = std::array<std::unique_ptr<int32_t[]>, kResidualGroups>;

// residuals[g]: group g's residuals, sample by sample (x, y, z), from its byte planes (byte k of every X
// residual, then of every Y, then of every Z).
std::string decodeResiduals(const LevelStreams& s, const Decompressor& decompress, Residuals& residuals) {
  for (size_t g = 0; g < size_t(kResidualGroups); ++g) {
    const size_t n = size_t(s.group_sizes[g]);
    std::array<std::unique_ptr<uint8_t[]>, 4> plane;
    for (int k = 0; k < s.planes; ++k) {
      plane[size_t(k)] = uninitializedBytes(3 * n);
      if (!decompress(s.frames[size_t(s.chart_planes) + g * size_t(s.planes) + size_t(k)], 3 * n,
                      plane[size_t(k)].get()))
        return "corrupt position stream";
    }
    residuals[g].reset(new int32_t[std::max<size_t>(3 * n, 1)]);
    int32_t* out = residuals[g].get();
    if (s.planes == 2) {  // bits 8 to 15
      const uint8_t *lo = plane[0].get(), *hi = plane[1].get();
      for (size_t k = 0; k < 3; ++k)
        for (size_t t = 0; t < n; ++t)
          out[3 * t + k] = unzigzag(uint32_t(lo[k * n + t]) | uint32_t(hi[k * n + t]) << 8);
    } else {
      for (size_t k = 0; k < 3; ++k)
        for (size_t t = 0; t < n; ++t) {
          uint32_t u = 0;
          for (int b = 0; b < s.planes; ++b) u |= uint32_t(plane[size_t(b)][k * n + t]) << (8 * b);
          out[3 * t + k] = unzigzag(u);
        }
    }
  }
  return {};
}

// The defined samples' codes, each its prediction plus its group's next residual (in range), in decoding
// order; dequantized into image.position.
std::string decodePositions(const LevelFields& f, const LevelStreams& s, const Residuals& residuals,
                            GeometryImage& image) {
  const PositionQuantization& q = f.q;
  // Codes are read only where the chart map is defined, after they are written: no initialization.
  std::unique_ptr<Code3[]> codes(new Code3[std::max<size_t>(image.size(), 1)]);
  PredictionGrid grid{image.width, image.height, image.chart, codes.get(), int32_t((uint64_t(1) << q.bits) - 1), {}};
  grid.last.fill(int32_t(1) << (q.bits - 1));
  // The largest code of each axis stays finite, hence every code does (dequantization is monotone).
  for (size_t k = 0; k < 3; ++k)
    if (!std::isfinite(dequantizeCoordinate(uint32_t(grid.max_code), q.origin[k], q.step)))
      return "quantization grid overflows";
  std::array<size_t, kResidualGroups> next{};
  bool valid = true;
  forEachPrediction(grid, McgimPredictor(f.predictor), int32_t(f.seam_radius), [&](size_t i, const Prediction& p) {
    const size_t g = size_t(p.group);
    if (next[g] >= s.group_sizes[g]) {
      valid = false;
      grid.setCode(i, p.code);
      return p.code;
    }
    const int32_t* r = &residuals[g][3 * next[g]];
    Code3 c;
    for (size_t k = 0; k < 3; ++k) {
      const int64_t code = int64_t(p.code[k]) + r[k];
      valid = valid && code >= 0 && code <= grid.max_code;
      c[k] = int32_t(std::clamp<int64_t>(code, 0, grid.max_code));
    }
    grid.setCode(i, c);
    ++next[g];
    return c;
  });
  if (!valid) return "corrupt position stream (a code out of range)";
  for (size_t i = 0; i < image.size(); ++i) {
    if (!image.defined(i)) continue;
    const Code3 c = grid.code(i);
    for (size_t k = 0; k < 3; ++k) image.position[i][k] = dequantizeCoordinate(uint32_t(c[k]), q.origin[k], q.step);
  }
  return {};
}

// One level from its header fields (checked) and its streams, read from `payload` at `payload_pos` on.
Result<GeometryImage> decodeLevel(Reader& header, std::string_view payload, size_t& payload_pos,
                                  const std::string& name, int level, const Decompressor& decompress) {
  auto bad = [&](const std::string& problem) {
    return makeError(ErrorCode::BadInput, name + ": level " + std::to_string(level) + ": " + problem);
  };
  LevelFields f;
  if (std::string problem = readLevelFields(header, f); !problem.empty()) return bad(problem);
  GeometryImage image = makeGeometryImage(int(f.width), int(f.height));
  image.chart_count = f.chart_count;
  if (std::string problem = readLevelAttributes(header, image); !problem.empty()) return bad(problem);
  LevelStreams s;
  if (std::string problem = readStreams(header, f, payload, payload_pos, s); !problem.empty()) return bad(problem);
  uint64_t defined = 0;
  if (std::string problem = decodeChartMap(s, f.chart_count, decompress, image, defined); !problem.empty())
    return bad(problem);
  uint64_t grouped = 0;
  for (uint64_t n : s.group_sizes) grouped += n;
  if (grouped != defined) return bad("residual counts do not match the chart map");
  Residuals residuals;
  if (std::string problem = decodeResiduals(s, decompress, residuals); !problem.empty()) return bad(problem);
  if (std::string problem = decodePositions(f, s, residuals, image); !problem.empty()) return bad(problem);
  image.quantization = f.q;
  return image;
}

}  // namespace

PositionQuantization quantizationFor(const GeometryImage& image, int bits) {
  PositionQuantization q;
  q.bits = bits;
  Float3 lo{}, hi{};
  bool any = false;
  for (size_t i = 0; i < image.size(); ++i) {
    if (!image.defined(i)) continue;
    for (int k = 0; k < 3; ++k) {
      const float c = image.position[i][size_t(k)];
      lo[size_t(k)] = any ? std::min(lo[size_t(k)], c) : c;
      hi[size_t(k)] = any ? std::max(hi[size_t(k)], c) : c;
    }
    any = true;
  }
  q.origin = lo;
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, double(hi[size_t(k)]) - double(lo[size_t(k)]));
  const double max_code = double((uint64_t(1) << bits) - 1);
  q.step = extent > 0 ? std::nextafter(float(extent / max_code), std::numeric_limits<float>::infinity()) : 1.0f;
  return q;
}

uint32_t quantizeCoordinate(float value, float origin, float step, int bits) {
  const double code = std::nearbyint((double(value) - double(origin)) / double(step));
  return uint32_t(std::clamp(code, 0.0, double((uint64_t(1) << bits) - 1)));
}

float dequantizeCoordinate(uint32_t code, float origin, float step) {
  const float offset = float(code) * step;
  return origin + offset;
}

GeometryImage quantizePositions(const GeometryImage& image, const PositionQuantization& q) {
  GeometryImage out = image;
  for (size_t i = 0; i < out.size(); ++i)
    if (out.defined(i))
      for (int k = 0; k < 3; ++k)
        out.position[i][size_t(k)] =
            dequantizeCoordinate(quantizeCoordinate(image.position[i][size_t(k)], q.origin[size_t(k)], q.step, q.bits),
                                 q.origin[size_t(k)], q.step);
  out.quantization = q;
  return out;
}

bool hasMczMagic(std::string_view bytes) {
  return bytes.size() >= sizeof(kMagic) && std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) == 0;
}

Result<std::string> encodeMcz(const std::vector<GeometryImage>& levels, const EncodeOptions& options) {
  if (levels.empty() || levels.size() > kMaxMczLevels)
    return makeError(ErrorCode::BadUsage, "a .mcz file holds 1 to " + std::to_string(kMaxMczLevels) + " levels");
  if (options.bits < 1 || options.bits > kMaxQuantizationBits)
    return makeError(ErrorCode::BadUsage, "bits must be 1 to " + std::to_string(kMaxQuantizationBits));
  if (options.zstd_level < 1 || options.zstd_level > ZSTD_maxCLevel())
    return makeError(ErrorCode::BadUsage, "zstd level must be 1 to " + std::to_string(ZSTD_maxCLevel()));
  std::string header, payload;
  putU32(header, uint32_t(levels.size()));
  for (size_t l = 0; l < levels.size(); ++l) {
    if (std::string problem = checkImage(levels[l]); !problem.empty())
      return makeError(ErrorCode::BadInput, "level " + std::to_string(l) + ": " + problem);
    // With seam prediction, the seam radius that codes this level smallest, of three in proportion to the
    // code range and none.
    std::string best_header, best_payload;
    std::vector<int32_t> radii{0};
    if (options.seam_prediction)
      for (int shift : {9, 8, 7}) radii.push_back(int32_t(1) << std::max(0, options.bits - shift));
    for (int32_t radius : radii) {
      std::string level_header;
      auto level = encodeLevel(levels[l], options, radius, level_header);
      if (!level) return level.error();
      if (best_payload.empty() || level->size() + level_header.size() < best_payload.size() + best_header.size()) {
        best_header = std::move(level_header);
        best_payload = std::move(*level);
      }
    }
    header += best_header;
    payload += best_payload;
  }
  if (header.size() > kMaxMczHeader) return makeError(ErrorCode::BadInput, "header too large (attributes?)");
  std::string out(kMagic, sizeof(kMagic));
  putU32(out, uint32_t(kMczFormatVersion));
  putU32(out, uint32_t(header.size()));
  out += header;
  out += payload;
  putU32(out, uint32_t(crc32_z(0L, reinterpret_cast<const Bytef*>(out.data()), out.size())));
  return out;
}

Result<std::vector<GeometryImage>> decodeMcz(std::string_view bytes, const std::string& name) {
  auto bad = [&](const std::string& problem) { return makeError(ErrorCode::BadInput, name + ": " + problem); };
  if (!hasMczMagic(bytes)) return bad("not a .mcz file");
  if (bytes.size() > kMaxMczFile) return bad("file too large");
  Reader r{bytes, sizeof(kMagic)};
  const uint32_t version = r.u32(), header_size = r.u32();
  if (!r.ok) return bad("truncated header");
  if (version != uint32_t(kMczFormatVersion)) return bad("unsupported .mcz version " + std::to_string(version));
  if (header_size > kMaxMczHeader) return bad("header size " + std::to_string(header_size) + " exceeds the limit");
  if (uint64_t(header_size) + 4 > bytes.size() - r.pos) return bad("truncated file (header size past the end)");
  const size_t body = bytes.size() - 4;
  Reader trailer{bytes, body};
  const uint32_t stored = trailer.u32();
  if (stored != uint32_t(crc32_z(0L, reinterpret_cast<const Bytef*>(bytes.data()), body)))
    return bad("checksum mismatch (truncated or corrupt file)");

  Reader header{bytes.substr(r.pos, header_size)};
  const std::string_view payload = bytes.substr(r.pos + header_size, body - r.pos - header_size);
  const uint32_t count = header.u32();
  if (!header.ok || count < 1 || count > kMaxMczLevels)
    return bad("level count must be 1 to " + std::to_string(kMaxMczLevels));
  std::vector<GeometryImage> levels;
  size_t payload_pos = 0;
  const Decompressor decompress;
  for (uint32_t l = 0; l < count; ++l) {
    auto level = decodeLevel(header, payload, payload_pos, name, int(l), decompress);
    if (!level) return level.error();
    levels.push_back(std::move(*level));
  }
  if (header.pos != header.bytes.size()) return bad("header has trailing bytes");
  if (payload_pos != payload.size()) return bad("trailing bytes after the last stream");
  return levels;
}

Result<std::vector<GeometryImage>> readMcz(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return makeError(ErrorCode::BadInput, path + ": cannot open: " + std::strerror(errno));
  const std::streamoff size = in.tellg();
  if (size < 0) return makeError(ErrorCode::BadInput, path + ": cannot read");
  if (uint64_t(size) > kMaxMczFile) return makeError(ErrorCode::BadInput, path + ": file too large");
  std::string bytes(size_t(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) return makeError(ErrorCode::BadInput, path + ": cannot read");
  try {
    return decodeMcz(bytes, path);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::BadInput, path + ": out of memory while reading");
  }
}

Result<std::map<std::string, std::string>> readMczAttributes(const std::string& path) {
  auto bad = [&](const std::string& problem) { return makeError(ErrorCode::BadInput, path + ": " + problem); };
  std::ifstream in(path, std::ios::binary);
  if (!in) return bad(std::string("cannot open: ") + std::strerror(errno));
  std::string start(sizeof(kMagic) + 8, '\0');
  in.read(start.data(), std::streamsize(start.size()));
  start.resize(size_t(in.gcount()));
  if (!hasMczMagic(start)) return bad("not a .mcz file");
  Reader r{start, sizeof(kMagic)};
  const uint32_t version = r.u32(), header_size = r.u32();
  if (!r.ok) return bad("truncated header");
  if (version != uint32_t(kMczFormatVersion)) return bad("unsupported .mcz version " + std::to_string(version));
  if (header_size > kMaxMczHeader) return bad("header size " + std::to_string(header_size) + " exceeds the limit");
  std::string bytes(header_size, '\0');
  in.read(bytes.data(), std::streamsize(header_size));
  if (size_t(in.gcount()) != bytes.size()) return bad("truncated header");
  Reader header{bytes};
  const uint32_t count = header.u32();
  if (!header.ok || count < 1 || count > kMaxMczLevels)
    return bad("level count must be 1 to " + std::to_string(kMaxMczLevels));
  LevelFields f;
  GeometryImage image;
  std::string problem = readLevelFields(header, f);
  if (problem.empty()) problem = readLevelAttributes(header, image);
  if (problem.empty() && !header.ok) problem = "truncated header";
  if (!problem.empty()) return bad("level 0: " + problem);
  return std::move(image.attributes);
}

Status writeMcz(const std::vector<GeometryImage>& levels, const std::string& path, const EncodeOptions& options) {
  auto bytes = encodeMcz(levels, options);
  if (!bytes) return makeError(bytes.error().code, path + ": " + bytes.error().message);
  return writeFileAtomically(path, *bytes);
}

}  // namespace mcgim
