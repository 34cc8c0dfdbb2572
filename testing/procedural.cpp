// Procedural meshes of known topology for tests (procedural.h).
#include "procedural.h"

#include <algorithm>
#include <numbers>

namespace mcgim {
namespace {

// Flips every face whose geometric normal points against outward(centroid): generators state the outside
// once instead of hand-ordering every corner.
template <class Outward>
void orientFaces(Mesh& mesh, Outward outward) {
  for (Face& f : mesh.faces) {
    Vec3 a = mesh.positions[f[0]], b = mesh.positions[f[1]], c = mesh.positions[f[2]];
    Vec3 n = cross(b - a, c - a);
    if (dot(n, outward((a + b + c) / 3.0)) < 0) std::swap(f[1], f[2]);
  }
}

void addQuad(Mesh& mesh, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  mesh.faces.push_back({a, b, c});
  mesh.faces.push_back({a, c, d});
}

LoadOptions weldOnly() {
  LoadOptions o;
  o.drop_degenerate = false;
  o.drop_duplicate = false;
  o.make_manifold = false;
  return o;
}

}  // namespace

Mesh makeIcosphere(int subdivisions) {
  subdivisions = std::clamp(subdivisions, 0, 10);
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh mesh;
  for (double s : {-1.0, 1.0})
    for (double t : {-1.0, 1.0}) {
      mesh.positions.push_back(normalize(Vec3{s, t * phi, 0}));
      mesh.positions.push_back(normalize(Vec3{0, s, t * phi}));
      mesh.positions.push_back(normalize(Vec3{t * phi, 0, s}));
    }
  // The 20 faces are the vertex triples at mutual edge distance (2 before normalization).
  const double edge2 = 4.0 / (1.0 + phi * phi);
  auto adjacent = [&](uint32_t i, uint32_t j) {
    return std::abs(length2(mesh.positions[i] - mesh.positions[j]) - edge2) < 1e-9 * edge2;
  };
  for (uint32_t i = 0; i < 12; ++i)
    for (uint32_t j = i + 1; j < 12; ++j)
      for (uint32_t k = j + 1; k < 12; ++k)
        if (adjacent(i, j) && adjacent(j, k) && adjacent(i, k)) mesh.faces.push_back({i, j, k});
  assert(mesh.faces.size() == 20);
  for (int level = 0; level < subdivisions; ++level) {
    // Midpoints normalize(a + b) are bitwise symmetric in a and b, so welding identical positions joins
    // the two copies of every edge midpoint.
    Mesh next;
    next.positions = mesh.positions;
    next.faces.reserve(mesh.faces.size() * 4);
    for (const Face& f : mesh.faces) {
      uint32_t m[3];
      for (int k = 0; k < 3; ++k) {
        m[k] = uint32_t(next.positions.size());
        next.positions.push_back(normalize(mesh.positions[f[k]] + mesh.positions[f[(k + 1) % 3]]));
      }
      next.faces.push_back({f[0], m[0], m[2]});
      next.faces.push_back({m[0], f[1], m[1]});
      next.faces.push_back({m[2], m[1], f[2]});
      next.faces.push_back({m[0], m[1], m[2]});
    }
    mesh = cleanMesh(std::move(next), weldOnly());
  }
  orientFaces(mesh, [](Vec3 c) { return c; });
  mesh.source = "icosphere(" + std::to_string(subdivisions) + ")";
  return mesh;
}

Mesh makeTorus(double R, double r, int nu, int nv) {
  nu = std::max(nu, 3);
  nv = std::max(nv, 3);
  if (!(R > 0)) R = 1;
  if (!(r > 0 && r < R)) r = 0.4 * R;
  Mesh mesh;
  mesh.positions.reserve(size_t(nu) * nv);
  for (int i = 0; i < nu; ++i) {
    double u = 2 * std::numbers::pi * i / nu;
    for (int j = 0; j < nv; ++j) {
      double v = 2 * std::numbers::pi * j / nv;
      double w = R + r * std::cos(v);
      mesh.positions.push_back({w * std::cos(u), w * std::sin(u), r * std::sin(v)});
    }
  }
  auto id = [&](int i, int j) { return uint32_t((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) addQuad(mesh, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  orientFaces(mesh, [R](Vec3 c) {
    Vec3 axis = normalize(Vec3{c.x, c.y, 0}) * R;
    return c - axis;
  });
  mesh.source = "torus(" + std::to_string(R) + "," + std::to_string(r) + "," + std::to_string(nu) + "," +
                std::to_string(nv) + ")";
  return mesh;
}

Mesh makeGenus3(int resolution) {
  const int res = std::clamp(resolution, 1, 256);
  constexpr int kCellsX = 7, kCellsY = 3;
  const int nx = kCellsX * res, ny = kCellsY * res, nz = res;
  auto solid = [&](int a, int b, int c) {
    if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) return false;
    int cx = a / res, cy = b / res;
    return !(cy == 1 && (cx == 1 || cx == 3 || cx == 5));
  };
  Mesh mesh;
  mesh.positions.reserve(size_t(nx + 1) * (ny + 1) * (nz + 1));
  for (int c = 0; c <= nz; ++c)
    for (int b = 0; b <= ny; ++b)
      for (int a = 0; a <= nx; ++a) mesh.positions.push_back({double(a) / res, double(b) / res, double(c) / res});
  auto id = [&](int a, int b, int c) { return uint32_t((c * (ny + 1) + b) * (nx + 1) + a); };
  // Boundary faces of the voxel set, each quad oriented by its outward axis below.
  std::vector<Vec3> outward;
  for (int c = 0; c < nz; ++c)
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a) {
        if (!solid(a, b, c)) continue;
        for (int axis = 0; axis < 3; ++axis)
          for (int side = 0; side < 2; ++side) {
            int d[3] = {0, 0, 0};
            d[axis] = side ? 1 : -1;
            if (solid(a + d[0], b + d[1], c + d[2])) continue;
            int p[3] = {a, b, c};
            p[axis] += side;
            int u = (axis + 1) % 3, v = (axis + 2) % 3;
            int q0[3] = {p[0], p[1], p[2]}, q1[3] = {p[0], p[1], p[2]}, q2[3] = {p[0], p[1], p[2]},
                q3[3] = {p[0], p[1], p[2]};
            q1[u] += 1;
            q2[u] += 1;
            q2[v] += 1;
            q3[v] += 1;
            addQuad(mesh, id(q0[0], q0[1], q0[2]), id(q1[0], q1[1], q1[2]), id(q2[0], q2[1], q2[2]),
                    id(q3[0], q3[1], q3[2]));
            Vec3 n{double(d[0]), double(d[1]), double(d[2])};
            outward.push_back(n);
            outward.push_back(n);
          }
      }
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    Face& face = mesh.faces[f];
    Vec3 a = mesh.positions[face[0]], b = mesh.positions[face[1]], c = mesh.positions[face[2]];
    if (dot(cross(b - a, c - a), outward[f]) < 0) std::swap(face[1], face[2]);
  }
  LoadOptions compact = weldOnly();
  mesh = cleanMesh(std::move(mesh), compact);
  mesh.source = "genus3(" + std::to_string(res) + ")";
  return mesh;
}

Mesh makeGrid(int nx, int ny) {
  nx = std::max(nx, 1);
  ny = std::max(ny, 1);
  Mesh mesh;
  mesh.positions.reserve(size_t(nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) mesh.positions.push_back({double(i) / nx, double(j) / ny, 0});
  auto id = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) addQuad(mesh, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  mesh.source = "grid(" + std::to_string(nx) + "," + std::to_string(ny) + ")";
  return mesh;
}

Mesh makeHemisphere(int resolution) {
  const int res = std::clamp(resolution, 1, 4096);
  Mesh mesh;
  std::vector<uint32_t> ring_start;
  for (int i = 0; i <= res; ++i) {
    ring_start.push_back(uint32_t(mesh.positions.size()));
    int n = i == 0 ? 1 : 6 * i;
    double theta = 0.5 * std::numbers::pi * i / res;
    for (int j = 0; j < n; ++j) {
      double phi = 2 * std::numbers::pi * j / n;
      mesh.positions.push_back({std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)});
    }
  }
  // Zip consecutive rings by azimuth: advance on the ring whose next vertex comes first.
  for (int i = 1; i <= res; ++i) {
    long n0 = i == 1 ? 1 : 6 * (i - 1), n1 = 6 * i;
    uint32_t s0 = ring_start[i - 1], s1 = ring_start[i];
    auto A = [&](long k) { return s0 + uint32_t(k % n0); };
    auto B = [&](long k) { return s1 + uint32_t(k % n1); };
    long ia = 0, ib = 0;
    const long na = n0 == 1 ? 0 : n0;
    while (ia < na || ib < n1) {
      bool advance_a = ib >= n1 || (ia < na && (ia + 1) * n1 < (ib + 1) * n0);
      if (advance_a) {
        mesh.faces.push_back({A(ia), A(ia + 1), B(ib)});
        ++ia;
      } else {
        mesh.faces.push_back({A(ia), B(ib + 1), B(ib)});
        ++ib;
      }
    }
  }
  orientFaces(mesh, [](Vec3 c) { return c; });
  mesh.source = "hemisphere(" + std::to_string(res) + ")";
  return mesh;
}

Mesh makeCylinderPatch(double radius, double height, double angle, int nu, int nv) {
  nu = std::max(nu, 1);
  nv = std::max(nv, 1);
  if (!(radius > 0)) radius = 1;
  if (!(height > 0)) height = 1;
  if (!(angle > 0)) angle = std::numbers::pi;
  const bool closed = angle >= 2 * std::numbers::pi;
  if (closed) {
    angle = 2 * std::numbers::pi;
    nu = std::max(nu, 3);
  }
  const int columns = closed ? nu : nu + 1;
  Mesh mesh;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < columns; ++i) {
      double a = angle * i / nu;
      mesh.positions.push_back({radius * std::cos(a), radius * std::sin(a), height * j / nv});
    }
  auto id = [&](int i, int j) { return uint32_t(j * columns + i % columns); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) addQuad(mesh, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  orientFaces(mesh, [](Vec3 c) { return Vec3{c.x, c.y, 0}; });
  mesh.source = "cylinder_patch(" + std::to_string(radius) + "," + std::to_string(height) + "," +
                std::to_string(angle) + "," + std::to_string(nu) + "," + std::to_string(nv) + ")";
  return mesh;
}

Mesh subdivideMidpoint(const Mesh& mesh) {
  // Edge midpoints numbered by sorting the (min, max) vertex pairs of all halfedges: deterministic, O(n log n).
  const size_t nh = mesh.faces.size() * 3;
  std::vector<std::pair<uint64_t, uint32_t>> keys(nh);
  for (size_t h = 0; h < nh; ++h) {
    uint32_t a = mesh.faces[h / 3][h % 3], b = mesh.faces[h / 3][(h % 3 + 1) % 3];
    keys[h] = {(uint64_t(std::min(a, b)) << 32) | std::max(a, b), uint32_t(h)};
  }
  std::sort(keys.begin(), keys.end());
  Mesh out;
  out.source = mesh.source;
  out.positions = mesh.positions;
  std::vector<uint32_t> midpoint(nh);
  for (size_t i = 0; i < nh; ++i) {
    if (i == 0 || keys[i].first != keys[i - 1].first) {
      uint32_t a = uint32_t(keys[i].first >> 32), b = uint32_t(keys[i].first & 0xFFFFFFFFu);
      out.positions.push_back((mesh.positions[a] + mesh.positions[b]) * 0.5);
    }
    midpoint[keys[i].second] = uint32_t(out.positions.size() - 1);
  }
  out.faces.reserve(mesh.faces.size() * 4);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    uint32_t ab = midpoint[3 * f], bc = midpoint[3 * f + 1], ca = midpoint[3 * f + 2];
    out.faces.push_back({t[0], ab, ca});
    out.faces.push_back({ab, t[1], bc});
    out.faces.push_back({ca, bc, t[2]});
    out.faces.push_back({ab, bc, ca});
  }
  return out;
}

