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
  PlyFormat format() const { return format_; }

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

// ---- Header ----
// Every step below returns the problem it found, empty when none; readPly prefixes it with the file name.

struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  size_t body = 0;  // offset of the first byte after the end_header line
};

// A `format` line (words w): the format it names into `format`.
std::string parseFormatLine(const std::vector<std::string_view>& w, PlyFormat& format) {
  if (w.size() < 2) return "malformed format line";
  if (w[1] == "ascii")
    format = PlyFormat::Ascii;
  else if (w[1] == "binary_little_endian")
    format = PlyFormat::Little;
  else if (w[1] == "binary_big_endian")
    format = PlyFormat::Big;
  else
    return "unknown format '" + std::string(w[1]) + "'";
  return {};
}

// An `element` line (words w, line line_no): a new element with its record count, appended to `elements`.
std::string parseElementLine(const std::vector<std::string_view>& w, size_t line_no,
                             std::vector<PlyElement>& elements) {
  if (w.size() != 3) return "malformed element line " + std::to_string(line_no);
  PlyElement e;
  e.name = std::string(w[1]);
  auto [next, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
  if (ec != std::errc() || next != w[2].data() + w[2].size())
    return "element '" + e.name + "' has an invalid count '" + std::string(w[2]) + "'";
  elements.push_back(std::move(e));
  return {};
}

// A `property` line (words w, line line_no): a scalar or list property, appended to the last element.
std::string parsePropertyLine(const std::vector<std::string_view>& w, size_t line_no,
                              std::vector<PlyElement>& elements) {
  if (elements.empty()) return "property before any element";
  PlyProperty p;
  if (w.size() == 5 && w[1] == "list") {
    p.list = true;
    if (!parseType(w[2], p.count_type) || !parseType(w[3], p.type))
      return "unknown property type on line " + std::to_string(line_no);
    if (p.count_type == PlyType::Float32 || p.count_type == PlyType::Float64)
      return "list count type must be an integer on line " + std::to_string(line_no);
    p.name = std::string(w[4]);
  } else if (w.size() == 3) {
    if (!parseType(w[1], p.type)) return "unknown property type '" + std::string(w[1]) + "'";
    p.name = std::string(w[2]);
  } else {
    return "malformed property line " + std::to_string(line_no);
  }
  elements.back().properties.push_back(std::move(p));
  return {};
}

// The header, from the 'ply' magic line to end_header: the format, the elements and their properties in
// declaration order, and where the body starts.
std::string parseHeader(std::string_view text, PlyHeader& header) {
  if (text.substr(0, 3) != "ply" || (text.size() > 3 && text[3] != '\n' && text[3] != '\r'))
    return "not a PLY file (no 'ply' magic)";
  size_t pos = 0;
  bool have_format = false, have_end = false;
  size_t line_no = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) return "header has no end_header";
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
    std::string problem;
    if (w[0] == "format") {
      problem = parseFormatLine(w, header.format);
      have_format = true;
    } else if (w[0] == "element") {
      problem = parseElementLine(w, line_no, header.elements);
    } else if (w[0] == "property") {
      problem = parsePropertyLine(w, line_no, header.elements);
    } else {
      problem = "unknown header keyword '" + std::string(w[0]) + "'";
    }
    if (!problem.empty()) return problem;
  }
  if (!have_end) return "header has no end_header";
  if (!have_format) return "header has no format line";
  header.body = pos;
  return {};
}

// ---- Body ----

// What one element's records are read into: its role and the indices of the properties kept (-1: none).
struct ElementLayout {
  bool is_vertex = false, is_face = false, is_strip = false;
  int ix = -1, iy = -1, iz = -1, iu = -1, iv = -1;  // vertex: coordinates, texture coordinates
  int il = -1, it = -1;                             // face, tristrips: vertex index list; face: texcoord list
};

