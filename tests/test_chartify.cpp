// §4.1 chartification: every chart a disk, the local topology rule exact, cut-nodes and cut-paths consistent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "chartify.h"
#include "procedural.h"

namespace mcgim {
namespace {

constexpr uint32_t kFree = CutPath::kNoChart;

struct Case {
  std::string name;
  Mesh mesh;
  Topology topology;
};

Case makeCase(std::string name, Mesh mesh) {
  Topology t = buildTopology(mesh);
  return Case{std::move(name), std::move(mesh), std::move(t)};
}

Case loadAsset(const std::string& file) {
  Result<Mesh> m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + file);
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  if (!m.ok()) return Case{file, Mesh{}, Topology{}};
  return makeCase(file, std::move(m.value()));
}

// Independent of the rule under test: is this face set a closed topological disk? Connected through edges,
// no pinched vertex, one boundary loop, χ = V − E + F = 1.
bool isDisk(const Mesh& mesh, const Topology& topology, const std::vector<uint8_t>& in) {
  const size_t nf = mesh.faces.size();
  std::vector<uint32_t> faces;
  for (uint32_t f = 0; f < nf; ++f)
    if (in[f]) faces.push_back(f);
  if (faces.empty()) return false;
  std::vector<uint8_t> seen(nf, 0);
  std::vector<uint32_t> stack{faces[0]};
  seen[faces[0]] = 1;
  size_t reached = 0;
  while (!stack.empty()) {
    uint32_t f = stack.back();
    stack.pop_back();
    ++reached;
    for (int k = 0; k < 3; ++k) {
      uint32_t t = topology.twin[3 * f + k];
      if (t != Topology::kNone && in[t / 3] && !seen[t / 3]) {
        seen[t / 3] = 1;
        stack.push_back(t / 3);
      }
    }
  }
  if (reached != faces.size()) return false;
  std::vector<int> out_count(mesh.positions.size(), 0);
  std::vector<uint32_t> out_to(mesh.positions.size(), Topology::kNone);
  std::vector<uint8_t> used(mesh.positions.size(), 0);
  size_t vertices = 0, boundary = 0;
  for (uint32_t f : faces) {
    for (int k = 0; k < 3; ++k) {
      uint32_t h = 3 * f + k, v = mesh.faces[f][k];
      if (!used[v]) ++vertices;
      used[v] = 1;
      uint32_t t = topology.twin[h];
      if (t == Topology::kNone || !in[t / 3]) {
        ++boundary;
        ++out_count[v];
        out_to[v] = Topology::to(mesh, h);
      }
    }
  }
  for (int c : out_count)
    if (c > 1) return false;
  if (boundary == 0) return false;
  long chi = long(vertices) - long((3 * faces.size() + boundary) / 2) + long(faces.size());
  if (chi != 1) return false;
  uint32_t start = Topology::kNone;
  for (uint32_t v = 0; v < out_to.size() && start == Topology::kNone; ++v)
    if (out_count[v]) start = v;
  size_t loop = 0;
  uint32_t v = start;
  do {
    v = out_to[v];
    ++loop;
  } while (v != start && loop <= boundary);
  return loop == boundary;
}

std::vector<Case> proceduralCases() {
  std::vector<Case> cases;
  cases.push_back(makeCase("icosphere", makeIcosphere(3)));
  cases.push_back(makeCase("torus", makeTorus(1.0, 0.35, 48, 20)));
  cases.push_back(makeCase("genus3", makeGenus3(4)));
  cases.push_back(makeCase("hemisphere", makeHemisphere(12)));
  cases.push_back(makeCase("tube", makeCylinderPatch(1.0, 2.0, 7.0, 32, 12)));
  return cases;
}

// Two copies of a sphere side by side: two closed components.
Mesh twoSpheres() {
  Mesh a = makeIcosphere(2), m = a;
  const uint32_t offset = static_cast<uint32_t>(a.positions.size());
  for (Vec3 p : a.positions) m.positions.push_back(p + Vec3{3, 0, 0});
  for (Face f : a.faces) m.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  return m;
}

// An axis-aligned unit cube, each side an n×n grid: six flat sides meeting at creases.
Mesh makeCube(int n) {
  Mesh grid = makeGrid(n, n), cube;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = 0; sign < 2; ++sign) {
      const uint32_t offset = static_cast<uint32_t>(cube.positions.size());
      for (Vec3 p : grid.positions) {
        double u = sign ? p.x : p.y, v = sign ? p.y : p.x;  // swapping u and v flips the winding
        Vec3 q;
        q[axis] = sign;
        q[(axis + 1) % 3] = u;
        q[(axis + 2) % 3] = v;
        cube.positions.push_back(q);
      }
      for (Face f : grid.faces) cube.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
    }
  }
  return cleanMesh(std::move(cube));
}

