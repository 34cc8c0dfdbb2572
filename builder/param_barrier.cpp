// §4.2 boundary barrier (after Smith and Schaefer 2015): keeps a chart's uv boundary from touching itself
// while the optimizer lets it move freely.
#include <algorithm>
#include <cmath>
#include <limits>

#include "param_detail.h"

namespace mcgim::detail {
namespace {

// Exterior angle (radians) below which a boundary vertex's corner barrier acts, keeping uv angle sums < 2π.
constexpr double kAngleReach = 0.1;

}  // namespace

BoundaryBarrier::BoundaryBarrier(const LocalChart& c, double eps, double weight) : eps_(eps), weight_(weight) {
  prev_.assign(c.vertices.size(), kNone);
  next_.assign(c.vertices.size(), kNone);
  for (const auto& loop : c.loops)
    for (size_t i = 0; i < loop.size(); ++i) {
      uint32_t a = loop[i], b = loop[(i + 1) % loop.size()];
      segs_.push_back({a, b});
      next_[a] = b;
      prev_[b] = a;
      verts_.push_back(a);
    }
}

template <class Fn>
void BoundaryBarrier::forPairs(const double* x, Fn&& fn) const {
  if (segs_.size() < 4 || !(eps_ > 0)) return;
  double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
  for (uint32_t v : verts_) {
    lox = std::min(lox, x[2 * v]);
    hix = std::max(hix, x[2 * v]);
    loy = std::min(loy, x[2 * v + 1]);
    hiy = std::max(hiy, x[2 * v + 1]);
  }
  const double cell = std::max({eps_, (hix - lox) / 256, (hiy - loy) / 256});
  const int gx = static_cast<int>((hix - lox) / cell) + 1, gy = static_cast<int>((hiy - loy) / cell) + 1;
  auto cx = [&](double v) { return std::clamp(static_cast<int>((v - lox) / cell), 0, gx - 1); };
  auto cy = [&](double v) { return std::clamp(static_cast<int>((v - loy) / cell), 0, gy - 1); };
  std::vector<uint32_t> count(static_cast<size_t>(gx) * gy + 1, 0);
  auto each_cell = [&](uint32_t i, auto&& visit) {
    uint32_t a = segs_[i][0], b = segs_[i][1];
    int x0 = cx(std::min(x[2 * a], x[2 * b])), x1 = cx(std::max(x[2 * a], x[2 * b]));
    int y0 = cy(std::min(x[2 * a + 1], x[2 * b + 1])), y1 = cy(std::max(x[2 * a + 1], x[2 * b + 1]));
    for (int y = y0; y <= y1; ++y)
      for (int xx = x0; xx <= x1; ++xx) visit(static_cast<size_t>(y) * gx + xx);
  };
  for (uint32_t i = 0; i < segs_.size(); ++i) each_cell(i, [&](size_t k) { ++count[k + 1]; });
  for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  std::vector<uint32_t> items(count.back()), fill(count.begin(), count.end() - 1);
  for (uint32_t i = 0; i < segs_.size(); ++i) each_cell(i, [&](size_t k) { items[fill[k]++] = i; });
  std::vector<uint32_t> seen(segs_.size(), kNone);
  for (uint32_t p : verts_) {
    double px = x[2 * p], py = x[2 * p + 1];
    int x0 = cx(px - eps_), x1 = cx(px + eps_), y0 = cy(py - eps_), y1 = cy(py + eps_);
    for (int y = y0; y <= y1; ++y)
      for (int xx = x0; xx <= x1; ++xx) {
        size_t k = static_cast<size_t>(y) * gx + xx;
        for (uint32_t j = count[k]; j < count[k + 1]; ++j) {
          uint32_t si = items[j];
          if (seen[si] == p) continue;
          seen[si] = p;
          uint32_t a = segs_[si][0], b = segs_[si][1];
          if (a == p || b == p || a == prev_[p] || b == next_[p] || a == next_[p] || b == prev_[p]) continue;
          double ex = x[2 * b] - x[2 * a], ey = x[2 * b + 1] - x[2 * a + 1];
          double rx = px - x[2 * a], ry = py - x[2 * a + 1];
          double len2 = ex * ex + ey * ey;
          double t = len2 > 0 ? (rx * ex + ry * ey) / len2 : 0;
          double grad[6] = {};
          double d;
          if (t <= 0 || t >= 1) {
            uint32_t q = t <= 0 ? a : b;
            double qx = px - x[2 * q], qy = py - x[2 * q + 1];
            d = std::hypot(qx, qy);
            if (!(d < eps_) || !(d > 0)) continue;
            int o = q == a ? 2 : 4;
            grad[0] = qx / d, grad[1] = qy / d, grad[o] = -qx / d, grad[o + 1] = -qy / d;
          } else {
            double len = std::sqrt(len2), cr = ex * ry - ey * rx, sg = cr >= 0 ? 1 : -1;
            d = sg * cr / len;
            if (!(d < eps_) || !(d > 0)) continue;
            // ∂cr/∂p = (−ey, ex), ∂cr/∂b = (ry, −rx), ∂cr/∂a = −(∂p + ∂b); ∂len/∂b = e/len = −∂len/∂a.
            double cpx = -ey, cpy = ex, cbx = ry, cby = -rx;
            double cax = -(cpx + cbx), cay = -(cpy + cby);
            double k1 = sg / len, k2 = sg * cr / (len2 * len);
            grad[0] = k1 * cpx, grad[1] = k1 * cpy;
            grad[2] = k1 * cax + k2 * ex, grad[3] = k1 * cay + k2 * ey;
            grad[4] = k1 * cbx - k2 * ex, grad[5] = k1 * cby - k2 * ey;
          }
          fn(p, a, b, d, grad);
        }
      }
  }
}

template <class Fn>
void BoundaryBarrier::forCorners(const double* x, Fn&& fn) const {
  for (uint32_t p : verts_) {
    uint32_t q = prev_[p], n = next_[p];
    if (q == kNone || n == kNone || q == n) continue;
    double ux = x[2 * q] - x[2 * p], uy = x[2 * q + 1] - x[2 * p + 1];
    double wx = x[2 * n] - x[2 * p], wy = x[2 * n + 1] - x[2 * p + 1];
    double ext = std::atan2(ux * wy - uy * wx, ux * wx + uy * wy);
    if (ext < 0) ext += 2 * kPi;
    if (!(ext < kAngleReach) || !(ext > 0)) continue;
    double u2 = ux * ux + uy * uy, w2 = wx * wx + wy * wy;
    double grad[6];
    grad[4] = -wy / w2, grad[5] = wx / w2;
    grad[2] = uy / u2, grad[3] = -ux / u2;
    grad[0] = -(grad[2] + grad[4]), grad[1] = -(grad[3] + grad[5]);
    fn(p, q, n, ext, grad);
  }
}

double BoundaryBarrier::contactStep(const double* x, const double* dx, double t_limit) const {
  double t_hit = t_limit;
  auto first_root = [&](double qa, double qb, double qc, auto&& valid) {
    double roots[2];
    int count = 0;
    if (std::abs(qa) <= 1e-14 * (std::abs(qb) + std::abs(qc))) {
      if (qb != 0) roots[count++] = -qc / qb;
    } else {
      double disc = qb * qb - 4 * qa * qc;
      if (disc < 0) return;
      double sq = std::sqrt(disc), q = -0.5 * (qb + (qb >= 0 ? sq : -sq));
      roots[count++] = q / qa;
      if (q != 0) roots[count++] = qc / q;
    }
    if (count == 2 && roots[1] < roots[0]) std::swap(roots[0], roots[1]);
    for (int i = 0; i < count; ++i)
      if (roots[i] >= 0 && roots[i] < t_hit && valid(roots[i])) {
        t_hit = roots[i];
        return;
      }
  };
  auto pos = [&](uint32_t v, double t) { return Vec2{x[2 * v] + t * dx[2 * v], x[2 * v + 1] + t * dx[2 * v + 1]}; };
  auto vel = [&](uint32_t v) { return Vec2{dx[2 * v], dx[2 * v + 1]}; };
  // Folds of consecutive edges: cross(u(t), w(t)) = 0 with u, w pointing the same way.
  for (uint32_t p : verts_) {
    uint32_t q = prev_[p], n = next_[p];
    if (q == kNone || n == kNone || q == n) continue;
    Vec2 u0 = pos(q, 0) - pos(p, 0), w0 = pos(n, 0) - pos(p, 0), du = vel(q) - vel(p), dw = vel(n) - vel(p);
    first_root(cross(du, dw), cross(u0, dw) + cross(du, w0), cross(u0, w0),
               [&](double t) { return dot(u0 + du * t, w0 + dw * t) > 0; });
  }
  // Vertex against edge, candidates from a grid over the swept boxes of the edges.
  if (segs_.size() < 4) return t_hit;
  const double t1 = t_limit;
  double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
  for (uint32_t v : verts_) {
    Vec2 a = pos(v, 0), b = pos(v, t1);
    lox = std::min({lox, a.x, b.x});
    hix = std::max({hix, a.x, b.x});
    loy = std::min({loy, a.y, b.y});
    hiy = std::max({hiy, a.y, b.y});
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(segs_.size()))));
  const double wx = std::max(hix - lox, 1e-300), wy = std::max(hiy - loy, 1e-300);
  auto cx = [&](double v) { return std::clamp(static_cast<int>((v - lox) / wx * g), 0, g - 1); };
  auto cy = [&](double v) { return std::clamp(static_cast<int>((v - loy) / wy * g), 0, g - 1); };
  std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(g) * g);
  for (uint32_t i = 0; i < segs_.size(); ++i) {
    Vec2 pts[4] = {pos(segs_[i][0], 0), pos(segs_[i][0], t1), pos(segs_[i][1], 0), pos(segs_[i][1], t1)};
    double x0 = pts[0].x, x1 = pts[0].x, y0 = pts[0].y, y1 = pts[0].y;
    for (const Vec2& pt : pts)
      x0 = std::min(x0, pt.x), x1 = std::max(x1, pt.x), y0 = std::min(y0, pt.y), y1 = std::max(y1, pt.y);
    for (int yy = cy(y0); yy <= cy(y1); ++yy)
      for (int xx = cx(x0); xx <= cx(x1); ++xx) grid[static_cast<size_t>(yy) * g + xx].push_back(i);
  }
  std::vector<uint32_t> seen(segs_.size(), kNone);
  for (uint32_t p : verts_) {
    Vec2 p0 = pos(p, 0), p1 = pos(p, t1);
    for (int yy = cy(std::min(p0.y, p1.y)); yy <= cy(std::max(p0.y, p1.y)); ++yy)
      for (int xx = cx(std::min(p0.x, p1.x)); xx <= cx(std::max(p0.x, p1.x)); ++xx)
        for (uint32_t si : grid[static_cast<size_t>(yy) * g + xx]) {
          if (seen[si] == p) continue;
          seen[si] = p;
          uint32_t a = segs_[si][0], b = segs_[si][1];
          if (a == p || b == p) continue;
          Vec2 e0 = pos(b, 0) - pos(a, 0), r0 = p0 - pos(a, 0), de = vel(b) - vel(a), dr = vel(p) - vel(a);
          first_root(cross(de, dr), cross(e0, dr) + cross(de, r0), cross(e0, r0), [&](double t) {
            Vec2 e = e0 + de * t, r = r0 + dr * t;
            double l2 = dot(e, e), sp = dot(r, e);
            return l2 > 0 && sp >= 0 && sp <= l2;
          });
        }
  }
  return t_hit;
}

