// PLY reader: ascii and binary of either byte order, any element/property layout. Vertices need scalar
// x, y, z; faces come from a `face` element (list `vertex_indices` or `vertex_index`, fan-triangulated)
// and/or a `tristrips` element (list `vertex_indices`, -1 restarts a strip). Optional per-vertex texture
// coordinates (s/t, u/v, texture_u/texture_v), or else per-face `texcoord` lists (u v per corner), become
// per-corner UVs. Declared counts are checked against the bytes left before anything is allocated for them.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>

#include "mesh.h"

namespace mcgim::detail {
namespace {

enum class PlyType : uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool parseType(std::string_view s, PlyType& t) {
  static constexpr std::pair<std::string_view, PlyType> kNames[] = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (auto [name, type] : kNames)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

size_t typeSize(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  int find(std::string_view n) const {
    for (size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == n) return int(i);
    return -1;
  }
};

enum class PlyFormat { Ascii, Little, Big };

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

// Reads scalars from the body in the file's format; false on truncation or malformed text.
class BodyReader {
 public:
  BodyReader(const char* begin, const char* end, PlyFormat format) : p_(begin), end_(end), format_(format) {}
  size_t remaining() const { return size_t(end_ - p_); }

  bool read(PlyType t, double& out) {
    if (format_ == PlyFormat::Ascii) {
      if (!readText(out)) return false;
      // Round to the declared type, so ascii and binary files of the same data load identically.
      if (t == PlyType::Float32) out = double(float(out));
      return true;
    }
    const size_t n = typeSize(t);
    if (remaining() < n) return false;
    unsigned char b[8];
    std::memcpy(b, p_, n);
    p_ += n;
    const bool swap = (format_ == PlyFormat::Little) != (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case PlyType::Int8:
        out = double(int8_t(b[0]));
        break;
      case PlyType::UInt8:
        out = double(b[0]);
        break;
      case PlyType::Int16:
        out = double(load<int16_t>(b));
        break;
      case PlyType::UInt16:
        out = double(load<uint16_t>(b));
        break;
      case PlyType::Int32:
        out = double(load<int32_t>(b));
        break;
      case PlyType::UInt32:
        out = double(load<uint32_t>(b));
        break;
      case PlyType::Float32:
        out = double(load<float>(b));
        break;
      case PlyType::Float64:
        out = load<double>(b);
        break;
    }
    return true;
  }

 private:
  template <class T>
  static T load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  bool readText(double& out) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) ++p_;
    if (p_ == end_) return false;
    const char* start = p_;
    if (*p_ == '+') ++start;
    auto [next, ec] = std::from_chars(start, end_, out);
    if (ec != std::errc() || next == start) {
      // from_chars does not take "inf"/"nan" spelled with a sign or mixed case everywhere: treat them as
      // non-finite so the caller reports the coordinate rather than a syntax error.
      std::string_view word(
          p_,
          size_t(std::find_if(p_, end_, [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }) - p_));
      std::string lower(word);
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos) {
        out = std::numeric_limits<double>::quiet_NaN();
        p_ += word.size();
        return true;
      }
      return false;
    }
    p_ = next;
    return true;
  }

  const char* p_;
  const char* end_;
  PlyFormat format_;
};

bool isIndex(double v) { return v == std::floor(v); }

std::string formatIndex(double v) {
  if (std::isfinite(v) && isIndex(v) && std::abs(v) < 9e15) return std::to_string(int64_t(v));
  return std::to_string(v);
}

}  // namespace