void expectValidCharts(const Case& c, int requested, const Charts& charts) {
  std::string why;
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << c.name << " @" << requested << ": " << why;
  EXPECT_GE(charts.charts.size(), size_t(requested)) << c.name;
  EXPECT_FALSE(charts.capped) << c.name << " @" << requested << " hit the iteration cap";
}

TEST(Chartify, LocalJoinRuleIsExactlyTheDiskCondition) {
  // Grow charts face by face; at every step the rule must accept exactly the neighbours whose union with
  // the chart is still a disk.
  std::vector<Case> cases;
  cases.push_back(makeCase("icosphere", makeIcosphere(2)));
  cases.push_back(makeCase("torus", makeTorus(1.0, 0.4, 12, 8)));
  cases.push_back(makeCase("genus3", makeGenus3(1)));
  cases.push_back(makeCase("tube", makeCylinderPatch(1.0, 1.0, 7.0, 10, 3)));
  cases.push_back(makeCase("grid", makeGrid(5, 4)));
  size_t accepted = 0, rejected = 0;
  for (const Case& c : cases) {
    const uint32_t nf = static_cast<uint32_t>(c.mesh.faces.size());
    for (uint32_t trial = 0; trial < 6; ++trial) {
      std::mt19937 rng(trial);
      std::vector<uint32_t> face_chart(nf, kFree);
      std::vector<uint8_t> in(nf, 0);
      uint32_t seed = rng() % nf;
      face_chart[seed] = 0;
      in[seed] = 1;
      for (;;) {
        std::vector<uint32_t> joinable;
        for (uint32_t f = 0; f < nf; ++f) {
          if (in[f]) continue;
          bool adjacent = false;
          for (int k = 0; k < 3; ++k) {
            uint32_t t = c.topology.twin[3 * f + k];
            adjacent = adjacent || (t != Topology::kNone && in[t / 3]);
          }
          if (!adjacent) continue;
          in[f] = 1;
          bool disk = isDisk(c.mesh, c.topology, in);
          in[f] = 0;
          bool rule = canJoinChart(c.mesh, c.topology, face_chart, f, 0);
          ASSERT_EQ(rule, disk) << c.name << " trial " << trial << " face " << f;
          if (rule) joinable.push_back(f);
          rule ? ++accepted : ++rejected;
        }
        if (joinable.empty()) break;
        uint32_t f = joinable[rng() % joinable.size()];
        face_chart[f] = 0;
        in[f] = 1;
      }
      // A closed surface can never be covered by one disk; an open disk can.
      size_t size = std::count(in.begin(), in.end(), 1);
      if (c.name == "grid")
        EXPECT_EQ(size, nf);
      else
        EXPECT_LT(size, nf) << c.name;
    }
  }
  EXPECT_GT(rejected, 0u);
  EXPECT_GT(accepted, 0u);
}

TEST(Chartify, EveryChartIsADiskOnProceduralSurfaces) {
  for (const Case& c : proceduralCases()) {
    for (int n : {1, 5, 25, 100}) {
      ChartifyOptions o;
      o.charts = n;
      Charts charts = chartify(c.mesh, c.topology, o);
      expectValidCharts(c, n, charts);
    }
  }
}

TEST(Chartify, EveryChartIsADiskOnAssets) {
  struct AssetCase {
    const char* file;
    std::vector<int> counts;
  };
  const AssetCase assets[] = {
      {"horse.ply", {25, 100}},        {"stanford-bunny.obj", {5, 25}}, {"rocker-arm.off", {1, 5, 25, 100}},
      {"teapot.obj", {1, 5, 25, 100}}, {"spot.obj", {1, 5, 25, 100}},   {"cow.ply", {1, 5, 25, 100}},
      {"woody.obj", {1, 5, 25, 100}}};
  for (const AssetCase& a : assets) {
    Case c = loadAsset(a.file);
    ASSERT_FALSE(c.mesh.faces.empty()) << a.file;
    for (int n : a.counts) {
      ChartifyOptions o;
      o.charts = n;
      Charts charts = chartify(c.mesh, c.topology, o);
      expectValidCharts(c, n, charts);
    }
  }
}

