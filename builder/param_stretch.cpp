// §4.2 L2 geometric stretch (Sander, Snyder, Gortler, Hoppe 2001): the metric of a chart's map and the
// per-triangle energy ψ the optimizer minimizes, with its gradient and its Hessian projected from the analytic
// eigensystem (Smith, de Goes and Kim 2019). See parametrize.cpp for the objective.
#include <algorithm>
#include <cmath>
#include <limits>

#include "param_detail.h"

namespace mcgim::detail {
namespace {

// ψ = |J|²/(2 det²) + det = (σ1⁻² + σ2⁻²)/2 + σ1σ2; +inf for det <= 0.
double psi(const Jac& j) {
  double det = j.a * j.d - j.b * j.c;
  if (!(det > 0)) return std::numeric_limits<double>::infinity();
  double fro = j.a * j.a + j.b * j.b + j.c * j.c + j.d * j.d;
  return fro / (2 * det * det) + det;
}

}  // namespace

std::vector<Frame> makeFrames(const LocalChart& c) {
  std::vector<Frame> frames(c.faces.size());
  double total = 0;
  for (const Face& f : c.faces)
    total += 0.5 * length(cross(c.positions[f[1]] - c.positions[f[0]], c.positions[f[2]] - c.positions[f[0]]));
  // Triangles below this fraction of the mean area carry no energy (their frame is numerically undefined);
  // their orientation is still kept positive by the line search.
  const double min_area = 1e-12 * total / std::max<size_t>(1, c.faces.size());
  for (size_t t = 0; t < c.faces.size(); ++t) {
    const Face& f = c.faces[t];
    Vec3 e1 = c.positions[f[1]] - c.positions[f[0]], e2 = c.positions[f[2]] - c.positions[f[0]];
    double x2 = length(e1), area2 = length(cross(e1, e2));
    Frame& fr = frames[t];
    if (x2 <= 0 || 0.5 * area2 <= min_area) continue;
    double x3 = dot(e1, e2) / x2, y3 = area2 / x2;
    // Inverse of [[x2, x3], [0, y3]].
    double p00 = 1 / x2, p01 = -x3 / (x2 * y3), p11 = 1 / y3;
    fr.area = 0.5 * area2;
    fr.g[1][0] = p00;
    fr.g[1][1] = p01;
    fr.g[2][0] = 0;
    fr.g[2][1] = p11;
    fr.g[0][0] = -p00;
    fr.g[0][1] = -(p01 + p11);
  }
  return frames;
}

double stretchEnergy(const LocalChart& c, const std::vector<Frame>& frames, const double* x) {
  double e = 0;
  for (size_t t = 0; t < c.faces.size(); ++t) {
    if (!(uvCross(c.faces[t], x) > 0)) return std::numeric_limits<double>::infinity();
    if (frames[t].area > 0) e += frames[t].area * psi(jacobian(frames[t], c.faces[t], x));
  }
  return e;
}

void addStretchDerivatives(const Frame& fr, const Face& f, const double* x, Eigen::VectorXd& grad, double local[21]) {
  Jac j = jacobian(fr, f, x);
  // Closed-form 2×2 SVD J = R(phi) diag(s1, s2) R(theta), det > 0 so s2 > 0.
  double e = (j.a + j.d) / 2, ff = (j.a - j.d) / 2, gg = (j.c + j.b) / 2, hh = (j.c - j.b) / 2;
  double q = std::sqrt(e * e + hh * hh), r = std::sqrt(ff * ff + gg * gg);
  double s1 = q + r, s2 = q - r;
  // a1 = atan2(gg, ff), a2 = atan2(hh, e), phi = (a1 + a2)/2, theta = phi − a1, without trigonometry
  // (the half-angle branch flips U and W together, which leaves every U·M·W unchanged).
  double c1 = r > 0 ? ff / r : 1, s1a = r > 0 ? gg / r : 0, c2 = e / q, s2a = hh / q;
  double cx = c1 * c2 - s1a * s2a, sx = s1a * c2 + c1 * s2a;
  double hx = 1 + cx, hn = std::sqrt(hx * hx + sx * sx);
  double cu = hn > 1e-12 ? hx / hn : 0, su = hn > 1e-12 ? sx / hn : 1;
  double cv = cu * c1 + su * s1a, sv = su * c1 - cu * s1a;
  // U = [[cu, -su], [su, cu]], W = R(theta) = [[cv, -sv], [sv, cv]]; J = U diag(s) W.
  auto mat = [&](double m00, double m01, double m10, double m11, double out[2][2]) {
    // U · [[m00, m01], [m10, m11]] · W
    double t00 = cu * m00 - su * m10, t01 = cu * m01 - su * m11;
    double t10 = su * m00 + cu * m10, t11 = su * m01 + cu * m11;
    out[0][0] = t00 * cv + t01 * sv;
    out[0][1] = -t00 * sv + t01 * cv;
    out[1][0] = t10 * cv + t11 * sv;
    out[1][1] = -t10 * sv + t11 * cv;
  };
  double i1 = 1 / s1, i2 = 1 / s2;
  double psi1 = -i1 * i1 * i1 + s2, psi2 = -i2 * i2 * i2 + s1;
  double pg[2][2];
  mat(psi1, 0, 0, psi2, pg);
  double w = fr.area;
  for (int m = 0; m < 3; ++m)
    for (int rr = 0; rr < 2; ++rr) grad[2 * f[m] + rr] += w * (pg[rr][0] * fr.g[m][0] + pg[rr][1] * fr.g[m][1]);
  // Eigensystem of ∇²ψ(J): twist and flip modes, and the 2×2 Hessian in (s1, s2).
  double p3 = i1 * i1 * i1 * i2 * i2 * i2;
  double twist = 1 - (s1 * s1 - s1 * s2 + s2 * s2) * p3;
  double flip = (s1 * s1 + s1 * s2 + s2 * s2) * p3 - 1;
  double h11 = 3 * i1 * i1 * i1 * i1, h22 = 3 * i2 * i2 * i2 * i2, h12 = 1;
  double mean = (h11 + h22) / 2, rad = std::sqrt(0.25 * (h11 - h22) * (h11 - h22) + h12 * h12);
  double l1 = mean + rad, l2 = mean - rad;
  // Eigenvector of [[h11, h12], [h12, h22]] for l1.
  double ex = h12, ey = l1 - h11;
  double en = std::sqrt(ex * ex + ey * ey);
  if (en < 1e-300)
    ex = 1, ey = 0;
  else
    ex /= en, ey /= en;
  struct Mode {
    double lambda;
    double m[2][2];
  } modes[4];
  const double k = 1 / std::sqrt(2.0);
  modes[0].lambda = twist;
  mat(0, -k, k, 0, modes[0].m);
  modes[1].lambda = flip;
  mat(0, k, k, 0, modes[1].m);
  modes[2].lambda = l1;
  mat(ex, 0, 0, ey, modes[2].m);
  modes[3].lambda = l2;
  mat(-ey, 0, 0, ex, modes[3].m);
  std::fill(local, local + 21, 0.0);
  for (const Mode& md : modes) {
    if (md.lambda <= 0) continue;
    double nv[6];
    for (int m = 0; m < 3; ++m)
      for (int rr = 0; rr < 2; ++rr) nv[2 * m + rr] = md.m[rr][0] * fr.g[m][0] + md.m[rr][1] * fr.g[m][1];
    int s = 0;
    for (int p = 0; p < 6; ++p)
      for (int qq = p; qq < 6; ++qq) local[s++] += w * md.lambda * nv[p] * nv[qq];
  }
}

std::vector<Vec2> toVec2(const std::vector<double>& x) {
  std::vector<Vec2> uv(x.size() / 2);
  for (size_t i = 0; i < uv.size(); ++i) uv[i] = {x[2 * i], x[2 * i + 1]};
  return uv;
}

}  // namespace mcgim::detail

