#include "frozen_stages.h"

#include <zstd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <type_traits>

namespace mcgim {
namespace {

constexpr char kMagic[8] = {'M', 'C', 'G', 'I', 'M', 'F', 'R', 'Z'};
constexpr uint32_t kVersion = 1;

class Writer {
 public:
  template <class T>
  void put(T x) {
    static_assert(std::is_arithmetic_v<T>);
    const char* p = reinterpret_cast<const char*>(&x);
    bytes.append(p, sizeof(T));
  }
  template <class T>
  void putVector(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    for (const T& x : v) put(x);
  }
  std::string bytes;
};

class Reader {
 public:
  explicit Reader(std::string_view b) : bytes_(b) {}
  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T>);
    T x{};
    if (at_ + sizeof(T) > bytes_.size()) {
      failed = true;
      return x;
    }
    std::memcpy(&x, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return x;
  }
  template <class T>
  std::vector<T> getVector() {
    const uint64_t n = get<uint64_t>();
    if (failed || n > (bytes_.size() - at_) / sizeof(T)) {
      failed = true;
      return {};
    }
    std::vector<T> v(n);
    for (T& x : v) x = get<T>();
    return v;
  }
  bool atEnd() const { return at_ == bytes_.size(); }
  bool failed = false;

 private:
  std::string_view bytes_;
  size_t at_ = 0;
};

void putParam(Writer& w, const ChartParam& p) {
  w.putVector(p.vertices);
  w.put<uint64_t>(p.faces.size());
  for (const Face& f : p.faces)
    for (uint32_t v : f) w.put(v);
  w.put<uint64_t>(p.uv.size());
  for (const Vec2& q : p.uv) w.put(q.x), w.put(q.y);
  for (double x : {p.l2_stretch, p.linf_stretch, p.uv_area, p.surface_area, p.start_l2_stretch}) w.put(x);
  for (bool b : {p.repaired, p.started_from_lscm, p.capped, p.fell_back}) w.put<uint8_t>(b);
  w.put<int32_t>(p.iterations);
}

ChartParam getParam(Reader& r) {
  ChartParam p;
  p.vertices = r.getVector<uint32_t>();
  p.faces.resize(std::min<uint64_t>(r.get<uint64_t>(), 1u << 28));
  for (Face& f : p.faces)
    for (uint32_t& v : f) v = r.get<uint32_t>();
  p.uv.resize(std::min<uint64_t>(r.get<uint64_t>(), 1u << 28));
  for (Vec2& q : p.uv) q.x = r.get<double>(), q.y = r.get<double>();
  for (double* x : {&p.l2_stretch, &p.linf_stretch, &p.uv_area, &p.surface_area, &p.start_l2_stretch})
    *x = r.get<double>();
  for (bool* b : {&p.repaired, &p.started_from_lscm, &p.capped, &p.fell_back}) *b = r.get<uint8_t>() != 0;
  p.iterations = r.get<int32_t>();
  return p;
}

void putLayout(Writer& w, const Layout& l) {
  for (int x : {l.width, l.height, l.orientations, l.gutter, l.scale_attempts, l.scale_index, l.grow_steps})
    w.put<int32_t>(x);
  for (double x : {l.scale, l.packing_efficiency, l.start_scale, l.walk_packing_efficiency, l.stretch_efficiency})
    w.put(x);
  for (size_t x : {l.defined_samples, l.walk_defined_samples, l.grown_charts}) w.put<uint64_t>(x);
  w.put<uint64_t>(l.placements.size());
  for (const ChartPlacement& p : l.placements) {
    for (int x : {p.orientation, p.x, p.y}) w.put<int32_t>(x);
    w.put(p.scale);
  }
}

Layout getLayout(Reader& r) {
  Layout l;
  for (int* x : {&l.width, &l.height, &l.orientations, &l.gutter, &l.scale_attempts, &l.scale_index, &l.grow_steps})
    *x = r.get<int32_t>();
  for (double* x : {&l.scale, &l.packing_efficiency, &l.start_scale, &l.walk_packing_efficiency, &l.stretch_efficiency})
    *x = r.get<double>();
  for (size_t* x : {&l.defined_samples, &l.walk_defined_samples, &l.grown_charts}) *x = r.get<uint64_t>();
  l.placements.resize(std::min<uint64_t>(r.get<uint64_t>(), 1u << 24));
  for (ChartPlacement& p : l.placements) {
    for (int* x : {&p.orientation, &p.x, &p.y}) *x = r.get<int32_t>();
    p.scale = r.get<double>();
  }
  return l;
}

}  // namespace