// The mesh the records build so far, and the buffers of the current record.
struct PlyMeshState {
  Mesh mesh;
  bool have_vertices = false;
  uint64_t vertex_count = 0;
  std::vector<Vec2> vertex_uvs;
  bool have_uvs = false;
  std::vector<uint32_t> poly;   // current index list, reused
  std::vector<double> poly_uv;  // current per-face texcoord list (u0 v0 u1 v1 ...), reused
  std::vector<Vec2> face_uvs;   // per-corner UVs from per-face texcoord lists, parallel to faces
  bool all_face_uvs = true;     // every face so far had a texcoord list matching its vertices
};

// Element e's declared record count against the bytes left, before anything is allocated for it.
std::string checkRecordCount(const PlyElement& e, const BodyReader& body) {
  // Smallest encoding of one record: binary sizes, or two characters per ascii token.
  size_t min_record = 0;
  for (const PlyProperty& p : e.properties)
    min_record += body.format() == PlyFormat::Ascii ? 2 : (p.list ? typeSize(p.count_type) : typeSize(p.type));
  if (min_record > 0 && e.count > body.remaining() / min_record)
    return "element '" + e.name + "' declares " + std::to_string(e.count) + " records but only " +
           std::to_string(body.remaining()) + " bytes follow";
  return {};
}

// The vertex element (the only one): scalar x, y, z and the first scalar texture coordinate pair located,
// the vertex arrays reserved.
std::string layoutVertices(const PlyElement& e, ElementLayout& l, PlyMeshState& s) {
  if (s.have_vertices) return "more than one vertex element";
  s.have_vertices = true;
  l.ix = e.find("x"), l.iy = e.find("y"), l.iz = e.find("z");
  if (l.ix < 0 || l.iy < 0 || l.iz < 0) return "vertex element lacks x, y or z";
  for (int i : {l.ix, l.iy, l.iz})
    if (e.properties[i].list) return "vertex coordinate is a list property";
  if (e.count > 0xFFFFFFFEull) return "too many vertices (" + std::to_string(e.count) + ")";
  s.vertex_count = e.count;
  for (auto [u, v] : {std::pair{"s", "t"}, std::pair{"u", "v"}, std::pair{"texture_u", "texture_v"}}) {
    l.iu = e.find(u), l.iv = e.find(v);
    if (l.iu >= 0 && l.iv >= 0 && !e.properties[l.iu].list && !e.properties[l.iv].list) break;
    l.iu = l.iv = -1;
  }
  s.have_uvs = l.iu >= 0;
  s.mesh.positions.reserve(e.count);
  if (s.have_uvs) s.vertex_uvs.reserve(e.count);
  return {};
}

// A face or tristrips element after the vertex element: its vertex index list and a face's texcoord list
// located; without such a texcoord list no face has per-corner UVs.
std::string layoutFaces(const PlyElement& e, ElementLayout& l, PlyMeshState& s) {
  l.il = e.find("vertex_indices");
  if (l.il < 0 && l.is_face) l.il = e.find("vertex_index");
  if (l.il < 0 || !e.properties[l.il].list) return "element '" + e.name + "' lacks a vertex_indices list";
  if (!s.have_vertices && e.count > 0) return "element '" + e.name + "' precedes the vertex element";
  if (l.is_face) l.it = e.find("texcoord");
  if (l.it >= 0 && !e.properties[l.it].list) l.it = -1;
  if (l.it < 0 || l.is_strip) s.all_face_uvs = false;
  return {};
}

// Element e's role by its name and the layout of its records; other elements are read and ignored.
std::string layoutElement(const PlyElement& e, ElementLayout& l, PlyMeshState& s) {
  l.is_vertex = e.name == "vertex";
  l.is_face = e.name == "face";
  l.is_strip = e.name == "tristrips";
  if (l.is_vertex) return layoutVertices(e, l, s);
  if (l.is_face || l.is_strip) return layoutFaces(e, l, s);
  return {};
}