Mesh makeTetrahedra(int count, double edge) {
  count = std::max(count, 1);
  if (!(edge > 0) || edge > 0.5) edge = 0.5;
  int n = 1;
  while (size_t(n) * n * n < size_t(count)) ++n;
  // Alternate corners of a cube of side edge/√2: a regular tetrahedron of edge `edge` around its centre.
  const double h = 0.5 * edge / std::numbers::sqrt2;
  const Vec3 corner[4] = {{h, h, h}, {h, -h, -h}, {-h, h, -h}, {-h, -h, h}};
  const uint32_t tri[4][3] = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  Mesh mesh;
  mesh.positions.reserve(size_t(count) * 4);
  mesh.faces.reserve(size_t(count) * 4);
  for (int i = 0; i < count; ++i) {
    Vec3 centre{double(i % n), double((i / n) % n), double(i / (n * n))};
    uint32_t base = uint32_t(mesh.positions.size());
    for (const Vec3& c : corner) mesh.positions.push_back(centre + c);
    for (const auto& t : tri) {
      Face f{base + t[0], base + t[1], base + t[2]};
      Vec3 a = mesh.positions[f[0]], b = mesh.positions[f[1]], c = mesh.positions[f[2]];
      if (dot(cross(b - a, c - a), (a + b + c) / 3.0 - centre) < 0) std::swap(f[1], f[2]);
      mesh.faces.push_back(f);
    }
  }
  mesh.source = "tetrahedra(" + std::to_string(count) + "," + std::to_string(edge) + ")";
  return mesh;
}

Mesh makeNeedleBicone(int n, double height) {
  n = std::max(n, 3);
  if (!(height > 0)) height = 1;
  Mesh mesh;
  mesh.positions.reserve(size_t(n) + 2);
  for (int i = 0; i < n; ++i) {
    double a = 2 * std::numbers::pi * i / n;
    mesh.positions.push_back({std::cos(a), std::sin(a), 0});
  }
  const uint32_t top = uint32_t(n), bottom = uint32_t(n + 1);
  mesh.positions.push_back({0, 0, height});
  mesh.positions.push_back({0, 0, -height});
  for (int i = 0; i < n; ++i) {
    uint32_t a = uint32_t(i), b = uint32_t((i + 1) % n);
    mesh.faces.push_back({a, b, top});
    mesh.faces.push_back({b, a, bottom});
  }
  orientFaces(mesh, [](Vec3 c) { return c; });
  mesh.source = "needle_bicone(" + std::to_string(n) + "," + std::to_string(height) + ")";
  return mesh;
}

}  // namespace mcgim
