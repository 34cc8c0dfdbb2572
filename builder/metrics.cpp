// §5 accuracy metrics: geometry and normal PSNR from area-uniform samples and exact closest points (BVH),
// measured in both directions (Metro-style symmetric RMS distance).
#include "metrics.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <tuple>
#include <unordered_map>

#include "bvh.h"
#include "parallel.h"
#include "union_find.h"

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
  double sum_d2 = 0, max_d = 0;
};

// Per component of the approximation: the orientation vote and the squared normal differences of the samples
// that fall on it, as given and with its normals negated, linear and renormalized.
struct NormalSums {
  double vote = 0, linear[2] = {0, 0}, shading[2] = {0, 0};
  void add(const NormalSums& o) {
    vote += o.vote;
    for (int k = 0; k < 2; ++k) linear[k] += o.linear[k], shading[k] += o.shading[k];
  }
};

double floored(double n2) { return n2 < kNormalFloor * kNormalFloor ? 0.0 : n2; }

// Per vertex of a surface: the normals of normal_psnr (angle-weighted) and of shading_normal_psnr.
struct SurfaceNormals {
  std::vector<Vec3> geometric, shading;
};

// Distances and normal differences from `count` area-uniform samples of `from` to the surface `to`; `normals`
// receives the normal sums per component of the approximation (`from` when from_is_approx, else `to`).

Side measureSide(const Mesh& from, const SurfaceNormals& from_normals, const AreaTable& table, const Mesh& to,
                 const SurfaceNormals& to_normals, const Bvh& to_bvh, size_t count, uint64_t seed, double diagonal,
                 const std::vector<uint32_t>& approx_component, bool from_is_approx, std::vector<NormalSums>& normals) {
  double floor2 = (kDistanceFloor * diagonal) * (kDistanceFloor * diagonal);
  size_t chunks = (count + kChunk - 1) / kChunk;
  std::vector<Side> partial(chunks);
  std::vector<std::unordered_map<uint32_t, NormalSums>> partial_normals(chunks);
  parallelChunks(count, kChunk, [&](size_t begin, size_t end) {
    size_t c = begin / kChunk;
    std::vector<SurfacePoint> points = sampleSurface(from, table, end - begin, mixSeed(seed, c));
    Side s;
    std::unordered_map<uint32_t, NormalSums>& sums = partial_normals[c];
    uint32_t last_component = Topology::kNone;
    NormalSums* n = nullptr;  // the sums of last_component (samples come in face order: it rarely changes)
    std::vector<Vec3> positions(points.size());
    for (size_t i = 0; i < points.size(); ++i) positions[i] = surfacePosition(from, points[i]);
    std::vector<ClosestPoint> closest(points.size());
    closestPointsHinted(to_bvh, positions.data(), nullptr, points.size(), closest.data());
    for (size_t i = 0; i < points.size(); ++i) {
      const SurfacePoint& sp = points[i];
      const Face& f = from.faces[sp.face];
      const ClosestPoint& cp = closest[i];
      double d2 = cp.distance2 < floor2 ? 0.0 : cp.distance2;
      s.sum_d2 += d2;
      s.max_d = std::max(s.max_d, std::sqrt(d2));
      const Face& g = to.faces[cp.face];
      const Vec3 n_from = interpolateNormalLinear(from_normals.geometric, f, sp.u, sp.v);
      const Vec3 n_to = interpolateNormalLinear(to_normals.geometric, g, cp.u, cp.v);
      const Vec3 u_from = interpolateNormal(from_normals.shading, f, sp.u, sp.v);
      const Vec3 u_to = interpolateNormal(to_normals.shading, g, cp.u, cp.v);
      const uint32_t component = approx_component[from_is_approx ? sp.face : cp.face];
      if (component != last_component) n = &sums[last_component = component];
      n->vote += dot(n_from, n_to);
      n->linear[0] += floored(length2(n_from - n_to));
      n->linear[1] += floored(length2(n_from + n_to));
      n->shading[0] += floored(length2(u_from - u_to));
      n->shading[1] += floored(length2(u_from + u_to));
    }
    partial[c] = s;
  });
  Side total;
  for (size_t c = 0; c < chunks; ++c) {
    total.sum_d2 += partial[c].sum_d2;
    total.max_d = std::max(total.max_d, partial[c].max_d);
    for (const auto& [component, sums] : partial_normals[c]) normals[component].add(sums);
  }
  return total;
}