namespace mcgim {

StretchMetrics measureStretch(const std::vector<Vec3>& positions, const std::vector<Vec2>& uv,
                              const std::vector<Face>& faces) {
  StretchMetrics m;
  double sum_l2 = 0, sum_a3 = 0, sum_auv = 0, max_gamma = 0;
  bool degenerate = false;
  for (const Face& f : faces) {
    Vec3 q1 = positions[f[0]], q2 = positions[f[1]], q3 = positions[f[2]];
    double s1 = uv[f[0]].x, s2 = uv[f[1]].x, s3 = uv[f[2]].x;
    double t1 = uv[f[0]].y, t2 = uv[f[1]].y, t3 = uv[f[2]].y;
    double a = ((s2 - s1) * (t3 - t1) - (s3 - s1) * (t2 - t1)) / 2;
    double a3 = 0.5 * length(cross(q2 - q1, q3 - q1));
    sum_a3 += a3;
    if (!(a > 0)) ++m.flipped;
    if (a == 0) {
      if (a3 > 0) degenerate = true;
      continue;
    }
    Vec3 ss = (q1 * (t2 - t3) + q2 * (t3 - t1) + q3 * (t1 - t2)) / (2 * a);
    Vec3 st = (q1 * (s3 - s2) + q2 * (s1 - s3) + q3 * (s2 - s1)) / (2 * a);
    double sa = dot(ss, ss), sb = dot(ss, st), sc = dot(st, st);
    sum_l2 += a3 * (sa + sc) / 2;
    sum_auv += std::abs(a);
    max_gamma = std::max(max_gamma, std::sqrt(((sa + sc) + std::sqrt((sa - sc) * (sa - sc) + 4 * sb * sb)) / 2));
  }
  if (degenerate || !(sum_a3 > 0) || !(sum_auv > 0)) {
    m.l2 = m.linf = std::numeric_limits<double>::infinity();
    m.efficiency = 0;
    return m;
  }
  // Scaling uv by k with k² = Σ A3d / Σ Auv multiplies a + c by Σ Auv / Σ A3d.
  const double norm = sum_auv / sum_a3;
  m.l2 = std::sqrt(sum_l2 / sum_a3 * norm);
  m.linf = max_gamma * std::sqrt(norm);
  m.efficiency = 1 / (m.l2 * m.l2);
  return m;
}

AtlasMetrics measureAtlas(const Mesh& mesh, const Atlas& atlas) {
  AtlasMetrics am;
  std::vector<Vec3> pos;
  std::vector<Vec2> uv;
  std::vector<Face> faces;
  for (const ChartParam& cp : atlas.charts) {
    uint32_t base = static_cast<uint32_t>(pos.size());
    for (uint32_t v : cp.vertices) pos.push_back(mesh.positions[v]);
    uv.insert(uv.end(), cp.uv.begin(), cp.uv.end());
    for (const Face& f : cp.faces) faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    am.boundary_overlaps += countBoundaryOverlaps(cp.uv, cp.faces);
    am.repairs += cp.repaired;
  }
  StretchMetrics sm = measureStretch(pos, uv, faces);
  am.l2 = sm.l2;
  am.linf = sm.linf;
  am.efficiency = sm.efficiency;
  am.flipped = sm.flipped;
  return am;
}

}  // namespace mcgim
