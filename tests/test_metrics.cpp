// Closest-point BVH and surface metrics (§5 PSNR): exactness against brute force and an independent
// Metro-style measurement (stratified sampling, uniform-grid search, a different point–triangle distance).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "bvh.h"
#include "metrics.h"
#include "parallel.h"
#include "procedural.h"

namespace mcgim {
namespace {

double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

Box3 boundsOf(const Mesh& m) {
  Box3 b;
  for (Vec3 p : m.positions) b.add(p);
  return b;
}

// Point–segment and point–triangle distances built differently from closestPointOnTriangle: project on the
// plane, keep the projection when its barycentrics are all non-negative, else the nearest edge point.
double segmentDistance2(Vec3 p, Vec3 a, Vec3 b) {
  Vec3 ab = b - a;
  double l2 = length2(ab);
  double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return length2(p - (a + ab * t));
}
double triangleDistance2(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  Vec3 n = cross(b - a, c - a);
  double n2 = length2(n);
  if (n2 > 0) {
    double h = dot(p - a, n) / n2;
    Vec3 q = p - n * h;
    double wa = dot(cross(c - b, q - b), n), wb = dot(cross(a - c, q - c), n), wc = dot(cross(b - a, q - a), n);
    if (wa >= 0 && wb >= 0 && wc >= 0) return h * h * n2;
  }
  return std::min({segmentDistance2(p, a, b), segmentDistance2(p, b, c), segmentDistance2(p, c, a)});
}

double bruteForceDistance2(const Mesh& m, Vec3 p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Face& f : m.faces)
    best = std::min(best, triangleDistance2(p, m.positions[f[0]], m.positions[f[1]], m.positions[f[2]]));
  return best;
}

// A randomly jittered icosphere: irregular triangles of mixed sizes and orientations.
Mesh jitteredSphere(int subdivisions, double amount, uint64_t seed) {
  Mesh m = makeIcosphere(subdivisions);
  std::mt19937_64 rng(seed);
  for (Vec3& p : m.positions) p = p * (1 + amount * (2 * uniform01(rng) - 1));
  return m;
}

// Independent Metro-style one-sided RMS distance: every face split into k² similar sub-triangles (k from
// its area, ~`target` samples in all), each integrated by the edge-midpoint rule (exact for quadratics,
// as d² is where the distance is linear across a face); distances found in a uniform grid of triangle
// buckets, searched in growing cubes of cells until the cube bounds the best.
class GridDistance {
 public:
  explicit GridDistance(const Mesh& m) : mesh_(m) {
    box_ = boundsOf(m);
    double area = 0;
    for (const Face& f : m.faces)
      area += 0.5 * length(cross(m.positions[f[1]] - m.positions[f[0]], m.positions[f[2]] - m.positions[f[0]]));
    cell_ = 2 * std::sqrt(area / double(m.faces.size()));
    for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, int(std::ceil(box_.extent()[k] / cell_)));
    cells_.resize(size_t(dims_[0]) * dims_[1] * dims_[2]);
    for (uint32_t f = 0; f < m.faces.size(); ++f) {
      Box3 b;
      for (uint32_t v : m.faces[f]) b.add(m.positions[v]);
      std::array<int, 3> lo = cellOf(b.lo), hi = cellOf(b.hi);
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) cells_[flat(x, y, z)].push_back(f);
    }
  }
  double distance2(Vec3 p) const {
    std::array<int, 3> c = cellOf(p);
    double best = std::numeric_limits<double>::infinity();
    int max_r = std::max({dims_[0], dims_[1], dims_[2]});
    for (int r = 0; r <= max_r; ++r) {
      for (int z = c[2] - r; z <= c[2] + r; ++z)
        for (int y = c[1] - r; y <= c[1] + r; ++y)
          for (int x = c[0] - r; x <= c[0] + r; ++x) {
            if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r) continue;
            if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] || z >= dims_[2]) continue;
            for (uint32_t f : cells_[flat(x, y, z)]) {
              const Face& F = mesh_.faces[f];
              best = std::min(
                  best, triangleDistance2(p, mesh_.positions[F[0]], mesh_.positions[F[1]], mesh_.positions[F[2]]));
            }
          }
      // Everything outside the cube of radius r lies at least r cells away from p's cell boundary.
      double reach = r * cell_;
      if (best <= reach * reach) break;
    }
    return best;
  }

 private:
  std::array<int, 3> cellOf(Vec3 p) const {
    std::array<int, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int((p[k] - box_.lo[k]) / cell_), 0, dims_[k] - 1);
    return c;
  }
  size_t flat(int x, int y, int z) const { return (size_t(z) * dims_[1] + y) * dims_[0] + x; }
  const Mesh& mesh_;
  Box3 box_;
  double cell_ = 1;
  std::array<int, 3> dims_{};
  std::vector<std::vector<uint32_t>> cells_;
};

