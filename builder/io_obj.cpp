// OBJ reader on tinyobjloader: every shape's faces, polygons fan-triangulated, per-corner UVs when every
// corner has one, the first material's diffuse texture resolved against the file's folder. tinyobjloader
// reads unparsable or missing coordinates as 0, so vertex lines are checked here first (three finite
// numbers each) and every index is range-checked after parsing.
#include <tiny_obj_loader.h>

#include <charconv>
#include <filesystem>

#include "mesh.h"

namespace mcgim::detail {
namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

struct LineCounts {
  size_t vertices = 0, faces = 0;
};

// Checks every "v" line of the file (at least three numbers, all finite) and every "f" line (at least three
// corners), which tinyobjloader would read as zeros or drop silently.
Result<LineCounts> checkLines(const std::string& path, std::string_view text) {
  size_t count = 0, faces = 0, line_no = 0, pos = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    size_t i = 0;
    while (i < line.size() && isSpace(line[i])) ++i;
    if (i + 1 < line.size() && line[i] == 'f' && isSpace(line[i + 1])) {
      size_t corners = 0;
      for (size_t j = i + 1; j < line.size();) {
        while (j < line.size() && isSpace(line[j])) ++j;
        if (j == line.size() || line[j] == '#') break;
        ++corners;
        while (j < line.size() && !isSpace(line[j])) ++j;
      }
      if (corners < 3)
        return makeError(ErrorCode::BadInput, path + ": face " + std::to_string(faces) + " on line " +
                                                  std::to_string(line_no) + " has " + std::to_string(corners) +
                                                  " vertices");
      ++faces;
      continue;
    }
    if (i + 1 >= line.size() || line[i] != 'v' || !isSpace(line[i + 1])) continue;
    i += 2;
    for (int k = 0; k < 3; ++k) {
      while (i < line.size() && isSpace(line[i])) ++i;
      const char* start = line.data() + i;
      if (i < line.size() && line[i] == '+') ++start;
      double value = 0;
      auto [next, ec] = std::from_chars(start, line.data() + line.size(), value);
      if (ec == std::errc::result_out_of_range)
        value = std::numeric_limits<double>::infinity();
      else if (ec != std::errc() || next == start)
        return makeError(ErrorCode::BadInput,
                         path + ": malformed vertex " + std::to_string(count) + " on line " + std::to_string(line_no));
      if (!std::isfinite(value))
        return makeError(ErrorCode::BadInput,
                         path + ": vertex " + std::to_string(count) + " has a non-finite coordinate");
      i = size_t(next - line.data());
    }
    ++count;
  }
  return LineCounts{count, faces};
}

}  // namespace

Result<Mesh> readObj(const std::string& path, LoadReport& report) {
  auto file = readFile(path);
  if (!file) return file.error();
  auto bad = [&](const std::string& what) { return makeError(ErrorCode::BadInput, path + ": " + what); };
  const std::string_view text(file->data(), file->size());
  auto lines = checkLines(path, text);
  if (!lines) return lines.error();

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  config.mtl_search_path = dir.empty() ? std::string("./") : dir.string() + "/";
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string why = reader.Error();
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    return bad(why.empty() ? "cannot parse" : why);
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const size_t nv = attrib.vertices.size() / 3;
  if (nv != lines->vertices)
    return bad("parsed " + std::to_string(nv) + " of " + std::to_string(lines->vertices) + " vertices");
  const size_t nt = attrib.texcoords.size() / 2;
  Mesh mesh;
  mesh.positions.resize(nv);
  for (size_t v = 0; v < nv; ++v)
    mesh.positions[v] = {attrib.vertices[3 * v], attrib.vertices[3 * v + 1], attrib.vertices[3 * v + 2]};
  bool all_uvs = nt > 0;
  int material = -1;
  size_t face_no = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& m = shape.mesh;
    size_t offset = 0;
    for (size_t f = 0; f < m.num_face_vertices.size(); ++f, ++face_no) {
      const size_t n = m.num_face_vertices[f];
      if (offset + n > m.indices.size()) return bad("face " + std::to_string(face_no) + " is truncated");
      if (n < 3) return bad("face " + std::to_string(face_no) + " has " + std::to_string(n) + " vertices");
      for (size_t k = 0; k < n; ++k) {
        const tinyobj::index_t& idx = m.indices[offset + k];
        if (idx.vertex_index < 0 || size_t(idx.vertex_index) >= nv)
          return bad("face " + std::to_string(face_no) + ": vertex index out of range (" + std::to_string(nv) +
                     " vertices)");
        if (idx.texcoord_index >= 0 && size_t(idx.texcoord_index) >= nt)
          return bad("face " + std::to_string(face_no) + ": texture coordinate index out of range");
        if (idx.texcoord_index < 0) all_uvs = false;
      }
      if (n > 3) ++report.polygons_triangulated;
      for (size_t k = 1; k + 1 < n; ++k) {
        mesh.faces.push_back({uint32_t(m.indices[offset].vertex_index), uint32_t(m.indices[offset + k].vertex_index),
                              uint32_t(m.indices[offset + k + 1].vertex_index)});
        if (all_uvs)
          for (size_t c : {offset, offset + k, offset + k + 1}) {
            int t = m.indices[c].texcoord_index;
            mesh.corner_uvs.push_back({attrib.texcoords[2 * size_t(t)], attrib.texcoords[2 * size_t(t) + 1]});
          }
      }
      if (material < 0 && f < m.material_ids.size()) material = m.material_ids[f];
      offset += n;
    }
  }
  if (face_no != lines->faces)
    return bad("parsed " + std::to_string(face_no) + " of " + std::to_string(lines->faces) + " faces");
  if (!all_uvs) mesh.corner_uvs.clear();
  const auto& mats = reader.GetMaterials();
  if (material >= 0 && size_t(material) < mats.size() && !mats[size_t(material)].diffuse_texname.empty())
    mesh.texture_path = (dir / mats[size_t(material)].diffuse_texname).string();
  report.input_vertices = mesh.positions.size();
  report.input_faces = mesh.faces.size();
  mesh.source = path;
  return mesh;
}

}  // namespace mcgim::detail
