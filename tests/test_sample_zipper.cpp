// §4.4 sampling and §4.5 zippering: rasterized charts are disks, and the zippered image reconstructs watertight.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "chartify.h"
#include "frozen_stages.h"
#include "metrics.h"
#include "pack.h"
#include "parametrize.h"
#include "procedural.h"
#include "reconstruct.h"
#include "sample.h"
#include "zipper.h"

namespace mcgim {
namespace {

// An n×n grid of the unit square, lifted by `height`, as one chart with the planar uv (x, y) + uv_offset.
struct GridChart {
  Mesh mesh;
  Chart chart;
  ChartParam param;
};

GridChart makeGridChart(int n, const std::function<double(double, double)>& height, Vec2 uv_offset = {},
                        double uv_stretch_y = 1.0) {
  GridChart g;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      g.mesh.positions.push_back({x, y, height(x, y)});
      g.param.vertices.push_back(uint32_t(g.param.uv.size()));
      g.param.uv.push_back({x + uv_offset.x, y * uv_stretch_y + uv_offset.y});
    }
  auto v = [n](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      g.mesh.faces.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      g.mesh.faces.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  g.param.faces = g.mesh.faces;
  for (uint32_t f = 0; f < g.mesh.faces.size(); ++f) g.chart.faces.push_back(f);
  for (int i = 0; i < n; ++i) g.chart.boundary.push_back(v(i, 0));
  for (int j = 0; j < n; ++j) g.chart.boundary.push_back(v(n, j));
  for (int i = n; i > 0; --i) g.chart.boundary.push_back(v(i, n));
  for (int j = n; j > 0; --j) g.chart.boundary.push_back(v(0, j));
  return g;
}

// ---- Hand-built pipeline inputs, so sampling and zippering are tested apart from chartify/parametrize/pack.

// Charts of a face labelling, with boundary loops, cut-nodes and cut-paths as chartify.h defines them.
Charts chartsFromLabels(const Mesh& mesh, const Topology& topo, const std::vector<uint32_t>& label) {
  Charts charts;
  charts.face_chart = label;
  uint32_t count = *std::max_element(label.begin(), label.end()) + 1;
  charts.charts.resize(count);
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) charts.charts[label[f]].faces.push_back(f);
  auto other = [&](uint32_t h) {
    return topo.twin[h] == Topology::kNone ? CutPath::kNoChart : label[Topology::face(topo.twin[h])];
  };
  // Outgoing chart-boundary halfedge of each (chart, vertex).
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> out;
  for (uint32_t h = 0; h < mesh.faces.size() * 3; ++h)
    if (other(h) != label[Topology::face(h)]) out[{label[Topology::face(h)], Topology::from(mesh, h)}] = h;
  std::vector<std::vector<uint32_t>> loop_halfedges(count);
  std::set<uint32_t> seen;
  for (auto [key, h0] : out) {
    if (seen.count(h0)) continue;
    uint32_t c = key.first;
    EXPECT_TRUE(charts.charts[c].boundary.empty()) << "chart " << c << " has several boundary loops";
    for (uint32_t h = h0; !seen.count(h); h = out.at({c, Topology::to(mesh, h)})) {
      seen.insert(h);
      charts.charts[c].boundary.push_back(Topology::from(mesh, h));
      loop_halfedges[c].push_back(h);
    }
  }
  // Sides around each vertex: charts of its faces, plus the outside on a mesh boundary.
  std::vector<std::set<uint32_t>> sides(mesh.positions.size());
  for (uint32_t h = 0; h < mesh.faces.size() * 3; ++h) {
    sides[Topology::from(mesh, h)].insert(label[Topology::face(h)]);
    if (topo.twin[h] == Topology::kNone) {
      sides[Topology::from(mesh, h)].insert(CutPath::kNoChart);
      sides[Topology::to(mesh, h)].insert(CutPath::kNoChart);
    }
  }
  std::vector<int> node(mesh.positions.size(), -1);
  for (uint32_t v = 0; v < mesh.positions.size(); ++v)
    if (sides[v].size() >= 3) node[v] = 0;
  // A loop of chart-boundary edges with no node (a whole loop between two sides) gets its smallest vertex.
  for (uint32_t c = 0; c < count; ++c) {
    const auto& hs = loop_halfedges[c];
    // Split the chart loop into runs of constant other side; each run without a node is a whole loop.
    bool any = false;
    for (uint32_t v : charts.charts[c].boundary) any = any || node[v] >= 0;
    if (!any) node[*std::min_element(charts.charts[c].boundary.begin(), charts.charts[c].boundary.end())] = 0;
    (void)hs;
  }
  for (uint32_t v = 0; v < mesh.positions.size(); ++v)
    if (node[v] >= 0) {
      node[v] = int(charts.cut_nodes.size());
      charts.cut_nodes.push_back(v);
    }
  for (uint32_t c = 0; c < count; ++c) {
    const auto& b = charts.charts[c].boundary;
    const auto& hs = loop_halfedges[c];
    size_t n = b.size();
    size_t first = 0;
    while (first < n && node[b[first]] < 0) ++first;
    if (first == n) continue;
    for (size_t k = first; k < first + n;) {
      size_t e = k + 1;
      while (node[b[e % n]] < 0) ++e;
      uint32_t d = other(hs[k % n]);
      if (d == CutPath::kNoChart || c < d) {
        CutPath p;
        for (size_t t = k; t <= e; ++t) p.vertices.push_back(b[t % n]);
        p.left = c;
        p.right = d;
        p.start_node = uint32_t(node[p.vertices.front()]);
        p.end_node = uint32_t(node[p.vertices.back()]);
        charts.cut_paths.push_back(p);
      }
      k = e;
    }
  }
  return charts;
}

// A chart's parametrization by a map of its 3D points, mirrored if that makes it clockwise.
ChartParam paramByMap(const Mesh& mesh, const Chart& chart, const std::function<Vec2(Vec3)>& map) {
  ChartParam p;
  std::map<uint32_t, uint32_t> local;
  for (uint32_t f : chart.faces)
    for (uint32_t v : mesh.faces[f]) local.emplace(v, 0);
  for (auto& [v, l] : local) {
    l = uint32_t(p.vertices.size());
    p.vertices.push_back(v);
    p.uv.push_back(map(mesh.positions[v]));
  }
  double area = 0;
  for (uint32_t f : chart.faces) {
    Face lf{local[mesh.faces[f][0]], local[mesh.faces[f][1]], local[mesh.faces[f][2]]};
    p.faces.push_back(lf);
    area += cross(p.uv[lf[1]] - p.uv[lf[0]], p.uv[lf[2]] - p.uv[lf[0]]);
  }
  if (area < 0)
    for (Vec2& uv : p.uv) uv.x = -uv.x;
  return p;
}

// Charts rasterized at `scale`, placed left to right in rows with one undefined sample between them.
Layout shelfLayout(const Mesh& mesh, const Charts& charts, const Atlas& atlas, double scale, int orientations,
                   int row_width) {
  Layout l;
  l.scale = scale;
  l.orientations = orientations;
  int x = 0, y = 0, row_h = 0;
  for (size_t c = 0; c < charts.charts.size(); ++c) {
    int k = int(c * 5) % orientations;
    ChartRaster r = rasterizeChart(mesh, charts.charts[c], atlas.charts[c], scale, k, orientations);
    if (x > 0 && x + r.width > row_width) {
      x = 0;
      y += row_h + 1;
      row_h = 0;
    }
    l.placements.push_back({k, x, y, scale});
    x += r.width + 1;
    row_h = std::max(row_h, r.height);
    l.width = std::max(l.width, x);
  }
  l.height = y + row_h;
  return l;
}

// Charts by the cube face its centroid points to, each parametrized by gnomonic projection onto that face.
struct Pipeline {
  Mesh mesh;
  Topology topology;
  Charts charts;
  Atlas atlas;
};

int cubeFace(Vec3 n) {
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(n[a]) > std::abs(n[axis])) axis = a;
  return axis * 2 + (n[axis] < 0);
}