double metroRms(const Mesh& from, const Mesh& to, size_t target) {
  GridDistance grid(to);
  double area = 0;
  std::vector<double> face_area(from.faces.size());
  for (size_t f = 0; f < from.faces.size(); ++f) {
    const Face& F = from.faces[f];
    face_area[f] =
        0.5 * length(cross(from.positions[F[1]] - from.positions[F[0]], from.positions[F[2]] - from.positions[F[0]]));
    area += face_area[f];
  }
  std::vector<double> sums(from.faces.size(), 0.0);
  parallelChunks(from.faces.size(), 1024, [&](size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      const Face& F = from.faces[f];
      Vec3 a = from.positions[F[0]], b = from.positions[F[1]], c = from.positions[F[2]];
      int k = std::max(1, int(std::lround(std::sqrt(double(target) * face_area[f] / (3 * area)))));
      double w = face_area[f] / double(3 * k * k), sum = 0;
      auto at = [&](double u, double v) { return grid.distance2(a * (1 - u - v) + b * u + c * v); };
      // Sub-triangles of the k×k split in barycentric units of 1/k: upward (i,j),(i+1,j),(i,j+1) for
      // i + j < k, downward (i+1,j),(i,j+1),(i+1,j+1) for i + j < k − 1; weight 1/3 at each edge midpoint.
      for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j) {
          double u = double(i) / k, v = double(j) / k, h = 0.5 / k;
          sum += w * (at(u + h, v) + at(u, v + h) + at(u + h, v + h));
          if (i + j < k - 1) sum += w * (at(u + 2 * h, v + h) + at(u + h, v + 2 * h) + at(u + h, v + h));
        }
      sums[f] = sum;
    }
  });
  double total = 0;
  for (double s : sums) total += s;
  return std::sqrt(total / area);
}

TEST(Bvh, ClosestPointOnTriangleMatchesIndependentFormula) {
  std::mt19937_64 rng(7);
  for (int t = 0; t < 20000; ++t) {
    Vec3 v[4];
    for (Vec3& p : v) p = {2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1};
    if (t % 10 == 0) v[2] = v[0] + (v[1] - v[0]) * uniform01(rng);  // collinear
    if (t % 10 == 1) v[1] = v[0];                                   // two corners coincide
    ClosestPoint cp = closestPointOnTriangle(v[3], v[0], v[1], v[2]);
    double expected = triangleDistance2(v[3], v[0], v[1], v[2]);
    ASSERT_NEAR(cp.distance2, expected, 1e-12 * (1 + expected)) << "case " << t;
    ASSERT_GE(cp.u, 0);
    ASSERT_GE(cp.v, 0);
    ASSERT_LE(cp.u + cp.v, 1 + 1e-15);
    Vec3 q = v[0] * (1 - cp.u - cp.v) + v[1] * cp.u + v[2] * cp.v;
    ASSERT_NEAR(length2(v[3] - q), cp.distance2, 1e-12 * (1 + expected));
  }
}