// Faces that ChartifyOptions::smooth_boundaries would move: sharing two edges with one other chart, not a
// seed, and leaving their own chart a disk (checked by the independent isDisk).
size_t movableTeeth(const Case& c, const Charts& charts) {
  std::vector<uint8_t> is_seed(c.mesh.faces.size(), 0);
  for (const Chart& chart : charts.charts) is_seed[chart.seed_face] = 1;
  size_t teeth = 0;
  for (uint32_t f = 0; f < c.mesh.faces.size(); ++f) {
    const uint32_t a = charts.face_chart[f];
    uint32_t n[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t t = c.topology.twin[3 * f + k];
      n[k] = t == Topology::kNone ? kFree : charts.face_chart[t / 3];
    }
    bool tooth = false;
    for (int k = 0; k < 3; ++k)
      tooth =
          tooth || (n[k] == a && n[(k + 1) % 3] == n[(k + 2) % 3] && n[(k + 1) % 3] != a && n[(k + 1) % 3] != kFree);
    if (!tooth || is_seed[f]) continue;
    std::vector<uint8_t> rest(c.mesh.faces.size(), 0);
    for (uint32_t g : charts.charts[a].faces) rest[g] = g != f;
    teeth += isDisk(c.mesh, c.topology, rest);
  }
  return teeth;
}

// Smoothing leaves no face that could move and shortens the boundaries; without it, the horse has teeth.
TEST(Chartify, SmoothedBoundariesHaveNoMovableTeeth) {
  Case horse = loadAsset("horse.ply");
  ASSERT_FALSE(horse.mesh.faces.empty());
  ChartifyOptions o;
  Charts smooth = chartify(horse.mesh, horse.topology, o);
  o.smooth_boundaries = false;
  Charts rough = chartify(horse.mesh, horse.topology, o);
  expectValidCharts(horse, 25, smooth);
  EXPECT_GT(smooth.smoothed_faces, 0u);
  EXPECT_EQ(rough.smoothed_faces, 0u);
  EXPECT_EQ(movableTeeth(horse, smooth), 0u);
  EXPECT_GT(movableTeeth(horse, rough), 0u);
  auto boundary_length = [&](const Charts& charts) {
    double sum = 0;
    for (const Chart& chart : charts.charts)
      for (size_t k = 0; k < chart.boundary.size(); ++k)
        sum += length(horse.mesh.positions[chart.boundary[k]] -
                      horse.mesh.positions[chart.boundary[(k + 1) % chart.boundary.size()]]);
    return sum;
  };
  EXPECT_LT(boundary_length(smooth), boundary_length(rough));
  std::printf("horse 25 charts: %zu faces moved, %zu movable teeth before, boundary %.4f -> %.4f\n",
              smooth.smoothed_faces, movableTeeth(horse, rough), boundary_length(rough), boundary_length(smooth));
}

// One chart asked of a surface that is no disk: it gets at least two, each a disk.
Charts oneChartAsked(const Case& c) {
  ChartifyOptions o;
  o.charts = 1;
  Charts charts = chartify(c.mesh, c.topology, o);
  EXPECT_GE(charts.charts.size(), 2u) << c.name;
  std::string why;
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << c.name << ": " << why;
  return charts;
}

TEST(Chartify, OneChartOnASphereBecomesAtLeastTwo) {
  Case c = makeCase("icosphere", makeIcosphere(3));
  Charts charts = oneChartAsked(c);
  if (charts.charts.size() == 2) {
    // Two disks share one closed loop with no vertex where three charts meet: its smallest vertex is the
    // only cut-node, and one closed cut-path runs around it.
    ASSERT_EQ(charts.cut_nodes.size(), 1u);
    EXPECT_EQ(charts.cut_nodes[0],
              *std::min_element(charts.charts[0].boundary.begin(), charts.charts[0].boundary.end()));
    ASSERT_EQ(charts.cut_paths.size(), 1u);
    EXPECT_EQ(charts.cut_paths[0].vertices.front(), charts.cut_paths[0].vertices.back());
    EXPECT_EQ(charts.cut_paths[0].vertices.size(), charts.charts[0].boundary.size() + 1);
  }
}