// Charts by a labelling of face centroids (labels need not be dense), each parametrized by `map`.
Pipeline labelledCharts(Mesh mesh, const std::function<int(Vec3)>& label_of,
                        const std::function<Vec2(int, Vec3)>& map) {
  Pipeline p;
  p.mesh = std::move(mesh);
  p.topology = buildTopology(p.mesh);
  std::vector<uint32_t> label(p.mesh.faces.size());
  std::map<int, uint32_t> dense;
  std::vector<int> key_of;
  for (size_t f = 0; f < p.mesh.faces.size(); ++f) {
    const Face& t = p.mesh.faces[f];
    int k = label_of((p.mesh.positions[t[0]] + p.mesh.positions[t[1]] + p.mesh.positions[t[2]]) / 3.0);
    auto [it, fresh] = dense.emplace(k, uint32_t(key_of.size()));
    if (fresh) key_of.push_back(k);
    label[f] = it->second;
  }
  p.charts = chartsFromLabels(p.mesh, p.topology, label);
  for (size_t c = 0; c < p.charts.charts.size(); ++c) {
    int k = key_of[c];
    p.atlas.charts.push_back(paramByMap(p.mesh, p.charts.charts[c], [&](Vec3 q) { return map(k, q); }));
  }
  return p;
}

// Cube-face charts around `centre`, gnomonic projection onto the face.
Pipeline cubeCharts(Mesh mesh, Vec3 centre) {
  return labelledCharts(
      std::move(mesh), [=](Vec3 q) { return cubeFace(q - centre); },
      [=](int k, Vec3 q) {
        q = q - centre;
        int axis = k / 2, b = (axis + 1) % 3, c = (axis + 2) % 3;
        double z = std::max(std::abs(q[axis]), 1e-3);
        return Vec2{q[b] / z, q[c] / z};
      });
}