TEST(Bvh, ClosestPointEqualsBruteForceOnRandomQueries) {
  Mesh m = jitteredSphere(4, 0.2, 3);  // 5,120 irregular faces
  Bvh bvh = buildBvh(m.positions, m.faces);
  double diag = boundsOf(m).diagonal();
  std::mt19937_64 rng(11);
  std::vector<Vec3> queries;
  for (int i = 0; i < 3000; ++i) {
    // Near the surface, inside, and far outside.
    double r = i % 3 == 0 ? 1 + 0.02 * (2 * uniform01(rng) - 1) : (i % 3 == 1 ? 0.5 * uniform01(rng) : 3.0);
    Vec3 d = normalize({2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1});
    queries.push_back(d * r);
  }
  std::vector<ClosestPoint> got = closestPoints(bvh, queries);
  for (size_t i = 0; i < queries.size(); ++i) {
    double expected = bruteForceDistance2(m, queries[i]);
    ASSERT_NEAR(got[i].distance2, expected, 1e-12 * diag * diag) << "query " << i;
    const Face& f = m.faces[got[i].face];
    Vec3 q =
        m.positions[f[0]] * (1 - got[i].u - got[i].v) + m.positions[f[1]] * got[i].u + m.positions[f[2]] * got[i].v;
    ASSERT_NEAR(length(q - got[i].point), 0, 1e-12 * diag);
    // A hint, even a far one, changes nothing but speed.
    ClosestPoint hinted = closestPointHinted(bvh, queries[i], uint32_t(i % m.faces.size()));
    ASSERT_EQ(hinted.distance2, got[i].distance2);
  }
}

// §4.6 refits one tree as the samples move: after moving every vertex and flipping triangles (other vertices,
// same count), the refit tree answers exactly like brute force, hinted or not; a different face count is refused.
TEST(Bvh, RefitTreeOverMovedAndFlippedTrianglesStaysExact) {
  Mesh m = jitteredSphere(4, 0.2, 3);
  Bvh bvh = buildBvh(m.positions, m.faces);
  const double diag = boundsOf(m).diagonal();
  std::mt19937_64 rng(5);
  for (Vec3& p : m.positions) p = p * (1 + 0.3 * (2 * uniform01(rng) - 1)) + Vec3{0.1, -0.2, 0.05};
  for (size_t f = 0; f < m.faces.size(); f += 7) std::swap(m.faces[f][0], m.faces[(f * 31 + 3) % m.faces.size()][1]);
  ASSERT_TRUE(refitBvh(bvh, m.positions, m.faces));
  for (int i = 0; i < 2000; ++i) {
    const double r = i % 2 ? 1 + 0.1 * (2 * uniform01(rng) - 1) : 2.5 * uniform01(rng);
    const Vec3 q = normalize({2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1}) * r;
    const ClosestPoint got = closestPoint(bvh, q);
    ASSERT_NEAR(got.distance2, bruteForceDistance2(m, q), 1e-12 * diag * diag) << "query " << i;
    // A hint changes nothing but speed on the refit tree too.
    ASSERT_EQ(closestPointHinted(bvh, q, uint32_t((i * 37) % m.faces.size())).distance2, got.distance2);
  }
  std::vector<Face> fewer(m.faces.begin(), m.faces.end() - 1);
  const Vec3 lo = bvh.nodes[0].low();
  EXPECT_FALSE(refitBvh(bvh, m.positions, fewer));
  EXPECT_EQ(bvh.nodes[0].low().x, lo.x);
}

