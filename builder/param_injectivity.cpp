// §4.2 injectivity of a chart's uv map: flipped triangles, boundary self-contact (a uniform grid over the
// boundary edges) and uv angle sums; the checks behind the optimizer's steps and its repairs.
#include <algorithm>
#include <cmath>
#include <limits>

#include "param_detail.h"

namespace mcgim::detail {

size_t boundaryCrossings(const std::vector<std::vector<uint32_t>>& loops, const double* x) {
  struct Seg {
    uint32_t a, b;
  };
  std::vector<Seg> segs;
  for (const auto& loop : loops)
    for (size_t i = 0; i < loop.size(); ++i) segs.push_back({loop[i], loop[(i + 1) % loop.size()]});
  if (segs.size() < 2) return 0;
  auto px = [&](uint32_t v) { return Vec2{x[2 * v], x[2 * v + 1]}; };
  double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
  for (const Seg& s : segs) {
    Vec2 p = px(s.a);
    lox = std::min(lox, p.x);
    loy = std::min(loy, p.y);
    hix = std::max(hix, p.x);
    hiy = std::max(hiy, p.y);
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(segs.size()))));
  const double wx = std::max(hix - lox, 1e-300), wy = std::max(hiy - loy, 1e-300);
  auto cell = [&](double v, double lo, double w) { return std::clamp(static_cast<int>((v - lo) / w * g), 0, g - 1); };
  std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(g) * g);
  for (uint32_t i = 0; i < segs.size(); ++i) {
    Vec2 p = px(segs[i].a), q = px(segs[i].b);
    int x0 = cell(std::min(p.x, q.x), lox, wx), x1 = cell(std::max(p.x, q.x), lox, wx);
    int y0 = cell(std::min(p.y, q.y), loy, wy), y1 = cell(std::max(p.y, q.y), loy, wy);
    for (int cy = y0; cy <= y1; ++cy)
      for (int cx = x0; cx <= x1; ++cx) grid[static_cast<size_t>(cy) * g + cx].push_back(i);
  }
  auto orient = [](Vec2 a, Vec2 b, Vec2 c) { return cross(b - a, c - a); };
  auto on_segment = [](Vec2 a, Vec2 b, Vec2 p) {
    return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
           p.y <= std::max(a.y, b.y);
  };
  std::vector<std::pair<uint32_t, uint32_t>> hits;
  for (const auto& bucket : grid)
    for (size_t i = 0; i < bucket.size(); ++i)
      for (size_t j = i + 1; j < bucket.size(); ++j) {
        const Seg& s = segs[bucket[i]];
        const Seg& t = segs[bucket[j]];
        Vec2 p1 = px(s.a), p2 = px(s.b), q1 = px(t.a), q2 = px(t.b);
        bool hit = false;
        bool share_a = s.a == t.a || s.a == t.b, share_b = s.b == t.a || s.b == t.b;
        if (share_a && share_b) {
          hit = false;  // a two-edge loop: only possible for degenerate input
        } else if (share_a || share_b) {
          // Adjacent: overlapping only when folded back onto each other.
          uint32_t common = share_a ? s.a : s.b;
          uint32_t u = s.a == common ? s.b : s.a, w = t.a == common ? t.b : t.a;
          Vec2 c0 = px(common), du = px(u) - c0, dw = px(w) - c0;
          hit = cross(du, dw) == 0 && dot(du, dw) > 0;
        } else {
          double o1 = orient(p1, p2, q1), o2 = orient(p1, p2, q2), o3 = orient(q1, q2, p1), o4 = orient(q1, q2, p2);
          if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0)))
            hit = true;
          else if (o1 == 0 && on_segment(p1, p2, q1))
            hit = true;
          else if (o2 == 0 && on_segment(p1, p2, q2))
            hit = true;
          else if (o3 == 0 && on_segment(q1, q2, p1))
            hit = true;
          else if (o4 == 0 && on_segment(q1, q2, p2))
            hit = true;
        }
        if (hit) hits.emplace_back(std::min(bucket[i], bucket[j]), std::max(bucket[i], bucket[j]));
      }
  std::sort(hits.begin(), hits.end());
  return static_cast<size_t>(std::unique(hits.begin(), hits.end()) - hits.begin());
}

// Vertices whose uv angle sum is >= 2π on the boundary, or not 2π inside (checked only when `interior`).
size_t angleViolations(const std::vector<Face>& faces, const std::vector<uint8_t>& on_boundary, const double* x,
                       bool interior) {
  std::vector<double> sum(on_boundary.size(), 0);
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) {
      uint32_t v = f[k], a = f[(k + 1) % 3], b = f[(k + 2) % 3];
      if (!interior && !on_boundary[v]) continue;
      Vec2 p{x[2 * v], x[2 * v + 1]};
      Vec2 da = Vec2{x[2 * a], x[2 * a + 1]} - p, db = Vec2{x[2 * b], x[2 * b + 1]} - p;
      sum[v] += std::atan2(cross(da, db), dot(da, db));
    }
  size_t bad = 0;
  for (size_t v = 0; v < sum.size(); ++v) {
    if (on_boundary[v])
      bad += sum[v] >= 2 * kPi - 1e-9;
    else if (interior)
      bad += std::abs(sum[v] - 2 * kPi) > 1e-6;
  }
  return bad;
}

size_t countFlips(const std::vector<Face>& faces, const double* x) {
  size_t n = 0;
  for (const Face& f : faces) n += !(uvCross(f, x) > 0);
  return n;
}

bool injective(const LocalChart& c, const std::vector<double>& x) {
  return countFlips(c.faces, x.data()) == 0 && boundaryCrossings(c.loops, x.data()) == 0 &&
         angleViolations(c.faces, c.on_boundary, x.data(), true) == 0;
}

}  // namespace mcgim::detail

namespace mcgim {

size_t countBoundaryOverlaps(const std::vector<Vec2>& uv, const std::vector<Face>& faces) {
  std::vector<double> x(2 * uv.size());
  for (size_t i = 0; i < uv.size(); ++i) x[2 * i] = uv[i].x, x[2 * i + 1] = uv[i].y;
  auto loops = detail::boundaryLoops(faces, uv.size());
  std::vector<uint8_t> on_boundary(uv.size(), 0);
  for (const auto& loop : loops)
    for (uint32_t v : loop) on_boundary[v] = 1;
  return detail::boundaryCrossings(loops, x.data()) + detail::angleViolations(faces, on_boundary, x.data(), true);
}

}  // namespace mcgim