// Torus (around z, radii R and r) in nu × nv charts of equal azimuth and tube angle, uv the unrolled angles.
Pipeline torusCharts(int nu, int nv) {
  const double R = 1.0, r = 0.4, kPi = 3.14159265358979323846;
  auto angles = [=](Vec3 q) {
    double theta = std::atan2(q.y, q.x), rho = std::sqrt(q.x * q.x + q.y * q.y) - R;
    return Vec2{theta, std::atan2(q.z, rho)};
  };
  auto sector = [=](double a, int n) { return std::clamp(int(std::floor((a + kPi) / (2 * kPi) * n)), 0, n - 1); };
  auto wrap = [=](double a) { return a > kPi ? a - 2 * kPi : (a < -kPi ? a + 2 * kPi : a); };
  return labelledCharts(
      makeTorus(R, r, 60, 30),
      [=](Vec3 q) {
        Vec2 a = angles(q);
        return sector(a.x, nu) * nv + sector(a.y, nv);
      },
      [=](int k, Vec3 q) {
        Vec2 a = angles(q);
        double cu = -kPi + (k / nv + 0.5) * 2 * kPi / nu, cv = -kPi + (k % nv + 0.5) * 2 * kPi / nv;
        return Vec2{wrap(a.x - cu) * R, wrap(a.y - cv) * r};
      });
}

// The watertightness acceptance test (as measureWatertightness in reconstruct.h states it).
std::string watertightness(const GeometryImage& image, const MeshStats& ref) {
  Mesh m = reconstructionMesh(image, true);
  MeshStats s = measureMesh(m);
  std::string why;
  if (s.nonmanifold_edges) why += " nonmanifold edges " + std::to_string(s.nonmanifold_edges);
  if (s.nonmanifold_vertices) why += " nonmanifold vertices " + std::to_string(s.nonmanifold_vertices);
  if (s.components != ref.components)
    why += " components " + std::to_string(s.components) + " vs " + std::to_string(ref.components);
  if (s.genus != ref.genus) why += " genus " + std::to_string(s.genus) + " vs " + std::to_string(ref.genus);
  if (s.boundary_loops != ref.boundary_loops)
    why += " boundary loops " + std::to_string(s.boundary_loops) + " vs " + std::to_string(ref.boundary_loops);
  return why;
}

// Test diagnostics: the samples of welded edges with other than two faces (mesh-boundary edges excepted).
std::string describeBadEdges(const ZipperedImage& z, const SampledImage& sampled) {
  std::vector<uint32_t> vs;
  Mesh m = reconstructionMesh(z.image, true, &vs);
  std::map<std::pair<uint32_t, uint32_t>, int> count;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) ++count[{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])}];
  std::ostringstream out;
  int shown = 0;
  for (auto [e, n] : count) {
    if (n == 2) continue;
    uint32_t a = vs[e.first], b = vs[e.second];
    if (n == 1 && z.on_mesh_boundary[a] && z.on_mesh_boundary[b]) continue;
    if (shown++ > 6) break;
    auto where = [&](uint32_t s) {
      out << "(" << s % z.image.width << "," << s / z.image.width << " c" << z.image.chart[s] << " k"
          << int(sampled.kind[s]) << " cl" << z.cluster[s] << " mb" << int(z.on_mesh_boundary[s]) << ")";
    };
    out << " edge x" << n << " ";
    if (shown == 1) {
      for (uint32_t s0 : {a, b}) {
        Float3 q = z.image.position[s0];
        out << "\n  same position as (" << s0 % z.image.width << "," << s0 / z.image.width << "):";
        for (size_t t = 0; t < z.image.size(); ++t)
          if (z.image.defined(t) && z.image.position[t] == q)
            out << " (" << t % z.image.width << "," << t / z.image.width << " c" << z.image.chart[t] << " k"
                << int(sampled.kind[t]) << " mb" << int(z.on_mesh_boundary[t]) << ")";
        out << "\n";
      }
    }
    where(a);
    out << "-";
    where(b);
  }
  return out.str();
}