// The grouped query answers every query as brute force does, whatever its hint (its closest face, a face far
// away, none) and whether the queries come in a coherent (Morton) order of near points, with far ones among them,
// or shuffled; each result's face and barycentrics give back its point.
TEST(Bvh, GroupedHintedQueriesEqualBruteForceForAnyHintsAndOrder) {
  Mesh m = jitteredSphere(4, 0.2, 3);
  Bvh bvh = buildBvh(m.positions, m.faces);
  const double diag = boundsOf(m).diagonal();
  std::mt19937_64 rng(23);
  std::vector<Vec3> queries;
  for (int i = 0; i < 4000; ++i) {
    const double r = i % 50 == 0 ? 3.0 : (i % 50 == 1 ? 0.3 * uniform01(rng) : 1 + 0.01 * (2 * uniform01(rng) - 1));
    queries.push_back(normalize({2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1}) * r);
  }
  const std::vector<ClosestPoint> exact = closestPoints(bvh, queries);
  for (bool coherent : {true, false}) {
    std::vector<uint32_t> order(queries.size());
    std::iota(order.begin(), order.end(), 0u);
    if (coherent) order = mortonOrder(queries);
    std::vector<Vec3> q(queries.size());
    std::vector<uint32_t> hints(queries.size());
    for (size_t k = 0; k < order.size(); ++k) {
      q[k] = queries[order[k]];
      hints[k] = k % 3 == 0 ? exact[order[k]].face : k % 3 == 1 ? uint32_t((k * 97) % m.faces.size()) : Topology::kNone;
    }
    std::vector<ClosestPoint> got(q.size());
    closestPointsHinted(bvh, q.data(), hints.data(), q.size(), got.data());
    for (size_t k = 0; k < q.size(); ++k) {
      ASSERT_NEAR(got[k].distance2, bruteForceDistance2(m, q[k]), 1e-12 * diag * diag)
          << "query " << k << (coherent ? " (coherent)" : " (shuffled)");
      ASSERT_EQ(got[k].distance2, exact[order[k]].distance2) << "query " << k;
      const Face& f = m.faces[got[k].face];
      const Vec3 p =
          m.positions[f[0]] * (1 - got[k].u - got[k].v) + m.positions[f[1]] * got[k].u + m.positions[f[2]] * got[k].v;
      ASSERT_NEAR(length(p - got[k].point), 0, 1e-12 * diag);
    }
  }
  std::vector<ClosestPoint> none(1);
  const uint32_t no_hint = Topology::kNone;
  closestPointsHinted(buildBvh({}, {}), queries.data(), &no_hint, 1, none.data());
  EXPECT_EQ(none[0].face, Topology::kNone);
}

TEST(Bvh, EmptySoupFindsNothing) {
  Bvh bvh = buildBvh({}, {});
  EXPECT_TRUE(bvh.empty());
  EXPECT_EQ(closestPoint(bvh, {0, 0, 0}).face, Topology::kNone);
}

// mortonOrder is a permutation (every index once, deterministic) along which consecutive points are close: on
// random points in a box, more than ten times closer than in the input order (measured: 17 times).
TEST(Bvh, MortonOrderIsAPermutationOfSpatialNeighbours) {
  std::mt19937_64 rng(5);
  std::vector<Vec3> points(20000);
  for (Vec3& p : points) p = {uniform01(rng), 2 * uniform01(rng), 0.5 * uniform01(rng)};
  const std::vector<uint32_t> order = mortonOrder(points);
  ASSERT_EQ(order.size(), points.size());
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  EXPECT_EQ(mortonOrder(points), order);
  double input = 0, morton = 0;
  for (size_t i = 1; i < points.size(); ++i) {
    input += length(points[i] - points[i - 1]);
    morton += length(points[order[i]] - points[order[i - 1]]);
  }
  EXPECT_LT(morton, input / 10) << "mean step " << morton / double(points.size()) << " against "
                                << input / double(points.size());
  EXPECT_TRUE(mortonOrder({}).empty());
}

TEST(Bvh, TrianglesWithIdenticalCentroidsStillBuild) {
  // Many coincident triangles force the median fallback of the SAH build.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int i = 0; i < 100; ++i) m.faces.push_back({0, 1, 2});
  Bvh bvh = buildBvh(m.positions, m.faces);
  ClosestPoint cp = closestPoint(bvh, {0.25, 0.25, 2});
  EXPECT_NEAR(cp.distance2, 4, 1e-12);
}