TEST(Chartify, OneChartCoversAnOpenDisk) {
  for (Case c : {makeCase("grid", makeGrid(20, 20)), makeCase("hemisphere", makeHemisphere(10))}) {
    ChartifyOptions o;
    o.charts = 1;
    Charts charts = chartify(c.mesh, c.topology, o);
    EXPECT_EQ(charts.charts.size(), 1u) << c.name;
    std::string why;
    EXPECT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
    // One chart, no other chart: the whole mesh boundary is one closed cut-path around one node.
    ASSERT_EQ(charts.cut_paths.size(), 1u);
    EXPECT_EQ(charts.cut_nodes.size(), 1u);
    EXPECT_EQ(charts.cut_paths[0].right, CutPath::kNoChart);
    EXPECT_EQ(charts.cut_paths[0].vertices.front(), charts.cut_paths[0].vertices.back());
    EXPECT_EQ(charts.cut_nodes[0],
              *std::min_element(charts.charts[0].boundary.begin(), charts.charts[0].boundary.end()));
  }
}

TEST(Chartify, AnAnnulusNeedsTwoCharts) {
  Case c = makeCase("tube", makeCylinderPatch(1.0, 1.0, 7.0, 24, 6));
  oneChartAsked(c);
}

TEST(Chartify, EveryComponentGetsItsOwnCharts) {
  Case c = makeCase("two spheres", twoSpheres());
  const size_t half = c.mesh.faces.size() / 2;
  for (int n : {1, 2, 7}) {
    ChartifyOptions o;
    o.charts = n;
    Charts charts = chartify(c.mesh, c.topology, o);
    std::string why;
    ASSERT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
    size_t first = 0, second = 0;
    for (const Chart& chart : charts.charts) {
      const bool in_first = chart.faces.front() < half;
      EXPECT_EQ(in_first, chart.faces.back() < half) << "a chart spans both components";
      (in_first ? first : second)++;
    }
    EXPECT_GE(first, 2u) << n;  // each closed component needs two disks
    EXPECT_GE(second, 2u) << n;
    EXPECT_GE(first + second, size_t(n));
  }
}

TEST(Chartify, SameSeedGivesTheSameCharts) {
  Case c = makeCase("genus3", makeGenus3(3));
  ChartifyOptions o;
  o.charts = 12;
  o.seed = 7;
  Charts a = chartify(c.mesh, c.topology, o), b = chartify(c.mesh, c.topology, o);
  EXPECT_EQ(a.face_chart, b.face_chart);
  EXPECT_EQ(a.cut_nodes, b.cut_nodes);
  ASSERT_EQ(a.cut_paths.size(), b.cut_paths.size());
  for (size_t i = 0; i < a.cut_paths.size(); ++i) EXPECT_EQ(a.cut_paths[i].vertices, b.cut_paths[i].vertices);
  for (size_t i = 0; i < a.charts.size(); ++i) EXPECT_EQ(a.charts[i].seed_face, b.charts[i].seed_face);
  EXPECT_EQ(a.iterations, b.iterations);
  // Another seed starts elsewhere; it must still give valid disks.
  o.seed = 8;
  Charts d = chartify(c.mesh, c.topology, o);
  std::string why;
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, d, &why)) << why;
}

// build's split: one chart regrown from its seed and a new one, the others kept. Kept charts keep their ids
// and faces, the split chart's faces go to it and the new chart, and every chart is still a valid disk.
TEST(Chartify, RegrowingOneChartKeepsTheOthersAndMakesValidDisks) {
  for (const Case& c : proceduralCases()) {
    ChartifyOptions o;
    o.charts = 12;
    const Charts before = chartify(c.mesh, c.topology, o);
    const uint32_t split = 0;
    const Chart& old = before.charts[split];
    if (old.faces.size() < 4) continue;
    std::vector<uint32_t> seeds;
    for (const Chart& ch : before.charts) seeds.push_back(ch.seed_face);
    const uint32_t extra = old.faces.back() != old.seed_face ? old.faces.back() : old.faces.front();
    seeds.push_back(extra);
    std::vector<uint32_t> fixed = before.face_chart;
    for (uint32_t f : old.faces) fixed[f] = CutPath::kNoChart;
    const Charts after = regrowCharts(c.mesh, c.topology, seeds, fixed, o);
    std::string why;
    EXPECT_TRUE(validateCharts(c.mesh, c.topology, after, &why)) << c.name << ": " << why;
    ASSERT_GE(after.charts.size(), before.charts.size() + 1) << c.name;
    for (uint32_t k = 0; k < before.charts.size(); ++k) {
      if (k == split) continue;
      EXPECT_EQ(after.charts[k].faces, before.charts[k].faces) << c.name << " chart " << k;
    }
    EXPECT_EQ(after.face_chart[extra], before.charts.size()) << c.name;
    for (uint32_t f : old.faces) {
      EXPECT_TRUE(after.face_chart[f] == split || after.face_chart[f] >= before.charts.size()) << c.name;
    }
  }
}