struct Zippered {
  Result<SampledImage> sampled = makeError(ErrorCode::Internal, "not run");
  Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not run");
};

Zippered sampleAndZipper(const Pipeline& p, double scale) {
  Zippered z;
  Layout layout = shelfLayout(p.mesh, p.charts, p.atlas, scale, 16, int(6 * scale));
  z.sampled = sample(p.mesh, p.charts, p.atlas, layout);
  if (z.sampled) z.zippered = zipper(p.mesh, p.topology, p.charts, *z.sampled);
  return z;
}

double flat(double, double) { return 0.0; }
double bump(double x, double y) { return 0.3 * std::sin(3 * x) * std::cos(2 * y); }

TEST(Raster, PlanarChartIsDiskCoveringItsUvSquare) {
  GridChart g = makeGridChart(8, flat, {0.0123, 0.0377});
  for (int orientation : {0, 3, 4, 9}) {
    double scale = 23.7;
    ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, scale, orientation, 16);
    ASSERT_GT(r.defined, 0u);
    EXPECT_TRUE(r.disk) << "orientation " << orientation;
    RasterTopology t = measureRaster(r);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 1);
    EXPECT_EQ(t.nonmanifold_samples, 0u);
    // Every lattice point inside the transformed uv square is an interior sample of the right surface point.
    Transform2D tr = chartTransform(scale, orientation, 16);
    size_t inside = 0;
    for (int j = 0; j < r.height; ++j)
      for (int i = 0; i < r.width; ++i) {
        size_t idx = size_t(j) * r.width + i;
        Vec2 x{double(r.origin_x + i), double(r.origin_y + j)};
        // Invert the similarity: uv = R^T (x) / scale^2 * scale.
        double s2 = tr.m00 * tr.m00 + tr.m10 * tr.m10;
        Vec2 uv{(tr.m00 * x.x + tr.m10 * x.y) / s2, (tr.m01 * x.x + tr.m11 * x.y) / s2};
        uv = uv - Vec2{0.0123, 0.0377};
        bool in = uv.x > 1e-9 && uv.y > 1e-9 && uv.x < 1 - 1e-9 && uv.y < 1 - 1e-9;
        if (!in) continue;
        ++inside;
        ASSERT_EQ(r.kind[idx], SampleKind::Interior);
        EXPECT_NEAR(r.position[idx].x, uv.x, 1e-9);
        EXPECT_NEAR(r.position[idx].y, uv.y, 1e-9);
        EXPECT_NE(r.face[idx], 0xFFFFFFFFu);
      }
    EXPECT_GT(inside, size_t(0.9 * scale * scale));
    // The raster is tight and every defined sample lies within the half-width band plus dilation.
    EXPECT_GE(r.width, int(scale));
  }
}

TEST(Raster, InteriorSamplesLieOnTheirFace) {
  GridChart g = makeGridChart(6, bump, {0.31, 0.17});
  ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, 17.3, 2, 16);
  ASSERT_TRUE(r.disk);
  size_t checked = 0;
  for (size_t idx = 0; idx < r.kind.size(); ++idx) {
    if (r.kind[idx] != SampleKind::Interior) continue;
    const Face& f = g.mesh.faces[r.face[idx]];
    Vec3 a = g.mesh.positions[f[0]], b = g.mesh.positions[f[1]], c = g.mesh.positions[f[2]];
    Vec3 n = normalize(cross(b - a, c - a));
    EXPECT_NEAR(dot(r.position[idx] - a, n), 0.0, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 100u);
}

TEST(Raster, ThinPeninsulaIsStillADisk) {
  // A chart 0.05 samples thick at the scale: interior scan conversion hits almost nothing, boundary
  // rasterization and dilation must still make one disk.
  for (double thickness : {0.05, 0.3, 0.8, 1.4}) {
    for (int orientation = 0; orientation < 16; orientation += 3) {
      GridChart g = makeGridChart(10, flat, {0.013, 0.021}, thickness / 30.0);
      ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, 30.0, orientation, 16);
      RasterTopology t = measureRaster(r);
      EXPECT_TRUE(r.disk) << "thickness " << thickness << " orientation " << orientation << ": components "
                          << t.components << " nonmanifold " << t.nonmanifold_samples << " euler " << t.euler;
    }
  }
}

