// `mcgim chartify --param -o atlas.obj`: an atlas's per-chart uv written as an OBJ file.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "parametrize.h"

namespace mcgim {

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

}  // namespace mcgim