TEST(Metrics, SurfaceAgainstItselfHasInfinitePsnr) {
  Mesh m = jitteredSphere(4, 0.1, 5);
  CompareOptions o;
  o.samples = 100000;
  DistanceReport r = compareSurfaces(m, {}, m, {}, o);
  EXPECT_EQ(r.samples, o.samples);
  EXPECT_EQ(r.rms_ref_to_approx, 0);
  EXPECT_EQ(r.rms_approx_to_ref, 0);
  EXPECT_EQ(r.max_ref_to_approx, 0);
  EXPECT_TRUE(std::isinf(r.geometry_psnr) && r.geometry_psnr > 0);
  EXPECT_TRUE(std::isinf(r.normal_psnr) && r.normal_psnr > 0);
  EXPECT_TRUE(std::isinf(r.shading_normal_psnr) && r.shading_normal_psnr > 0);
}

TEST(Metrics, SphereAgainstScaledSphereMatchesAnalyticDistance) {
  // Level 5: faces lie within 1 - cos(edge/√3) ≈ 2e-4 of the unit sphere, so every distance is (s−1)·r
  // to within ~3e-4 relative; we allow 0.5%.
  Mesh sphere = makeIcosphere(5);
  for (double s : {1.01, 0.995}) {
    Mesh scaled = sphere;
    for (Vec3& p : scaled.positions) p = p * s;
    CompareOptions o;
    o.samples = 200000;
    DistanceReport r = compareSurfaces(sphere, {}, scaled, {}, o);
    double expected = std::abs(s - 1);
    EXPECT_NEAR(r.rms_ref_to_approx, expected, 0.005 * expected) << s;
    EXPECT_NEAR(r.rms_approx_to_ref, expected, 0.005 * expected) << s;
    EXPECT_NEAR(r.max_ref_to_approx, expected, 0.005 * expected) << s;
    EXPECT_NEAR(r.geometry_psnr, 20 * std::log10(r.diagonal / expected), 0.05) << s;
    EXPECT_NEAR(r.diagonal, boundsOf(sphere).diagonal(), 1e-12);
  }
}

TEST(Metrics, DeterministicForSeedAndSensitiveToIt) {
  Mesh a = jitteredSphere(3, 0.05, 1), b = jitteredSphere(3, 0.05, 2);
  CompareOptions o;
  o.samples = 50000;
  DistanceReport r1 = compareSurfaces(a, {}, b, {}, o), r2 = compareSurfaces(a, {}, b, {}, o);
  EXPECT_EQ(r1.rms_ref_to_approx, r2.rms_ref_to_approx);
  EXPECT_EQ(r1.normal_rms_approx_to_ref, r2.normal_rms_approx_to_ref);
  o.seed = 2;
  DistanceReport r3 = compareSurfaces(a, {}, b, {}, o);
  EXPECT_NE(r1.rms_ref_to_approx, r3.rms_ref_to_approx);
  EXPECT_NEAR(r1.geometry_psnr, r3.geometry_psnr, 0.1);  // a different seed, the same measurement
}

// The closest point of `m` to p by brute force, with the barycentrics (u, v) of its face (Cramer's rule on the
// plane of the face, from the point triangleDistance2's construction finds).
struct BruteClosest {
  uint32_t face = 0;
  double u = 0, v = 0;
};
BruteClosest bruteForceClosest(const Mesh& m, Vec3 p) {
  BruteClosest best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (uint32_t f = 0; f < m.faces.size(); ++f) {
    const Vec3 a = m.positions[m.faces[f][0]], b = m.positions[m.faces[f][1]], c = m.positions[m.faces[f][2]];
    const double d2 = triangleDistance2(p, a, b, c);
    if (d2 >= best_d2) continue;
    best_d2 = d2;
    best.face = f;
    // The nearest point: the plane projection when inside, else the nearest point on the nearest edge.
    const Vec3 n = cross(b - a, c - a);
    Vec3 q = p - n * (dot(p - a, n) / length2(n));
    const double wa = dot(cross(c - b, q - b), n), wb = dot(cross(a - c, q - c), n), wc = dot(cross(b - a, q - a), n);
    if (!(wa >= 0 && wb >= 0 && wc >= 0)) {
      double e = std::numeric_limits<double>::infinity();
      for (auto [s, t] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
        const double l2 = length2(t - s), k = std::clamp(dot(p - s, t - s) / l2, 0.0, 1.0);
        const Vec3 r = s + (t - s) * k;
        if (length2(p - r) < e) e = length2(p - r), q = r;
      }
    }
    const Vec3 e1 = b - a, e2 = c - a, w = q - a;
    const double d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2), det = d11 * d22 - d12 * d12;
    best.u = (d22 * dot(w, e1) - d12 * dot(w, e2)) / det;
    best.v = (d11 * dot(w, e2) - d12 * dot(w, e1)) / det;
  }
  return best;
}