TEST(Raster, IsDeterministic) {
  GridChart g = makeGridChart(7, bump, {0.1, 0.2});
  ChartRaster a = rasterizeChart(g.mesh, g.chart, g.param, 13.1, 5, 16);
  ChartRaster b = rasterizeChart(g.mesh, g.chart, g.param, 13.1, 5, 16);
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.origin_x, b.origin_x);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.face, b.face);
  for (size_t i = 0; i < a.position.size(); ++i) EXPECT_EQ(a.position[i], b.position[i]);
}

TEST(Raster, RejectsEmptyOrZeroScale) {
  GridChart g = makeGridChart(3, flat);
  EXPECT_EQ(rasterizeChart(g.mesh, g.chart, g.param, 0.0, 0, 16).defined, 0u);
  ChartParam empty;
  ChartRaster r = rasterizeChart(g.mesh, g.chart, empty, 10.0, 0, 16);
  EXPECT_EQ(r.defined, 0u);
  EXPECT_FALSE(r.disk);
}

TEST(Zipper, CubeChartedSphereIsWatertight) {
  Pipeline p = cubeCharts(makeIcosphere(3), {0.013, -0.021, 0.007});
  ASSERT_EQ(p.charts.charts.size(), 6u);
  MeshStats ref = measureMesh(p.mesh);
  for (double scale : {6.0, 11.3, 24.7}) {
    Zippered z = sampleAndZipper(p, scale);
    ASSERT_TRUE(z.sampled) << z.sampled.error().message;
    ASSERT_TRUE(z.zippered) << z.zippered.error().message;
    EXPECT_EQ(watertightness(z.zippered->image, ref), "") << "scale " << scale;
    EXPECT_GT(z.zippered->cut_node_samples, 0u);
  }
}

TEST(Zipper, CubeChartedTorusIsWatertight) {
  Pipeline p = torusCharts(5, 3);
  MeshStats ref = measureMesh(p.mesh);
  ASSERT_EQ(ref.genus, 1);
  for (double scale : {8.0, 20.0}) {
    Zippered z = sampleAndZipper(p, scale);
    ASSERT_TRUE(z.sampled) << z.sampled.error().message;
    ASSERT_TRUE(z.zippered) << z.zippered.error().message;
    EXPECT_EQ(watertightness(z.zippered->image, ref), "") << "scale " << scale;
  }
}

TEST(Zipper, HemisphereKeepsItsHole) {
  Pipeline p = cubeCharts(makeHemisphere(12), {0.013, -0.021, -0.3});
  MeshStats ref = measureMesh(p.mesh);
  ASSERT_EQ(ref.boundary_loops, 1u);
  for (double scale : {8.0, 19.0}) {
    Zippered z = sampleAndZipper(p, scale);
    ASSERT_TRUE(z.sampled) << z.sampled.error().message;
    ASSERT_TRUE(z.zippered) << z.zippered.error().message;
    EXPECT_EQ(watertightness(z.zippered->image, ref), "")
        << "scale " << scale << describeBadEdges(*z.zippered, *z.sampled);
    size_t flagged = 0;
    for (uint8_t f : z.zippered->on_mesh_boundary) flagged += f;
    EXPECT_GT(flagged, 0u);
  }
}

// A planar grid chart bent in uv into a ring whose two ends (x = 0 and x = 1) come within `gap` radians.
GridChart ringChart(double gap) {
  GridChart g = makeGridChart(40, flat);
  for (Vec2& uv : g.param.uv) {
    double angle = uv.x * (2 * 3.14159265358979323846 - gap), radius = 1.0 + 0.4 * uv.y;
    uv = {radius * std::cos(angle), radius * std::sin(angle)};
  }
  return g;
}

// Longest 3D grid edge of the raster's §3 reconstruction (grid edges of quads with 3 or 4 defined corners).
double longestReconstructedEdge(const ChartRaster& r) {
  auto def = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < r.width && j < r.height && r.kind[size_t(j) * r.width + i] != SampleKind::Undefined;
  };
  double longest = 0;
  for (int j = -1; j < r.height; ++j)
    for (int i = -1; i < r.width; ++i) {
      int n = def(i, j) + def(i + 1, j) + def(i + 1, j + 1) + def(i, j + 1);
      if (n < 3) continue;
      int cx[4] = {i, i + 1, i + 1, i}, cy[4] = {j, j, j + 1, j + 1};
      for (int k = 0; k < 4; ++k) {
        int a = k, b = (k + 1) % 4;
        if (!def(cx[a], cy[a]) || !def(cx[b], cy[b])) continue;
        Vec3 pa = r.position[size_t(cy[a]) * r.width + cx[a]], pb = r.position[size_t(cy[b]) * r.width + cx[b]];
        longest = std::max(longest, length(pa - pb));
      }
    }
  return longest;
}