TEST(Chartify, CutPathsMeetAtNodesWhereThreeChartsMeet) {
  Case c = makeCase("icosphere", makeIcosphere(4));
  ChartifyOptions o;
  o.charts = 10;
  Charts charts = chartify(c.mesh, c.topology, o);
  std::string why;
  ASSERT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
  // On a closed surface every node is where at least three charts meet, and each cut-path separates two
  // different charts; the two sides of every chart-adjacency appear in some cut-path.
  std::vector<std::vector<uint32_t>> charts_at(c.mesh.positions.size());
  for (uint32_t f = 0; f < c.mesh.faces.size(); ++f)
    for (uint32_t v : c.mesh.faces[f]) charts_at[v].push_back(charts.face_chart[f]);
  for (uint32_t v : charts.cut_nodes) {
    auto& s = charts_at[v];
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    EXPECT_GE(s.size(), 3u) << "node " << v;
  }
  for (const CutPath& p : charts.cut_paths) {
    EXPECT_NE(p.right, CutPath::kNoChart);
    EXPECT_LT(p.left, p.right);
  }
}

TEST(Chartify, MeshBoundaryPathsHaveNoRightChart) {
  Case c = loadAsset("woody.obj");
  ASSERT_FALSE(c.mesh.faces.empty());
  ChartifyOptions o;
  o.charts = 8;
  Charts charts = chartify(c.mesh, c.topology, o);
  std::string why;
  ASSERT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
  size_t mesh_boundary_edges = 0, on_paths = 0;
  for (uint32_t t : c.topology.twin) mesh_boundary_edges += t == Topology::kNone;
  for (const CutPath& p : charts.cut_paths)
    if (p.right == CutPath::kNoChart) on_paths += p.vertices.size() - 1;
  EXPECT_GT(mesh_boundary_edges, 0u);
  EXPECT_EQ(on_paths, mesh_boundary_edges);
}

TEST(Chartify, ValidateRejectsBrokenCharts) {
  Case c = makeCase("icosphere", makeIcosphere(3));
  ChartifyOptions o;
  o.charts = 6;
  const Charts good = chartify(c.mesh, c.topology, o);
  std::string why;
  ASSERT_TRUE(validateCharts(c.mesh, c.topology, good, &why)) << why;
  {
    Charts bad = good;  // a cut-path dropped: some boundary edges uncovered
    bad.cut_paths.pop_back();
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
  }
  {
    Charts bad = good;  // a cut-path duplicated
    bad.cut_paths.push_back(bad.cut_paths.front());
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
  }
  {
    Charts bad = good;  // sides swapped: the halfedges belong to the other chart
    std::swap(bad.cut_paths.front().left, bad.cut_paths.front().right);
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
  }
  {
    Charts bad = good;  // the boundary loop reversed: clockwise
    std::reverse(bad.charts[0].boundary.begin(), bad.charts[0].boundary.end());
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
  }
  {
    Charts bad = good;  // all faces in one chart: a closed sphere
    std::fill(bad.face_chart.begin(), bad.face_chart.end(), 0u);
    bad.charts.resize(1);
    bad.charts[0].faces.clear();
    for (uint32_t f = 0; f < c.mesh.faces.size(); ++f) bad.charts[0].faces.push_back(f);
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
    EXPECT_NE(why.find("Euler"), std::string::npos) << why;
  }
  {
    Charts bad = good;  // a node dropped
    bad.cut_nodes.erase(bad.cut_nodes.begin());
    EXPECT_FALSE(validateCharts(c.mesh, c.topology, bad, &why));
  }
}

