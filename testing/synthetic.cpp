// Synthetic MCGIMs from analytic parametrizations. Positions are computed in double and rounded once; seam
// samples of adjacent charts are computed from the same integer parameters, so they are bitwise equal.
#include "synthetic.h"

#include <numbers>

namespace mcgim {

namespace {

void setSample(GeometryImage& image, int x, int y, Vec3 p, uint32_t chart) {
  const size_t i = image.index(x, y);
  image.position[i] = Float3{float(p.x), float(p.y), float(p.z)};
  image.chart[i] = chart;
}

// Cube face f: outward axis n and in-face axes u, v with cross(u, v) = n, so that the image order
// a, b, c (x right, y up) is counter-clockwise seen from outside.
struct CubeFace {
  Vec3 n, u, v;
};
constexpr CubeFace kCubeFaces[6] = {
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},
    {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}},
};

}  // namespace

GeometryImage syntheticSphere(int n) {
  assert(n >= 2);
  GeometryImage image = makeGeometryImage(3 * n + 2, 2 * n + 1);
  image.chart_count = 6;
  image.source = "synthetic:sphere(" + std::to_string(n) + ")";
  for (int f = 0; f < 6; ++f) {
    const CubeFace& face = kCubeFaces[f];
    const int x0 = (f % 3) * (n + 1), y0 = (f / 3) * (n + 1);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        // Gnomonic projection of the cube face point; exact cube coordinates in {-1, t, 1}.
        const double s = -1.0 + 2.0 * double(i) / double(n - 1);
        const double t = -1.0 + 2.0 * double(j) / double(n - 1);
        setSample(image, x0 + i, y0 + j, normalize(face.n + s * face.u + t * face.v), uint32_t(f));
      }
  }
  return image;
}

GeometryImage syntheticTorus(int nu, int nv, int charts) {
  assert(nu >= 2 && nv >= 2 && charts >= 1);
  constexpr double kR = 1.0, kr = 0.4;
  GeometryImage image = makeGeometryImage(charts * nu + charts - 1, nv);
  image.chart_count = uint32_t(charts);
  image.source =
      "synthetic:torus(" + std::to_string(nu) + "," + std::to_string(nv) + "," + std::to_string(charts) + ")";
  const int major_steps = charts * (nu - 1), minor_steps = nv - 1;
  for (int k = 0; k < charts; ++k)
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        // Global parameter indices, wrapped so that the closing seams repeat the first samples exactly.
        const int gi = (k * (nu - 1) + i) % major_steps;
        const int gj = j % minor_steps;
        const double theta = 2.0 * std::numbers::pi * double(gi) / double(major_steps);
        const double phi = 2.0 * std::numbers::pi * double(gj) / double(minor_steps);
        // x follows theta and y follows phi: d/dtheta x d/dphi points away from the core circle.
        const double ring = kR + kr * std::cos(phi);
        const Vec3 p{ring * std::cos(theta), ring * std::sin(theta), kr * std::sin(phi)};
        setSample(image, k * (nu + 1) + i, j, p, uint32_t(k));
      }
  return image;
}

GeometryImage syntheticHeightField(int n) {
  assert(n >= 2);
  GeometryImage image = makeGeometryImage(n, n);
  image.chart_count = 1;
  image.source = "synthetic:heightfield(" + std::to_string(n) + ")";
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if ((x * 7 + y * 3) % 11 == 0) continue;
      const double u = -1.0 + 2.0 * double(x) / double(n - 1);
      const double v = -1.0 + 2.0 * double(y) / double(n - 1);
      setSample(image, x, y, Vec3{u, v, 0.25 * std::sin(2.0 * u) * std::cos(3.0 * v)}, 0);
    }
  return image;
}

}  // namespace mcgim