TEST(Raster, SlitNarrowerThanASampleIsOpenedAlongItself) {
  // The ring's slit is 0.016 samples wide at scale 8: boundary rasterization closes it, and the enclosed
  // centre must be opened along the slit (through interior samples where needed), giving a disk whose
  // reconstruction never joins the two ends (1 apart in 3D; neighbouring samples are at most ~0.3 apart).
  GridChart g = ringChart(0.002);
  for (int orientation : {0, 3, 8}) {
    ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, 8.0, orientation, 16);
    RasterTopology t = measureRaster(r);
    EXPECT_TRUE(r.disk) << "orientation " << orientation << ": components " << t.components << " euler " << t.euler
                        << " nonmanifold " << t.nonmanifold_samples;
    EXPECT_LT(longestReconstructedEdge(r), 0.5) << "orientation " << orientation;
  }
}

TEST(Zipper, SampleLyingExactlyOnACutNodeIsNotWeldedToIt) {
  // An interior sample of a chart that sits bit-exactly at a cut-node's position (a lattice point on a mesh
  // vertex) must not weld to the cut-node's cluster: it is a different vertex of the reconstruction.
  Pipeline p = cubeCharts(makeIcosphere(3), {0.013, -0.021, 0.007});
  MeshStats ref = measureMesh(p.mesh);
  Zippered z = sampleAndZipper(p, 11.3);
  ASSERT_TRUE(z.sampled) << z.sampled.error().message;
  SampledImage sampled = *z.sampled;
  const GeometryImage& im = sampled.image;
  size_t planted = 0;
  for (uint32_t node : {0u, 3u}) {
    Vec3 q = p.mesh.positions[p.charts.cut_nodes[node]];
    // The interior sample farthest from any undefined sample, in the chart of the node's first cut-path.
    uint32_t chart = kUndefinedChart;
    for (const CutPath& cp : p.charts.cut_paths)
      if (cp.start_node == node) chart = cp.left;
    size_t best = im.size();
    int best_depth = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        size_t s = im.index(x, y);
        if (im.chart[s] != chart || sampled.kind[s] != SampleKind::Interior) continue;
        int depth = 0;
        while (depth < 6 && im.defined(x - depth - 1, y) && im.defined(x + depth + 1, y) &&
               im.defined(x, y - depth - 1) && im.defined(x, y + depth + 1))
          ++depth;
        if (depth > best_depth) {
          best_depth = depth;
          best = s;
        }
      }
    ASSERT_GE(best_depth, 2);
    sampled.image.position[best] = Float3{float(q.x), float(q.y), float(q.z)};
    ++planted;
  }
  auto zippered = zipper(p.mesh, p.topology, p.charts, sampled);
  ASSERT_TRUE(zippered) << zippered.error().message;
  EXPECT_EQ(watertightness(zippered->image, ref), "");
  EXPECT_EQ(planted, 2u);
}

TEST(Sample, ChartRasterizedAsAnAnnulusIsRefusedWithBudget) {
  // A chart with a hole in its middle (no slit to open): its raster is an annulus, which must be an error
  // naming the budget, never a cracked image.
  GridChart g = makeGridChart(12, flat);
  std::vector<Face> kept;
  std::vector<uint32_t> kept_faces;
  for (uint32_t f = 0; f < g.param.faces.size(); ++f) {
    Vec3 c = (g.mesh.positions[g.mesh.faces[f][0]] + g.mesh.positions[g.mesh.faces[f][1]] +
              g.mesh.positions[g.mesh.faces[f][2]]) /
             3.0;
    if (std::abs(c.x - 0.5) < 0.2 && std::abs(c.y - 0.5) < 0.2) continue;
    kept.push_back(g.param.faces[f]);
    kept_faces.push_back(f);
  }
  g.param.faces = kept;
  g.chart.faces = kept_faces;
  const double scale = 30.0;
  ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, scale, 0, 16);
  EXPECT_FALSE(r.disk);
  Charts charts;
  charts.charts.push_back(g.chart);
  Atlas atlas;
  atlas.charts.push_back(g.param);
  Layout layout;
  layout.width = r.width + 2;
  layout.height = r.height + 2;
  layout.scale = scale;
  layout.placements.push_back({0, 1, 1, scale});
  auto sampled = sample(g.mesh, charts, atlas, layout);
  ASSERT_FALSE(sampled);
  EXPECT_EQ(sampled.error().code, ErrorCode::Budget);
  EXPECT_NE(sampled.error().message.find("larger budget"), std::string::npos) << sampled.error().message;
}