TEST(Chartify, ChartGrowthFromOneSeedPerCubeSideFollowsTheCreases) {
  // λ = 1: growth inside a flat side costs nothing and crossing a crease does, so charts grown from one seed
  // in each side are the six sides.
  Case c = makeCase("cube", makeCube(8));
  const size_t per_side = c.mesh.faces.size() / 6;
  std::vector<uint32_t> seeds;
  for (size_t side = 0; side < 6; ++side) seeds.push_back(static_cast<uint32_t>(side * per_side + per_side / 2 + 3));
  Charts charts = growChartsFromSeeds(c.mesh, c.topology, seeds);
  std::string why;
  ASSERT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
  ASSERT_EQ(charts.charts.size(), 6u);
  for (const Chart& chart : charts.charts) {
    EXPECT_EQ(chart.faces.size(), per_side);
    EXPECT_NEAR(chart.planarity, 0.0, 1e-12);
  }
  // The whole chartification of the cube: valid disks, at least six, and it terminates on its own.
  ChartifyOptions o;
  o.charts = 6;
  Charts all = chartify(c.mesh, c.topology, o);
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, all, &why)) << why;
  EXPECT_GE(all.charts.size(), 6u);
  EXPECT_TRUE(all.converged || all.cycled);
}

TEST(Chartify, IterationCapIsHonouredAndReported) {
  Case c = makeCase("torus", makeTorus(1.0, 0.35, 48, 20));
  ChartifyOptions o;
  o.charts = 12;
  const Charts free_run = chartify(c.mesh, c.topology, o);
  ASSERT_FALSE(free_run.capped);
  EXPECT_NE(free_run.converged, free_run.cycled);
  ASSERT_GT(free_run.iterations, 1) << "needs a mesh that takes more than one round";
  o.max_iterations = free_run.iterations - 1;
  const Charts capped = chartify(c.mesh, c.topology, o);
  EXPECT_TRUE(capped.capped);
  EXPECT_FALSE(capped.converged || capped.cycled);
  EXPECT_EQ(capped.iterations, o.max_iterations);
  EXPECT_EQ(capped.bootstrap_iterations, free_run.bootstrap_iterations);
  std::string why;
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, capped, &why)) << why;
}

TEST(Chartify, CancelStopsWithValidCharts) {
  struct Cancelled : Progress {
    int updates = 0;
    void update(double) override { ++updates; }
    bool cancelled() const override { return true; }
  } progress;
  Case c = makeCase("icosphere", makeIcosphere(3));
  ChartifyOptions o;
  o.charts = 30;
  Charts charts = chartify(c.mesh, c.topology, o, progress);
  EXPECT_TRUE(charts.cancelled);
  EXPECT_EQ(charts.iterations + charts.bootstrap_iterations, 0);
  EXPECT_LT(charts.charts.size(), 30u);
  EXPECT_GT(progress.updates, 0);
  std::string why;
  EXPECT_TRUE(validateCharts(c.mesh, c.topology, charts, &why)) << why;
}

TEST(Chartify, MetricsMatchTheirDefinitions) {
  Case c = makeCase("grid", makeGrid(10, 10));
  ChartifyOptions o;
  o.charts = 1;
  Charts charts = chartify(c.mesh, c.topology, o);
  ASSERT_EQ(charts.charts.size(), 1u);
  const Chart& chart = charts.charts[0];
  // The unit square: area 1, perimeter 4, flat.
  EXPECT_NEAR(chart.area, 1.0, 1e-12);
  EXPECT_NEAR(chart.compactness, 16.0 / (4.0 * std::acos(-1.0)), 1e-12);
  EXPECT_NEAR(chart.planarity, 0.0, 1e-12);
  EXPECT_NEAR(chart.normal.z, 1.0, 1e-12);
  ChartifyMetrics m = measureCharts(charts);
  EXPECT_EQ(m.charts, 1u);
  EXPECT_NEAR(m.max_compactness, chart.compactness, 1e-15);
  EXPECT_EQ(m.max_faces, c.mesh.faces.size());

  Case s = makeCase("icosphere", makeIcosphere(3));
  o.charts = 8;
  Charts sc = chartify(s.mesh, s.topology, o);
  ChartifyMetrics sm = measureCharts(sc);
  double area = 0, weighted = 0;
  for (const Chart& ch : sc.charts) {
    area += ch.area;
    weighted += ch.area * ch.planarity;
    EXPECT_GT(ch.planarity, 0.0);  // a curved chart is not flat
  }
  EXPECT_NEAR(sm.mean_planarity, weighted / area, 1e-12);
  EXPECT_NEAR(area, measureMesh(s.mesh).area, 1e-9 * area);
}

}  // namespace
}  // namespace mcgim