// List property p (the ipi-th of element e) of record r: its count checked against the bytes left, its
// entries read; the vertex index list into s.poly (each index in range; -1 in a strip: 0xFFFFFFFF, a
// restart), a face's texcoord list into s.poly_uv.
std::string readList(BodyReader& body, const PlyElement& e, const PlyProperty& p, int ipi, const ElementLayout& l,
                     uint64_t r, PlyMeshState& s) {
  double count_value;
  if (!body.read(p.count_type, count_value) || count_value < 0 || !isIndex(count_value))
    return "truncated or malformed " + e.name + " list (record " + std::to_string(r) + ")";
  const size_t item = body.format() == PlyFormat::Ascii ? 2 : typeSize(p.type);
  // Compared as doubles first: an ascii count may exceed every integer type.
  if (count_value > double(body.remaining() / item))
    return e.name + " " + std::to_string(r) + " declares " + formatIndex(count_value) +
           " list entries beyond the end of the file";
  const uint64_t count = uint64_t(count_value);
  const bool keep = ipi == l.il;
  if (keep) s.poly.clear();
  if (ipi == l.it) s.poly_uv.clear();
  for (uint64_t k = 0; k < count; ++k) {
    double value;
    if (!body.read(p.type, value)) return "truncated " + e.name + " data (record " + std::to_string(r) + ")";
    if (ipi == l.it) s.poly_uv.push_back(value);
    if (!keep) continue;
    if (l.is_strip && value == -1) {
      s.poly.push_back(0xFFFFFFFFu);
      continue;
    }
    if (!std::isfinite(value) || !isIndex(value) || value < 0 || value >= double(s.vertex_count) || !s.have_vertices)
      return e.name + " " + std::to_string(r) + ": vertex index " + formatIndex(value) + " out of range [0, " +
             std::to_string(s.vertex_count) + ")";
    s.poly.push_back(uint32_t(value));
  }
  return {};
}

// Record r of element e, its properties in declaration order: the scalars the layout names into position
// and uv, the lists by readList.
std::string readRecord(BodyReader& body, const PlyElement& e, const ElementLayout& l, uint64_t r, PlyMeshState& s,
                       Vec3& position, Vec2& uv) {
  for (size_t pi = 0; pi < e.properties.size(); ++pi) {
    const PlyProperty& p = e.properties[pi];
    const int ipi = int(pi);
    if (p.list) {
      if (std::string problem = readList(body, e, p, ipi, l, r, s); !problem.empty()) return problem;
      continue;
    }
    double value;
    if (!body.read(p.type, value))
      return "truncated or malformed " + e.name + " data (record " + std::to_string(r) + ")";
    if (ipi == l.ix)
      position.x = value;
    else if (ipi == l.iy)
      position.y = value;
    else if (ipi == l.iz)
      position.z = value;
    else if (ipi == l.iu)
      uv.x = value;
    else if (ipi == l.iv)
      uv.y = value;
  }
  return {};
}

// ---- Mesh assembly ----

// Face record r: s.poly (at least 3 vertices) fan-triangulated into the mesh, with per-corner UVs while
// every face so far has a texcoord list of its vertex count.
std::string addFace(uint64_t r, LoadReport& report, PlyMeshState& s) {
  if (s.poly.size() < 3) return "face " + std::to_string(r) + " has " + std::to_string(s.poly.size()) + " vertices";
  if (s.poly.size() > 3) ++report.polygons_triangulated;
  if (s.poly_uv.size() != 2 * s.poly.size()) s.all_face_uvs = false;
  for (size_t k = 1; k + 1 < s.poly.size(); ++k) {
    s.mesh.faces.push_back({s.poly[0], s.poly[k], s.poly[k + 1]});
    if (s.all_face_uvs)
      for (size_t c : {size_t(0), k, k + 1}) s.face_uvs.push_back({s.poly_uv[2 * c], s.poly_uv[2 * c + 1]});
  }
  return {};
}