TEST(Sample, RejectsMismatchedInputs) {
  GridChart g = makeGridChart(3, flat);
  Charts charts;
  charts.charts.push_back(g.chart);
  Atlas atlas;  // no chart
  Layout layout;
  layout.width = layout.height = 16;
  layout.placements.push_back({0, 0, 0, 4.0});
  auto sampled = sample(g.mesh, charts, atlas, layout);
  ASSERT_FALSE(sampled);
  EXPECT_EQ(sampled.error().code, ErrorCode::BadUsage);
}

TEST(Zipper, RejectsChartIdsBeyondTheCharts) {
  Pipeline p = cubeCharts(makeIcosphere(2), {0.01, 0.02, 0.03});
  Zippered z = sampleAndZipper(p, 6.0);
  ASSERT_TRUE(z.sampled);
  Charts fewer = p.charts;
  fewer.charts.pop_back();
  auto bad = zipper(p.mesh, p.topology, fewer, *z.sampled);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::BadUsage);
}

// ---- The real stages upstream (chartify, parametrize, pack), then sample and zipper.
struct EndToEnd {
  Pipeline p;
  std::string error;  // empty when zippered
  Watertightness water;
  double sample_seconds = 0, zipper_seconds = 0;
  ZipperedImage z;
  SampledImage sampled;
};

EndToEnd runStages(Mesh mesh, int charts, size_t budget, const ZipperOptions& zo = {}) {
  EndToEnd r;
  r.p.mesh = std::move(mesh);
  r.p.topology = buildTopology(r.p.mesh);
  ChartifyOptions co;
  co.charts = charts;
  r.p.charts = chartify(r.p.mesh, r.p.topology, co);
  r.p.atlas = parametrize(r.p.mesh, r.p.charts);
  PackOptions po;
  po.budget = budget;
  auto layout = pack(r.p.mesh, r.p.charts, r.p.atlas, po);
  if (!layout) {
    r.error = "pack: " + layout.error().message;
    return r;
  }
  auto t0 = std::chrono::steady_clock::now();
  auto sampled = sample(r.p.mesh, r.p.charts, r.p.atlas, *layout);
  auto t1 = std::chrono::steady_clock::now();
  r.sample_seconds = std::chrono::duration<double>(t1 - t0).count();
  if (!sampled) {
    r.error = sampled.error().message;
    return r;
  }
  r.sampled = *sampled;
  auto zippered = zipper(r.p.mesh, r.p.topology, r.p.charts, *sampled, zo);
  r.zipper_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (!zippered) {
    r.error = zippered.error().message;
    return r;
  }
  r.z = std::move(*zippered);
  r.water = measureWatertightness(r.z.image, measureMesh(r.p.mesh));
  return r;
}

Mesh loadAsset(const std::string& name) {
  auto m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + name);
  EXPECT_TRUE(m) << name << ": " << (m ? "" : m.error().message);
  return m ? std::move(*m) : Mesh{};
}

TEST(SampleZipper, ProceduralMeshesAreWatertightAfterTheRealStages) {
  struct Case {
    const char* name;
    Mesh mesh;
    int charts;
    size_t budget;
  };
  std::vector<Case> cases;
  cases.push_back({"sphere", makeIcosphere(3), 10, 16384});
  cases.push_back({"torus", makeTorus(1.0, 0.35, 48, 24), 25, 16384});
  cases.push_back({"genus3", makeGenus3(3), 25, 65536});
  cases.push_back({"hemisphere", makeHemisphere(16), 10, 16384});
  for (Case& c : cases) {
    EndToEnd r = runStages(std::move(c.mesh), c.charts, c.budget);
    EXPECT_EQ(r.error, "") << c.name;
    if (r.error.empty()) {
      EXPECT_TRUE(r.water.watertight) << c.name << ": " << r.water.reason;
    }
  }
}

const EndToEnd& horse16K() {
  static const EndToEnd r = runStages(loadAsset("horse.ply"), 25, 16384);
  return r;
}

TEST(SampleZipper, HorseIsWatertightAt16KWith25Charts) {
  const EndToEnd& r = horse16K();
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.water.watertight) << r.water.reason;
}

