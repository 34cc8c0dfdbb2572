// The debug files of `mcgim chartify` and `mcgim pack` (debug_files.h).
#include "debug_files.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "rgba_image.h"

namespace mcgim {

std::array<uint8_t, 3> chartColor(uint32_t chart) {
  // Hues spaced by the golden ratio; saturation and value alternate so neighbours in id also differ.
  double hue = std::fmod(0.5 + chart * 0.6180339887498949, 1.0) * 6.0;
  double s = chart % 2 ? 0.55 : 0.8, v = chart % 3 == 1 ? 0.75 : 0.95;
  int sector = static_cast<int>(hue) % 6;
  double f = hue - std::floor(hue);
  double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double rgb[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  std::array<uint8_t, 3> out;
  for (int i = 0; i < 3; ++i) out[i] = static_cast<uint8_t>(std::lround(rgb[sector][i] * 255.0));
  return out;
}

Status writeChartColoredPly(const Mesh& mesh, const Charts& charts, const std::string& path) {
  if (charts.face_chart.size() != mesh.faces.size())
    return makeError(ErrorCode::BadUsage, path + ": charts do not belong to this mesh");
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment mcgim chartify: " + std::to_string(charts.charts.size()) +
      " charts\nelement vertex " + std::to_string(mesh.positions.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(mesh.faces.size()) +
      "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nend_header\n";
  auto put32 = [&](uint32_t x) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<char>(x >> (8 * i)));
  };
  for (const Vec3& p : mesh.positions)
    for (int k = 0; k < 3; ++k) put32(std::bit_cast<uint32_t>(static_cast<float>(p[k])));
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    bytes.push_back(char(3));
    for (uint32_t v : mesh.faces[f]) put32(v);
    std::array<uint8_t, 3> c = chartColor(charts.face_chart[f]);
    for (uint8_t x : c) bytes.push_back(static_cast<char>(x));
  }
  return writeFileAtomically(path, bytes);
}

Status writeAtlasObj(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const std::string& path) {
  if (atlas.charts.size() != charts.charts.size())
    return makeError(ErrorCode::BadUsage, path + ": atlas and charts disagree on the chart count");
  // Shelf layout in chart order, a gap of 2% of the atlas side between charts.
  const size_t n = atlas.charts.size();
  std::vector<Vec2> lo(n), size(n), offset(n);
  double area = 0;
  for (size_t i = 0; i < n; ++i) {
    Vec2 l{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    Vec2 h{-l.x, -l.y};
    for (const Vec2& p : atlas.charts[i].uv) {
      l = {std::min(l.x, p.x), std::min(l.y, p.y)};
      h = {std::max(h.x, p.x), std::max(h.y, p.y)};
    }
    if (atlas.charts[i].uv.empty()) l = h = {0, 0};
    lo[i] = l;
    size[i] = h - l;
    area += size[i].x * size[i].y;
  }
  const double side = std::sqrt(std::max(area, 1e-300)), gap = 0.02 * side, row_width = 1.2 * side;
  double x = 0, y = 0, row_h = 0, width = 0;
  for (size_t i = 0; i < n; ++i) {
    if (x > 0 && x + size[i].x > row_width) {
      x = 0;
      y += row_h + gap;
      row_h = 0;
    }
    offset[i] = {x, y};
    x += size[i].x + gap;
    width = std::max(width, x);
    row_h = std::max(row_h, size[i].y);
  }
  const double extent = std::max({width, y + row_h, 1e-300});
  std::ostringstream out;
  out.precision(9);
  out << "# mcgim atlas: " << n << " charts, L2 stretch efficiency " << atlas.stretch_efficiency << "\n";
  for (const Vec3& p : mesh.positions) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (size_t i = 0; i < n; ++i)
    for (const Vec2& p : atlas.charts[i].uv) {
      Vec2 q = (p - lo[i] + offset[i]) * (1 / extent);
      out << "vt " << q.x << ' ' << q.y << '\n';
    }
  size_t base = 1;
  for (size_t i = 0; i < n; ++i) {
    const ChartParam& cp = atlas.charts[i];
    out << "g chart" << i << '\n';
    for (const Face& f : cp.faces) {
      out << 'f';
      for (int k = 0; k < 3; ++k) out << ' ' << cp.vertices[f[k]] + 1 << '/' << base + f[k];
      out << '\n';
    }
    base += cp.uv.size();
  }
  return writeFileAtomically(path, out.str());
}

Status writeChartMapPng(int width, int height, const std::vector<uint32_t>& chart_map, const std::string& path) {
  if (width < 1 || height < 1 || chart_map.size() != size_t(width) * size_t(height))
    return makeError(ErrorCode::BadUsage,
                     path + ": chart map does not match " + std::to_string(width) + "x" + std::to_string(height));
  RgbaImage picture;
  picture.width = width;
  picture.height = height;
  picture.rgba.assign(chart_map.size() * 4, 0);
  for (size_t i = 0; i < chart_map.size(); ++i) {
    if (chart_map[i] != kNoPackedChart) {
      auto c = chartColor(chart_map[i]);
      std::memcpy(&picture.rgba[i * 4], c.data(), 3);
    }
    picture.rgba[i * 4 + 3] = 255;
  }
  return writePng(picture, path);
}

Status writeLayoutPng(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                      const std::string& path) {
  return writeChartMapPng(layout.width, layout.height,
                          layoutChartMap(layout, layoutFootprints(mesh, charts, atlas, layout)), path);
}

}  // namespace mcgim