// Tristrips record: the triangles of s.poly's strips (0xFFFFFFFF restarts a strip) into the mesh.
void addStrip(PlyMeshState& s) {
  // Strip triangles alternate winding; triangles with a repeated vertex are the strip's turns, not
  // faces of the surface.
  size_t run = 0;
  for (size_t k = 0; k < s.poly.size(); ++k) {
    if (s.poly[k] == 0xFFFFFFFFu) {
      run = 0;
      continue;
    }
    if (++run < 3) continue;
    uint32_t a = s.poly[k - 2], b = s.poly[k - 1], c = s.poly[k];
    if (run % 2 == 0) std::swap(a, b);
    if (a != b && b != c && a != c) s.mesh.faces.push_back({a, b, c});
  }
}

// Record r once read: its face, strip triangles or vertex (finite) added to the mesh.
std::string addRecord(const ElementLayout& l, uint64_t r, const Vec3& position, const Vec2& uv, LoadReport& report,
                      PlyMeshState& s) {
  if (l.is_face) return addFace(r, report, s);
  if (l.is_strip) {
    addStrip(s);
    return {};
  }
  if (l.is_vertex) {
    if (!isFinite(position)) return "vertex " + std::to_string(r) + " has a non-finite coordinate";
    s.mesh.positions.push_back(position);
    if (s.have_uvs) s.vertex_uvs.push_back(uv);
  }
  return {};
}

// Element e's records from the body: count checked, layout found, each record read and added to the mesh.
std::string readElement(BodyReader& body, const PlyElement& e, LoadReport& report, PlyMeshState& s) {
  if (std::string problem = checkRecordCount(e, body); !problem.empty()) return problem;
  ElementLayout l;
  if (std::string problem = layoutElement(e, l, s); !problem.empty()) return problem;
  if (e.properties.empty()) return {};  // records without data: nothing to read, however many are declared
  for (uint64_t r = 0; r < e.count; ++r) {
    Vec3 position;
    Vec2 uv;
    if (std::string problem = readRecord(body, e, l, r, s, position, uv); !problem.empty()) return problem;
    if (std::string problem = addRecord(l, r, position, uv, report, s); !problem.empty()) return problem;
  }
  return {};
}

// The mesh's per-corner UVs: from per-vertex texture coordinates, else from per-face texcoord lists when
// every face had one of its vertex count, else none.
void assignCornerUvs(PlyMeshState& s) {
  if (s.have_uvs) {
    s.mesh.corner_uvs.reserve(s.mesh.faces.size() * 3);
    for (const Face& f : s.mesh.faces)
      for (uint32_t v : f) s.mesh.corner_uvs.push_back(s.vertex_uvs[v]);
  } else if (s.all_face_uvs && s.face_uvs.size() == s.mesh.faces.size() * 3) {
    s.mesh.corner_uvs = std::move(s.face_uvs);
  }
}

}  // namespace

Result<Mesh> readPly(const std::string& path, LoadReport& report) {
  auto file = readFile(path);
  if (!file) return file.error();
  const std::vector<char>& data = file.value();
  auto bad = [&](const std::string& what) { return makeError(ErrorCode::BadInput, path + ": " + what); };
  PlyHeader header;
  if (std::string problem = parseHeader(std::string_view(data.data(), data.size()), header); !problem.empty())
    return bad(problem);
  BodyReader body(data.data() + header.body, data.data() + data.size(), header.format);
  PlyMeshState s;
  for (const PlyElement& e : header.elements)
    if (std::string problem = readElement(body, e, report, s); !problem.empty()) return bad(problem);
  if (!s.have_vertices) return bad("no vertex element");
  assignCornerUvs(s);
  report.input_vertices = s.mesh.positions.size();
  report.input_faces = s.mesh.faces.size();
  s.mesh.source = path;
  return std::move(s.mesh);
}

}  // namespace mcgim::detail