Status writeFrozenStages(const std::string& path, const Mesh& mesh, const FrozenStages& s) {
  Writer w;
  w.put<uint32_t>(kVersion);
  w.put<uint64_t>(mesh.positions.size());
  w.put<uint64_t>(mesh.faces.size());
  w.putVector(s.charts.face_chart);
  w.put<uint64_t>(s.charts.charts.size());
  for (const Chart& c : s.charts.charts) w.put(c.seed_face);
  w.put<uint64_t>(s.atlas.charts.size());
  for (const ChartParam& p : s.atlas.charts) putParam(w, p);
  for (double x : {s.atlas.stretch_efficiency, s.atlas.l2_stretch, s.atlas.linf_stretch}) w.put(x);
  for (size_t x : {s.atlas.flipped_triangles, s.atlas.boundary_overlaps, s.atlas.repairs}) w.put<uint64_t>(x);
  w.put<uint64_t>(s.layouts.size());
  for (const Layout& l : s.layouts) putLayout(w, l);
  std::string out(std::begin(kMagic), std::end(kMagic));
  std::string packed(ZSTD_compressBound(w.bytes.size()), '\0');
  const size_t n = ZSTD_compress(packed.data(), packed.size(), w.bytes.data(), w.bytes.size(), 19);
  if (ZSTD_isError(n)) return makeError(ErrorCode::Internal, path + ": zstd: " + ZSTD_getErrorName(n));
  out.append(packed.data(), n);
  return writeFileAtomically(path, out);
}

Result<FrozenStages> readFrozenStages(const std::string& path, const Mesh& mesh, const Topology& topology) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return makeError(ErrorCode::Io, path + ": cannot read");
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& why) { return makeError(ErrorCode::BadInput, path + ": " + why); };
  if (file.size() < sizeof kMagic || file.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0)
    return bad("not a frozen-stages file");
  const char* z = file.data() + sizeof kMagic;
  const size_t zsize = file.size() - sizeof kMagic;
  const unsigned long long raw_size = ZSTD_getFrameContentSize(z, zsize);
  if (raw_size == ZSTD_CONTENTSIZE_ERROR || raw_size == ZSTD_CONTENTSIZE_UNKNOWN || raw_size > (1ull << 31))
    return bad("damaged");
  std::string raw(raw_size, '\0');
  if (ZSTD_decompress(raw.data(), raw.size(), z, zsize) != raw_size) return bad("damaged");
  Reader r(raw);
  if (r.get<uint32_t>() != kVersion) return bad("another version");
  if (r.get<uint64_t>() != mesh.positions.size() || r.get<uint64_t>() != mesh.faces.size())
    return bad("made from another mesh");
  FrozenStages s;
  const std::vector<uint32_t> face_chart = r.getVector<uint32_t>();
  std::vector<uint32_t> seeds(std::min<uint64_t>(r.get<uint64_t>(), mesh.faces.size()));
  for (uint32_t& f : seeds) f = r.get<uint32_t>();
  s.atlas.charts.resize(std::min<uint64_t>(r.get<uint64_t>(), seeds.size()));
  for (ChartParam& p : s.atlas.charts) p = getParam(r);
  for (double* x : {&s.atlas.stretch_efficiency, &s.atlas.l2_stretch, &s.atlas.linf_stretch}) *x = r.get<double>();
  for (size_t* x : {&s.atlas.flipped_triangles, &s.atlas.boundary_overlaps, &s.atlas.repairs}) *x = r.get<uint64_t>();
  s.layouts.resize(std::min<uint64_t>(r.get<uint64_t>(), 64));
  for (Layout& l : s.layouts) l = getLayout(r);
  if (r.failed || !r.atEnd() || face_chart.size() != mesh.faces.size() || s.atlas.charts.size() != seeds.size())
    return bad("damaged");
  for (const Layout& l : s.layouts)
    if (l.placements.size() != seeds.size()) return bad("damaged: a layout of other charts");
  for (size_t c = 0; c < seeds.size(); ++c)
    if (seeds[c] >= face_chart.size() || face_chart[seeds[c]] != c) return bad("damaged: a seed outside its chart");
  s.charts = regrowCharts(mesh, topology, seeds, face_chart);
  if (s.charts.face_chart != face_chart) return bad("its charts are not disks of this mesh");
  return s;
}

}  // namespace mcgim