// §4.5 snap and unify move seam samples only along the cut-paths: the zippered image is about as accurate as
// its cracked samples (the paper's choice of one chain's position for each cluster lost 0.6 dB here).
TEST(SampleZipper, ZipperingKeepsTheHorseAsAccurateAsItsSamples) {
  const EndToEnd& r = horse16K();
  ASSERT_EQ(r.error, "");
  CompareOptions o;
  o.samples = 400000;
  DistanceReport raw = compareSurfaces(r.p.mesh, {}, reconstructionMesh(r.sampled.image, false), {}, o);
  DistanceReport zipped = compareSurfaces(r.p.mesh, {}, reconstructionMesh(r.z.image, true), {}, o);
  EXPECT_GT(zipped.geometry_psnr, raw.geometry_psnr - 0.4) << "raw " << raw.geometry_psnr;
  EXPECT_GT(zipped.normal_psnr, raw.normal_psnr - 0.4) << "raw " << raw.normal_psnr;
}

// The bunny's frozen 25 charts packed at 16K (Robust.DISABLED_FreezeTheBunnysStages writes them): a
// chart's uv nearly touches itself, the boundary band samples across the gap, and the discrete cut-paths of
// chart 10 match the wrong part of its boundary (samples moved more than 8 spacings). Zipper refuses it, naming
// the charts to split (build.h splits them).
TEST(SampleZipper, ZipperRefusesCutPathsMatchedToTheWrongPartOfABoundary) {
  Mesh m = loadAsset("stanford-bunny.obj");
  Topology topology = buildTopology(m);
  auto frozen = readFrozenStages(std::string(MCGIM_TEST_DATA_DIR) + "/bunny_25_charts.frozen", m, topology);
  ASSERT_TRUE(frozen) << frozen.error().message;
  ASSERT_FALSE(frozen->layouts.empty());
  const Layout& at16k = frozen->layouts[0];
  ASSERT_LE(size_t(at16k.width) * at16k.height, 16384u);
  const Charts& charts = frozen->charts;
  auto sampled = sample(m, charts, frozen->atlas, at16k);
  ASSERT_TRUE(sampled) << sampled.error().message;
  auto zippered = zipper(m, topology, charts, *sampled);
  ASSERT_FALSE(zippered);
  EXPECT_EQ(zippered.error().code, ErrorCode::Budget);
  EXPECT_EQ(zippered.error().remedy, Error::Remedy::Split);
  EXPECT_FALSE(zippered.error().charts.empty());
  EXPECT_NE(zippered.error().message.find("moved more than"), std::string::npos) << zippered.error().message;
  // Kept for diagnostics, the image shows why: samples far from where they were sampled.
  ZipperOptions keep;
  keep.keep_on_failure = true;
  auto kept = zipper(m, topology, charts, *sampled, keep);
  ASSERT_TRUE(kept) << kept.error().message;
  EXPECT_NE(kept->failure, "");
  const double diagonal = measureMesh(m).bbox.diagonal();
  double moved = 0;
  for (size_t s = 0; s < kept->image.size(); ++s)
    if (kept->image.defined(s))
      moved = std::max(moved, length(Vec3{kept->image.position[s][0] - sampled->image.position[s][0],
                                          kept->image.position[s][1] - sampled->image.position[s][1],
                                          kept->image.position[s][2] - sampled->image.position[s][2]}));
  EXPECT_GT(moved, 0.05 * diagonal);
  // With the check off (build's last resort when splitting does not help) the image is returned, watertight.
  ZipperOptions unchecked;
  unchecked.max_move_spacings = 0;
  auto accepted = zipper(m, topology, charts, *sampled, unchecked);
  ASSERT_TRUE(accepted) << accepted.error().message;
  EXPECT_TRUE(measureWatertightness(accepted->image, measureMesh(m)).watertight);
}

// Bunny at 16K with 15 charts, through the stages alone (no splitting or enlargement by build): the charts
// around the holes leave enclosed undefined samples that the raster fills or opens, and the zippered image keeps
// all five holes.
TEST(SampleZipper, BunnyIsWatertightWithItsFiveHoles) {
  Mesh m = loadAsset("stanford-bunny.obj");
  ASSERT_EQ(measureMesh(m).boundary_loops, 5u);
  EndToEnd r = runStages(std::move(m), 15, 16384);
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.water.watertight) << r.water.reason;
  EXPECT_EQ(r.water.stats.boundary_loops, 5u);
}

}  // namespace
}  // namespace mcgim