// Per face of `mesh`: its connected component (faces sharing a vertex or a vertex position), numbered from 0 in
// the order of the faces; `count` receives the number of components.
std::vector<uint32_t> faceComponents(const Mesh& mesh, size_t& count) {
  UnionFind uf(mesh.positions.size());
  for (const Face& f : mesh.faces) uf.unite(f[0], f[1]), uf.unite(f[0], f[2]);
  std::vector<uint32_t> order(mesh.positions.size());
  std::iota(order.begin(), order.end(), 0u);
  const auto less = [&](uint32_t a, uint32_t b) {
    const Vec3 &p = mesh.positions[a], &q = mesh.positions[b];
    return std::tie(p.x, p.y, p.z, a) < std::tie(q.x, q.y, q.z, b);
  };
  std::sort(order.begin(), order.end(), less);
  for (size_t i = 1; i < order.size(); ++i)
    if (mesh.positions[order[i]] == mesh.positions[order[i - 1]]) uf.unite(order[i], order[i - 1]);
  std::vector<uint32_t> label(mesh.positions.size(), Topology::kNone), component(mesh.faces.size());
  count = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    uint32_t& l = label[uf.find(mesh.faces[f][0])];
    if (l == Topology::kNone) l = uint32_t(count++);
    component[f] = l;
  }
  return component;
}

double psnr(double peak, double d) {
  return d > 0 ? 20 * std::log10(peak / d) : std::numeric_limits<double>::infinity();
}

}  // namespace

Vec3 interpolateNormalLinear(const std::vector<Vec3>& normals, const Face& f, double u, double v) {
  return normals[f[0]] * (1 - u - v) + normals[f[1]] * u + normals[f[2]] * v;
}

Vec3 interpolateNormal(const std::vector<Vec3>& normals, const Face& f, double u, double v) {
  return normalize(interpolateNormalLinear(normals, f, u, v));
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
    double a =
        0.5 * length(cross(mesh.positions[F[1]] - mesh.positions[F[0]], mesh.positions[F[2]] - mesh.positions[F[0]]));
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
  tbb::parallel_sort(pick.begin(), pick.end());  // equal values are interchangeable: one result for any thread count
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

DistanceReport compareSurfaces(const Mesh& reference, const std::vector<Vec3>& reference_normals, const Mesh& approx,
                               const std::vector<Vec3>& approx_normals, const CompareOptions& options) {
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
    r.shading_normal_rms_ref_to_approx = r.shading_normal_rms_approx_to_ref = r.shading_normal_psnr = nan;
    return r;
  }
  SurfaceNormals ref_n, approx_n;
  ref_n.geometric = angleWeightedNormals(reference);
  approx_n.geometric = angleWeightedNormals(approx);
  ref_n.shading = reference_normals.size() == reference.positions.size() ? reference_normals : ref_n.geometric;
  approx_n.shading = approx_normals.size() == approx.positions.size() ? approx_normals : approx_n.geometric;
  std::vector<uint32_t> component = faceComponents(approx, r.components);
  Bvh ref_bvh = buildBvh(reference.positions, reference.faces);
  Bvh approx_bvh = buildBvh(approx.positions, approx.faces);
  size_t n = options.samples;
  std::vector<NormalSums> normals_ab(r.components), normals_ba(r.components);
  Side ab = measureSide(reference, ref_n, ref_table, approx, approx_n, approx_bvh, n, mixSeed(options.seed, 1),
                        r.diagonal, component, false, normals_ab);
  Side ba = measureSide(approx, approx_n, approx_table, reference, ref_n, ref_bvh, n, mixSeed(options.seed, 2),
                        r.diagonal, component, true, normals_ba);
  double linear_ab = 0, linear_ba = 0, shading_ab = 0, shading_ba = 0;
  for (size_t c = 0; c < r.components; ++c) {
    const int flip = normals_ab[c].vote + normals_ba[c].vote < 0 ? 1 : 0;
    r.flipped_components += size_t(flip);
    linear_ab += normals_ab[c].linear[flip];
    linear_ba += normals_ba[c].linear[flip];
    shading_ab += normals_ab[c].shading[flip];
    shading_ba += normals_ba[c].shading[flip];
  }
  r.samples = n;
  r.rms_ref_to_approx = std::sqrt(ab.sum_d2 / double(n));
  r.rms_approx_to_ref = std::sqrt(ba.sum_d2 / double(n));
  r.max_ref_to_approx = ab.max_d;
  r.max_approx_to_ref = ba.max_d;
  r.normal_rms_ref_to_approx = std::sqrt(linear_ab / double(n));
  r.normal_rms_approx_to_ref = std::sqrt(linear_ba / double(n));
  r.shading_normal_rms_ref_to_approx = std::sqrt(shading_ab / double(n));
  r.shading_normal_rms_approx_to_ref = std::sqrt(shading_ba / double(n));
  r.geometry_psnr = psnr(r.diagonal, std::max(r.rms_ref_to_approx, r.rms_approx_to_ref));
  r.normal_psnr = psnr(2.0, std::sqrt((linear_ab + linear_ba) / double(2 * n)));
  r.shading_normal_psnr = psnr(2.0, std::max(r.shading_normal_rms_ref_to_approx, r.shading_normal_rms_approx_to_ref));
  return r;
}

}  // namespace mcgim
