// §5 accuracy metrics: geometry and normal PSNR from area-uniform samples and exact closest points (BVH),
// measured in both directions (Metro-style symmetric RMS distance).
#include "metrics.h"

#include <algorithm>

#include "bvh.h"
#include <random>

namespace mcgim {
namespace {

// Samples are drawn and measured in chunks of this size; each chunk has its own random stream, so the
// result depends on the seed and the sample count only, never on the thread count.
constexpr size_t kChunk = 16384;
// Distances below this fraction of the reference diagonal, and normal differences below this, are the
// rounding of the double closest-point arithmetic (float geometry resolves 6e-8 at best) and count as 0,
// so a surface compared with itself has an infinite PSNR.
constexpr double kDistanceFloor = 1e-12;
constexpr double kNormalFloor = 1e-12;

double uniform(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

struct Side {
  double sum_d2 = 0, max_d = 0, sum_n2 = 0;
};

// Distances and normal differences from `count` area-uniform samples of `from` to the surface `to`.
Side measureSide(const Mesh& from, const std::vector<Vec3>& from_normals, const AreaTable& table,
                 const Mesh& to, const std::vector<Vec3>& to_normals, const Bvh& to_bvh, size_t count,
                 uint64_t seed, double diagonal) {
  double floor2 = (kDistanceFloor * diagonal) * (kDistanceFloor * diagonal);
  size_t chunks = (count + kChunk - 1) / kChunk;
  std::vector<Side> partial(chunks);
  parallelChunks(count, kChunk, 0, [&](size_t begin, size_t end) {
    size_t c = begin / kChunk;
    std::vector<SurfacePoint> points = sampleSurface(from, table, end - begin, mixSeed(seed, c));
    Side s;
    uint32_t hint = Topology::kNone;
    for (const SurfacePoint& sp : points) {
      const Face& f = from.faces[sp.face];
      Vec3 p = surfacePosition(from, sp);
      ClosestPoint cp = closestPointHinted(to_bvh, p, hint);
      hint = cp.face;
      double d2 = cp.distance2 < floor2 ? 0.0 : cp.distance2;
      s.sum_d2 += d2;
      s.max_d = std::max(s.max_d, std::sqrt(d2));
      Vec3 n_from = interpolateNormal(from_normals, f, sp.u, sp.v);
      Vec3 n_to = interpolateNormal(to_normals, to.faces[cp.face], cp.u, cp.v);
      double n2 = length2(n_from - n_to);
      s.sum_n2 += n2 < kNormalFloor * kNormalFloor ? 0.0 : n2;
    }
    partial[c] = s;
  });
  Side total;
  for (const Side& s : partial) {
    total.sum_d2 += s.sum_d2;
    total.max_d = std::max(total.max_d, s.max_d);
    total.sum_n2 += s.sum_n2;
  }
  return total;
}

double psnr(double peak, double d) {
  return d > 0 ? 20 * std::log10(peak / d) : std::numeric_limits<double>::infinity();
}

}  // namespace

Vec3 interpolateNormal(const std::vector<Vec3>& normals, const Face& f, double u, double v) {
  return normalize(normals[f[0]] * (1 - u - v) + normals[f[1]] * u + normals[f[2]] * v);
}

uint64_t mixSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

AreaTable areaTable(const Mesh& mesh) {
  AreaTable t;
  t.cumulative.resize(mesh.faces.size());
  double sum = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& F = mesh.faces[f];
    double a = 0.5 * length(cross(mesh.positions[F[1]] - mesh.positions[F[0]],
                                  mesh.positions[F[2]] - mesh.positions[F[0]]));
    if (a > 0) {
      sum += a;
      t.last_positive = uint32_t(f);
    }
    t.cumulative[f] = sum;
  }
  t.area = sum;
  return t;
}

std::vector<SurfacePoint> sampleSurface(const Mesh& mesh, const AreaTable& table, size_t count, uint64_t seed) {
  std::vector<SurfacePoint> out;
  if (!(table.area > 0) || table.cumulative.size() != mesh.faces.size()) return out;
  std::mt19937_64 rng(seed);
  std::vector<double> pick(count);
  for (double& r : pick) r = uniform(rng) * table.area;
  std::sort(pick.begin(), pick.end());
  out.resize(count);
  auto it = table.cumulative.begin();
  for (size_t i = 0; i < count; ++i) {
    it = std::upper_bound(it, table.cumulative.end(), pick[i]);
    uint32_t f = it == table.cumulative.end() ? table.last_positive : uint32_t(it - table.cumulative.begin());
    double s = std::sqrt(uniform(rng)), r2 = uniform(rng);
    out[i] = {f, s * (1 - r2), s * r2};
  }
  return out;
}

Vec3 surfacePosition(const Mesh& mesh, const SurfacePoint& p) {
  const Face& f = mesh.faces[p.face];
  return mesh.positions[f[0]] * (1 - p.u - p.v) + mesh.positions[f[1]] * p.u + mesh.positions[f[2]] * p.v;
}

DistanceReport compareSurfaces(const Mesh& reference, const std::vector<Vec3>& reference_normals,
                               const Mesh& approx, const std::vector<Vec3>& approx_normals,
                               const CompareOptions& options) {
  DistanceReport r;
  Box3 box;
  for (const Face& f : reference.faces)
    for (uint32_t v : f) box.add(reference.positions[v]);
  r.diagonal = box.diagonal();
  AreaTable ref_table = areaTable(reference), approx_table = areaTable(approx);
  if (!(ref_table.area > 0) || !(approx_table.area > 0) || options.samples == 0) {
    double nan = std::numeric_limits<double>::quiet_NaN();
    r.rms_ref_to_approx = r.rms_approx_to_ref = r.max_ref_to_approx = r.max_approx_to_ref = nan;
    r.normal_rms_ref_to_approx = r.normal_rms_approx_to_ref = r.geometry_psnr = r.normal_psnr = nan;
    return r;
  }
  std::vector<Vec3> ref_n = reference_normals.size() == reference.positions.size()
                                ? reference_normals
                                : vertexNormals(reference);
  std::vector<Vec3> approx_n =
      approx_normals.size() == approx.positions.size() ? approx_normals : vertexNormals(approx);
  Bvh ref_bvh = buildBvh(reference.positions, reference.faces);
  Bvh approx_bvh = buildBvh(approx.positions, approx.faces);
  size_t n = options.samples;
  Side ab = measureSide(reference, ref_n, ref_table, approx, approx_n, approx_bvh, n, mixSeed(options.seed, 1),
                      r.diagonal);
  Side ba = measureSide(approx, approx_n, approx_table, reference, ref_n, ref_bvh, n, mixSeed(options.seed, 2),
                      r.diagonal);
  r.samples = n;
  r.rms_ref_to_approx = std::sqrt(ab.sum_d2 / double(n));
  r.rms_approx_to_ref = std::sqrt(ba.sum_d2 / double(n));
  r.max_ref_to_approx = ab.max_d;
  r.max_approx_to_ref = ba.max_d;
  r.normal_rms_ref_to_approx = std::sqrt(ab.sum_n2 / double(n));
  r.normal_rms_approx_to_ref = std::sqrt(ba.sum_n2 / double(n));
  r.geometry_psnr = psnr(r.diagonal, std::max(r.rms_ref_to_approx, r.rms_approx_to_ref));
  r.normal_psnr = psnr(2.0, std::max(r.normal_rms_ref_to_approx, r.normal_rms_approx_to_ref));
  return r;
}

}  // namespace mcgim
