// OFF reader (ascii; the [ST][C][N]OFF variants): one record per line, '#' comments, extra per-vertex
// and per-face values (colours, normals, texture coordinates) ignored. Polygons are fan-triangulated.
#include <charconv>
#include <cstring>

#include "mesh.h"

namespace mcgim::detail {
namespace {

class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // Next line that is not empty after removing a '#' comment; false at the end.
  bool next(std::string_view& line) {
    while (pos_ < text_.size()) {
      size_t eol = text_.find('\n', pos_);
      if (eol == std::string_view::npos) eol = text_.size();
      line = text_.substr(pos_, eol - pos_);
      pos_ = eol + 1;
      ++number_;
      if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      if (line.find_first_not_of(" \t\r") != std::string_view::npos) return true;
    }
    return false;
  }
  size_t number() const { return number_; }
  size_t remaining() const { return pos_ < text_.size() ? text_.size() - pos_ : 0; }

 private:
  std::string_view text_;
  size_t pos_ = 0, number_ = 0;
};

// Whitespace-separated numbers of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : p_(line.data()), end_(line.data() + line.size()) {}
  template <class T>
  bool read(T& out) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
    if (p_ == end_) return false;
    const char* start = *p_ == '+' ? p_ + 1 : p_;
    auto [next, ec] = std::from_chars(start, end_, out);
    if (ec != std::errc() || next == start || (next < end_ && *next != ' ' && *next != '\t' && *next != '\r'))
      return false;
    p_ = next;
    return true;
  }
  std::string_view word() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
    const char* start = p_;
    while (p_ < end_ && *p_ != ' ' && *p_ != '\t' && *p_ != '\r') ++p_;
    return std::string_view(start, size_t(p_ - start));
  }

 private:
  const char* p_;
  const char* end_;
};

}  // namespace

Result<Mesh> readOff(const std::string& path, LoadReport& report) {
  auto file = readFile(path);
  if (!file) return file.error();
  auto bad = [&](const std::string& what) { return makeError(ErrorCode::BadInput, path + ": " + what); };
  LineReader lines(std::string_view(file->data(), file->size()));
  std::string_view line;
  if (!lines.next(line)) return bad("empty file");
  Tokens header(line);
  std::string_view magic = header.word();
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF" ||
      magic.substr(0, magic.size() - 3).find_first_not_of("STCN") != std::string_view::npos)
    return bad("not an OFF file (no 'OFF' magic)");
  std::string_view rest = header.word();
  if (rest == "BINARY") return bad("binary OFF is not supported");
  // The counts may follow the magic on the same line.
  int64_t nv = -1, nf = -1, ne = 0;
  Tokens counts(line.substr(size_t(rest.data() - line.data())));
  if (rest.empty()) {
    if (!lines.next(line)) return bad("missing vertex and face counts");
    counts = Tokens(line);
  }
  if (!counts.read(nv) || !counts.read(nf)) return bad("malformed vertex and face counts");
  (void)counts.read(ne);
  if (nv < 0 || nf < 0) return bad("negative vertex or face count");
  // Every record takes at least two characters ("0\n"): absurd counts fail before any allocation.
  if (uint64_t(nv) + uint64_t(nf) > lines.remaining() / 2 + 1)
    return bad("declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces but only " +
               std::to_string(lines.remaining()) + " bytes follow");
  Mesh mesh;
  mesh.positions.reserve(size_t(nv));
  for (int64_t v = 0; v < nv; ++v) {
    if (!lines.next(line)) return bad("truncated: " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
    Tokens t(line);
    Vec3 p;
    if (!t.read(p.x) || !t.read(p.y) || !t.read(p.z))
      return bad("malformed vertex " + std::to_string(v) + " on line " + std::to_string(lines.number()));
    if (!isFinite(p)) return bad("vertex " + std::to_string(v) + " has a non-finite coordinate");
    mesh.positions.push_back(p);
  }
  mesh.faces.reserve(size_t(nf));
  std::vector<uint32_t> poly;
  for (int64_t f = 0; f < nf; ++f) {
    if (!lines.next(line)) return bad("truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    Tokens t(line);
    int64_t n;
    if (!t.read(n) || n < 0)
      return bad("malformed face " + std::to_string(f) + " on line " + std::to_string(lines.number()));
    if (n < 3) return bad("face " + std::to_string(f) + " has " + std::to_string(n) + " vertices");
    if (uint64_t(n) > line.size())
      return bad("face " + std::to_string(f) + " declares " + std::to_string(n) + " vertices on one line");
    poly.clear();
    for (int64_t k = 0; k < n; ++k) {
      int64_t i;
      if (!t.read(i)) return bad("malformed face " + std::to_string(f) + " on line " + std::to_string(lines.number()));
      if (i < 0 || i >= nv)
        return bad("face " + std::to_string(f) + ": vertex index " + std::to_string(i) + " out of range [0, " +
                   std::to_string(nv) + ")");
      poly.push_back(uint32_t(i));
    }
    if (n > 3) ++report.polygons_triangulated;
    for (size_t k = 1; k + 1 < poly.size(); ++k) mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
  }
  report.input_vertices = mesh.positions.size();
  report.input_faces = mesh.faces.size();
  mesh.source = path;
  return mesh;
}

}  // namespace mcgim::detail