double BoundaryBarrier::energy(const double* x) const {
  double e = 0;
  forCorners(x, [&](uint32_t, uint32_t, uint32_t, double a, const double*) {
    double r = kAngleReach / a - 1;
    e += weight_ * r * r;
  });
  forPairs(x, [&](uint32_t, uint32_t, uint32_t, double d, const double*) {
    double r = eps_ / d - 1;
    e += weight_ * r * r;
  });
  return e;
}

void BoundaryBarrier::addDerivatives(const double* x, Eigen::VectorXd& grad,
                                     std::vector<Eigen::Triplet<double>>& hessian) const {
  auto add = [&](double reach, uint32_t p, uint32_t a, uint32_t b, double d, const double* g) {
    double r = reach / d - 1;
    double de = -2 * weight_ * r * reach / (d * d);
    double dde = 2 * weight_ * (reach * reach / (d * d * d * d) + 2 * r * reach / (d * d * d));
    const uint32_t vs[3] = {p, a, b};
    for (int k = 0; k < 3; ++k) {
      grad[2 * vs[k]] += de * g[2 * k];
      grad[2 * vs[k] + 1] += de * g[2 * k + 1];
    }
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        int row = static_cast<int>(2 * vs[i / 2] + i % 2), col = static_cast<int>(2 * vs[j / 2] + j % 2);
        if (row >= col) hessian.emplace_back(row, col, dde * g[i] * g[j]);
      }
  };
  forPairs(x, [&](uint32_t p, uint32_t a, uint32_t b, double d, const double* g) { add(eps_, p, a, b, d, g); });
  forCorners(x,
             [&](uint32_t p, uint32_t a, uint32_t b, double d, const double* g) { add(kAngleReach, p, a, b, d, g); });
}

}  // namespace mcgim::detail