Result<Mesh> readPly(const std::string& path, LoadReport& report) {
  auto file = readFile(path);
  if (!file) return file.error();
  const std::vector<char>& data = file.value();
  auto bad = [&](const std::string& what) { return makeError(ErrorCode::BadInput, path + ": " + what); };

  // Header.
  std::string_view text(data.data(), data.size());
  if (text.substr(0, 3) != "ply" || (text.size() > 3 && text[3] != '\n' && text[3] != '\r'))
    return bad("not a PLY file (no 'ply' magic)");
  size_t pos = 0;
  PlyFormat format = PlyFormat::Ascii;
  bool have_format = false, have_end = false;
  std::vector<PlyElement> elements;
  size_t line_no = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) return bad("header has no end_header");
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    auto w = splitWords(line);
    if (w.empty()) continue;
    if (line_no == 1) continue;  // "ply"
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      have_end = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() < 2) return bad("malformed format line");
      if (w[1] == "ascii")
        format = PlyFormat::Ascii;
      else if (w[1] == "binary_little_endian")
        format = PlyFormat::Little;
      else if (w[1] == "binary_big_endian")
        format = PlyFormat::Big;
      else
        return bad("unknown format '" + std::string(w[1]) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) return bad("malformed element line " + std::to_string(line_no));
      PlyElement e;
      e.name = std::string(w[1]);
      auto [next, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || next != w[2].data() + w[2].size())
        return bad("element '" + e.name + "' has an invalid count '" + std::string(w[2]) + "'");
      elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (elements.empty()) return bad("property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.list = true;
        if (!parseType(w[2], p.count_type) || !parseType(w[3], p.type))
          return bad("unknown property type on line " + std::to_string(line_no));
        if (p.count_type == PlyType::Float32 || p.count_type == PlyType::Float64)
          return bad("list count type must be an integer on line " + std::to_string(line_no));
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!parseType(w[1], p.type)) return bad("unknown property type '" + std::string(w[1]) + "'");
        p.name = std::string(w[2]);
      } else {
        return bad("malformed property line " + std::to_string(line_no));
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      return bad("unknown header keyword '" + std::string(w[0]) + "'");
    }
  }
  if (!have_end) return bad("header has no end_header");
  if (!have_format) return bad("header has no format line");

  BodyReader body(data.data() + pos, data.data() + data.size(), format);
  Mesh mesh;
  bool have_vertices = false;
  uint64_t vertex_count = 0;
  std::vector<Vec2> vertex_uvs;
  bool have_uvs = false;
  std::vector<uint32_t> poly;   // current index list, reused
  std::vector<double> poly_uv;  // current per-face texcoord list (u0 v0 u1 v1 ...), reused
  std::vector<Vec2> face_uvs;   // per-corner UVs from per-face texcoord lists, parallel to faces
  bool all_face_uvs = true;     // every face so far had a texcoord list matching its vertices
  for (const PlyElement& e : elements) {
    // Smallest encoding of one record: binary sizes, or two characters per ascii token.
    size_t min_record = 0;
    for (const PlyProperty& p : e.properties)
      min_record += format == PlyFormat::Ascii ? 2 : (p.list ? typeSize(p.count_type) : typeSize(p.type));
    if (min_record > 0 && e.count > body.remaining() / min_record)
      return bad("element '" + e.name + "' declares " + std::to_string(e.count) + " records but only " +
                 std::to_string(body.remaining()) + " bytes follow");
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    const bool is_strip = e.name == "tristrips";
    int ix = -1, iy = -1, iz = -1, iu = -1, iv = -1, il = -1, it = -1;
    if (is_vertex) {
      if (have_vertices) return bad("more than one vertex element");
      have_vertices = true;
      ix = e.find("x"), iy = e.find("y"), iz = e.find("z");
      if (ix < 0 || iy < 0 || iz < 0) return bad("vertex element lacks x, y or z");
      for (int i : {ix, iy, iz})
        if (e.properties[i].list) return bad("vertex coordinate is a list property");
      if (e.count > 0xFFFFFFFEull) return bad("too many vertices (" + std::to_string(e.count) + ")");
      vertex_count = e.count;
      for (auto [u, v] : {std::pair{"s", "t"}, std::pair{"u", "v"}, std::pair{"texture_u", "texture_v"}}) {
        iu = e.find(u), iv = e.find(v);
        if (iu >= 0 && iv >= 0 && !e.properties[iu].list && !e.properties[iv].list) break;
        iu = iv = -1;
      }
      have_uvs = iu >= 0;
      mesh.positions.reserve(e.count);
      if (have_uvs) vertex_uvs.reserve(e.count);
    } else if (is_face || is_strip) {
      il = e.find("vertex_indices");
      if (il < 0 && is_face) il = e.find("vertex_index");
      if (il < 0 || !e.properties[il].list) return bad("element '" + e.name + "' lacks a vertex_indices list");
      if (!have_vertices && e.count > 0) return bad("element '" + e.name + "' precedes the vertex element");
      if (is_face) it = e.find("texcoord");
      if (it >= 0 && !e.properties[it].list) it = -1;
      if (it < 0 || is_strip) all_face_uvs = false;
    }
    if (e.properties.empty()) continue;  // records without data: nothing to read, however many are declared
    for (uint64_t r = 0; r < e.count; ++r) {
      Vec3 position;
      Vec2 uv;
      for (size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        const int ipi = int(pi);
        if (!p.list) {
          double value;
          if (!body.read(p.type, value))
            return bad("truncated or malformed " + e.name + " data (record " + std::to_string(r) + ")");
          if (ipi == ix)
            position.x = value;
          else if (ipi == iy)
            position.y = value;
          else if (ipi == iz)
            position.z = value;
          else if (ipi == iu)
            uv.x = value;
          else if (ipi == iv)
            uv.y = value;
          continue;
        }
        double count_value;
        if (!body.read(p.count_type, count_value) || count_value < 0 || !isIndex(count_value))
          return bad("truncated or malformed " + e.name + " list (record " + std::to_string(r) + ")");
        const size_t item = format == PlyFormat::Ascii ? 2 : typeSize(p.type);
        // Compared as doubles first: an ascii count may exceed every integer type.
        if (count_value > double(body.remaining() / item))
          return bad(e.name + " " + std::to_string(r) + " declares " + formatIndex(count_value) +
                     " list entries beyond the end of the file");
        const uint64_t count = uint64_t(count_value);
        const bool keep = ipi == il;
        if (keep) poly.clear();
        if (ipi == it) poly_uv.clear();
        for (uint64_t k = 0; k < count; ++k) {
          double value;
          if (!body.read(p.type, value)) return bad("truncated " + e.name + " data (record " + std::to_string(r) + ")");
          if (ipi == it) poly_uv.push_back(value);
          if (!keep) continue;
          if (is_strip && value == -1) {
            poly.push_back(0xFFFFFFFFu);
            continue;
          }
          if (!std::isfinite(value) || !isIndex(value) || value < 0 || value >= double(vertex_count) || !have_vertices)
            return bad(e.name + " " + std::to_string(r) + ": vertex index " + formatIndex(value) +
                       " out of range [0, " + std::to_string(vertex_count) + ")");
          poly.push_back(uint32_t(value));
        }
      }
      if (is_face) {
        if (poly.size() < 3)
          return bad("face " + std::to_string(r) + " has " + std::to_string(poly.size()) + " vertices");
        if (poly.size() > 3) ++report.polygons_triangulated;
        if (poly_uv.size() != 2 * poly.size()) all_face_uvs = false;
        for (size_t k = 1; k + 1 < poly.size(); ++k) {
          mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
          if (all_face_uvs)
            for (size_t c : {size_t(0), k, k + 1}) face_uvs.push_back({poly_uv[2 * c], poly_uv[2 * c + 1]});
        }
      } else if (is_strip) {
        // Strip triangles alternate winding; triangles with a repeated vertex are the strip's turns, not
        // faces of the surface.
        size_t run = 0;
        for (size_t k = 0; k < poly.size(); ++k) {
          if (poly[k] == 0xFFFFFFFFu) {
            run = 0;
            continue;
          }
          if (++run < 3) continue;
          uint32_t a = poly[k - 2], b = poly[k - 1], c = poly[k];
          if (run % 2 == 0) std::swap(a, b);
          if (a != b && b != c && a != c) mesh.faces.push_back({a, b, c});
        }
      }
      if (is_vertex) {
        if (!isFinite(position)) return bad("vertex " + std::to_string(r) + " has a non-finite coordinate");
        mesh.positions.push_back(position);
        if (have_uvs) vertex_uvs.push_back(uv);
      }
    }
  }
  if (!have_vertices) return bad("no vertex element");
  if (have_uvs) {
    mesh.corner_uvs.reserve(mesh.faces.size() * 3);
    for (const Face& f : mesh.faces)
      for (uint32_t v : f) mesh.corner_uvs.push_back(vertex_uvs[v]);
  } else if (all_face_uvs && face_uvs.size() == mesh.faces.size() * 3) {
    mesh.corner_uvs = std::move(face_uvs);
  }
  report.input_vertices = mesh.positions.size();
  report.input_faces = mesh.faces.size();
  mesh.source = path;
  return mesh;
}

}  // namespace mcgim::detail