// Angle-weighted vertex normals computed apart from angleWeightedNormals (angles by atan2).
std::vector<Vec3> angleNormalsByAtan2(const Mesh& m) {
  std::vector<Vec3> n(m.positions.size());
  for (const Face& f : m.faces) {
    const Vec3 fn = normalize(cross(m.positions[f[1]] - m.positions[f[0]], m.positions[f[2]] - m.positions[f[0]]));
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = m.positions[f[(k + 1) % 3]] - m.positions[f[k]],
                 e2 = m.positions[f[(k + 2) % 3]] - m.positions[f[k]];
      n[f[k]] += fn * std::atan2(length(cross(e1, e2)), dot(e1, e2));
    }
  }
  for (Vec3& v : n) v = normalize(v);
  return n;
}

// normal_psnr is MeshDistance's figure: each mesh's angle-weighted normals (whatever normals are given),
// interpolated linearly at the sample and at its closest point, the RMS over both directions' samples
// together; shading_normal_psnr interpolates the given normals, renormalizes them and takes the worse
// direction. Checked against a brute-force evaluation on the same samples (one chunk of the sampler).
TEST(Metrics, NormalPsnrIsMeshDistancesDefinitionAndShadingUsesTheGivenNormals) {
  const Mesh a = jitteredSphere(2, 0.08, 1), b = jitteredSphere(2, 0.08, 2);
  const std::vector<Vec3> a_shading = vertexNormals(a), b_shading = vertexNormals(b);
  CompareOptions o;
  o.samples = 8000;
  o.seed = 7;
  const DistanceReport r = compareSurfaces(a, a_shading, b, b_shading, o);
  const std::vector<Vec3> a_angle = angleNormalsByAtan2(a), b_angle = angleNormalsByAtan2(b);
  const auto lerp = [](const std::vector<Vec3>& n, const Face& f, double u, double v) {
    return n[f[0]] * (1 - u - v) + n[f[1]] * u + n[f[2]] * v;
  };
  double linear[2] = {0, 0}, shading[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    const Mesh &from = side ? b : a, &to = side ? a : b;
    const std::vector<Vec3>&fa = side ? b_angle : a_angle, &ta = side ? a_angle : b_angle;
    const std::vector<Vec3>&fs = side ? b_shading : a_shading, &ts = side ? a_shading : b_shading;
    for (const SurfacePoint& sp :
         sampleSurface(from, areaTable(from), o.samples, mixSeed(mixSeed(o.seed, side + 1), 0))) {
      const BruteClosest cp = bruteForceClosest(to, surfacePosition(from, sp));
      const Face &f = from.faces[sp.face], &g = to.faces[cp.face];
      linear[side] += length2(lerp(fa, f, sp.u, sp.v) - lerp(ta, g, cp.u, cp.v));
      shading[side] += length2(normalize(lerp(fs, f, sp.u, sp.v)) - normalize(lerp(ts, g, cp.u, cp.v)));
    }
  }
  const double n = double(o.samples);
  EXPECT_NEAR(r.normal_rms_ref_to_approx, std::sqrt(linear[0] / n), 1e-9);
  EXPECT_NEAR(r.normal_rms_approx_to_ref, std::sqrt(linear[1] / n), 1e-9);
  EXPECT_NEAR(r.normal_psnr, 20 * std::log10(2 / std::sqrt((linear[0] + linear[1]) / (2 * n))), 1e-6);
  EXPECT_NEAR(r.shading_normal_psnr, 20 * std::log10(2 / std::sqrt(std::max(shading[0], shading[1]) / n)), 1e-6);
  // The two weightings differ on these irregular triangles, so the test tells them apart.
  EXPECT_GT(std::abs(r.normal_psnr - r.shading_normal_psnr), 0.1);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.flipped_components, 0u);
}

Mesh reversed(Mesh m, size_t first_face = 0, size_t end_face = SIZE_MAX) {
  for (size_t f = first_face; f < std::min(end_face, m.faces.size()); ++f) std::swap(m.faces[f][1], m.faces[f][2]);
  return m;
}

// Two surfaces that agree in geometry agree in their normal figures however each connected component of the
// approximation is wound: the approximation is oriented per component to agree with the reference. Checked
// on a copy wholly reversed, one with one of its two components reversed, one with holes, and on components
// that touch only at equal vertex positions (unwelded, like an MCGIM's charts).
TEST(Metrics, NormalPsnrOrientsEachComponentOfTheApproximationAsTheReference) {
  const auto twoSpheres = [](uint64_t seed) {
    Mesh m = jitteredSphere(3, 0.03, seed), other = jitteredSphere(3, 0.03, seed + 10);
    const uint32_t offset = uint32_t(m.positions.size());
    for (Vec3 p : other.positions) m.positions.push_back(p + Vec3{3, 0, 0});
    for (Face f : other.faces) m.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
    return m;
  };
  const Mesh reference = twoSpheres(1), approx = twoSpheres(2);
  const size_t half = approx.faces.size() / 2;
  Mesh holed = approx;
  holed.faces.erase(holed.faces.begin() + half + 7);
  holed.faces.erase(holed.faces.begin() + 3);
  holed.faces.erase(holed.faces.begin() + 1);
  CompareOptions o;
  o.samples = 100000;
  const DistanceReport as_is = compareSurfaces(reference, {}, approx, {}, o);
  const DistanceReport holed_as_is = compareSurfaces(reference, {}, holed, {}, o);
  ASSERT_GT(as_is.normal_psnr, 20);
  EXPECT_EQ(as_is.components, 2u);
  EXPECT_EQ(as_is.flipped_components, 0u);
  struct Case {
    const char* name;
    Mesh mesh;
    const DistanceReport& expected;
    size_t flipped;
  };
  const Case cases[] = {
      {"wholly reversed", reversed(approx), as_is, 2},
      {"one component reversed", reversed(approx, 0, half), as_is, 1},
      {"holed, the other component reversed", reversed(holed, half - 2), holed_as_is, 1},
  };
  for (const Case& c : cases) {
    const DistanceReport r = compareSurfaces(reference, {}, c.mesh, {}, o);
    EXPECT_EQ(r.components, 2u) << c.name;
    EXPECT_EQ(r.flipped_components, c.flipped) << c.name;
    // From the reference's samples (the same points) the figures are the same; from the approximation's, a
    // reversed face puts its samples elsewhere, so they agree to the sampling noise only.
    EXPECT_NEAR(r.normal_rms_ref_to_approx, c.expected.normal_rms_ref_to_approx, 1e-12) << c.name;
    EXPECT_NEAR(r.shading_normal_rms_ref_to_approx, c.expected.shading_normal_rms_ref_to_approx, 1e-12) << c.name;
    EXPECT_NEAR(r.normal_psnr, c.expected.normal_psnr, 0.02) << c.name;
    EXPECT_NEAR(r.shading_normal_psnr, c.expected.shading_normal_psnr, 0.02) << c.name;
    EXPECT_NEAR(r.rms_ref_to_approx, c.expected.rms_ref_to_approx, 1e-15) << c.name;
  }
  // Unwelded: the first sphere's faces each with their own three vertices are still one component.
  Mesh unwelded;
  for (size_t f = 0; f < approx.faces.size(); ++f) {
    Face g;
    for (int k = 0; k < 3; ++k) {
      g[k] = uint32_t(unwelded.positions.size());
      unwelded.positions.push_back(approx.positions[approx.faces[f][k]]);
    }
    unwelded.faces.push_back(g);
  }
  const DistanceReport r = compareSurfaces(reference, {}, reversed(unwelded, 0, half), {}, o);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.flipped_components, 1u);
  EXPECT_GT(r.normal_psnr, 10);  // faceted (each face its own normal), but oriented
}

TEST(Metrics, SurfaceWithoutAreaGivesNaN) {
  Mesh m = makeIcosphere(1), empty;
  DistanceReport r = compareSurfaces(m, {}, empty, {}, {});
  EXPECT_EQ(r.samples, 0u);
  EXPECT_TRUE(std::isnan(r.geometry_psnr));
}

TEST(Metrics, SamplesAreAreaUniform) {
  // Two triangles, one 3× the area of the other: the share of samples follows the area.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {3, 0, 0}, {0, 0, 1}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};  // areas 0.5 and 1.5
  std::vector<SurfacePoint> pts = sampleSurface(m, areaTable(m), 200000, 9);
  size_t first = size_t(std::count_if(pts.begin(), pts.end(), [](const SurfacePoint& p) { return p.face == 0; }));
  EXPECT_NEAR(double(first) / double(pts.size()), 0.25, 0.005);
  // Uniform within the triangle: the mean is the centroid.
  double mu = 0, mv = 0;
  for (const SurfacePoint& p : pts) {
    mu += p.u;
    mv += p.v;
  }
  EXPECT_NEAR(mu / double(pts.size()), 1.0 / 3, 0.005);
  EXPECT_NEAR(mv / double(pts.size()), 1.0 / 3, 0.005);
}

// The horse with every vertex moved along its normal by a known uniform random amount in ±a: the BVH
// figures (1M samples each way) match the independent Metro-style measurement within 0.3 dB.
TEST(Metrics, PerturbedHorseMatchesIndependentMetroMeasurement) {
  Result<Mesh> loaded = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const Mesh& horse = *loaded;
  double diag = boundsOf(horse).diagonal();
  std::vector<Vec3> normals = vertexNormals(horse);
  Mesh moved = horse;
  std::mt19937_64 rng(21);
  double a = 2e-4 * diag;
  for (size_t v = 0; v < moved.positions.size(); ++v) moved.positions[v] += normals[v] * (a * (2 * uniform01(rng) - 1));
  DistanceReport r = compareSurfaces(horse, {}, moved, {}, {});
  EXPECT_EQ(r.samples, 1000000u);
  double metro_ab = metroRms(horse, moved, 300000), metro_ba = metroRms(moved, horse, 300000);
  double metro_psnr = 20 * std::log10(diag / std::max(metro_ab, metro_ba));
  EXPECT_NEAR(r.geometry_psnr, metro_psnr, 0.3);
  EXPECT_NEAR(20 * std::log10(r.rms_ref_to_approx / metro_ab), 0, 0.3);
  EXPECT_NEAR(20 * std::log10(r.rms_approx_to_ref / metro_ba), 0, 0.3);
  // Sanity: vertex offsets uniform in ±a have RMS a/√3, and the surface RMS cannot exceed it by much.
  EXPECT_GT(r.rms_ref_to_approx, 0.1 * a);
  EXPECT_LT(r.rms_ref_to_approx, a);
  EXPECT_LE(r.max_ref_to_approx, a * (1 + 1e-9));
  std::printf("perturbed horse: BVH %.3f dB (rms %.4g / %.4g), Metro-style %.3f dB (rms %.4g / %.4g)\n",
              r.geometry_psnr, r.rms_ref_to_approx, r.rms_approx_to_ref, metro_psnr, metro_ab, metro_ba);
}

}  // namespace
}  // namespace mcgim
