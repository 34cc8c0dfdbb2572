// Robust builder: every mesh in assets/ and procedural stress meshes (100K tiny components, a needle
// fan, a nearly flat mesh, duplicate overlapping faces, a 1e6 coordinate range) either build a watertight MCGIM
// without NaN or stop with a clear Error. Each case runs in a forked child, so a crash or a hang fails that
// case by name instead of taking the others down. Also replays the fuzzers' regression inputs, and checks that
// a lost device, a failed allocation and GPU work that never finishes give clear errors instead of a hang.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../fuzz/fuzz_build_input.h"
#include "build.h"
#include "frozen_stages.h"
#include "gpu_fixture.h"
#include "mcgim_file.h"
#include "metrics.h"
#include "procedural.h"
#include "reconstruct.h"
#include "remedies.h"
#include "resources.h"

namespace mcgim {
namespace {

namespace fs = std::filesystem;

// What a child reports: "ok ..." (built and every check passed), "error ..." (a clear Error), anything
// else is a failure.
struct Outcome {
  std::string line;
  double seconds = 0;
  bool ok() const { return built() || line.rfind("error", 0) == 0; }
  bool built() const { return line.rfind("ok", 0) == 0; }
};

// A case gets this long before it counts as a hang (MCGIM_ROBUST_TIMEOUT seconds overrides): a backstop far
// above any case's time, not a performance figure.
int timeoutSeconds() {
  const char* env = std::getenv("MCGIM_ROBUST_TIMEOUT");
  return env ? std::max(1, std::atoi(env)) : 300;
}

// Runs `body` in a child process; its one-line answer comes back through a pipe. A signal, a sanitizer
// exit, no answer or no answer in time becomes the outcome's line.
Outcome isolated(const std::function<std::string()>& body) {
  Outcome r;
  std::fflush(stdout);
  std::fflush(stderr);
  int fds[2];
  if (pipe(fds) != 0) return {"harness: pipe failed"};
  auto start = std::chrono::steady_clock::now();
  pid_t pid = fork();
  if (pid < 0) return {"harness: fork failed"};
  if (pid == 0) {
    close(fds[0]);
    std::string line = body();
    for (char& c : line)
      if (c == '\n') c = ' ';
    line += '\n';
    ssize_t written = write(fds[1], line.data(), line.size());
    close(fds[1]);
    std::fflush(stdout);
    _exit(written == ssize_t(line.size()) ? 0 : 3);
  }
  close(fds[1]);
  const auto deadline = start + std::chrono::seconds(timeoutSeconds());
  std::string text;
  bool timed_out = false;
  for (;;) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    int n = poll(&p, 1, int(std::min<long long>(left.count(), 1000)));
    if (n < 0) break;
    if (n == 0) continue;
    char buf[4096];
    ssize_t got = read(fds[0], buf, sizeof buf);
    if (got <= 0) break;
    text.append(buf, size_t(got));
  }
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  while (!text.empty() && text.back() == '\n') text.pop_back();
  if (timed_out)
    r.line = "hang: no result after " + std::to_string(timeoutSeconds()) + " s";
  else if (WIFSIGNALED(status))
    r.line = "crash: signal " + std::to_string(WTERMSIG(status)) + (text.empty() ? "" : " after: " + text);
  else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    r.line = "crash: exit status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  else
    r.line = text.empty() ? "crash: no answer" : text;
  return r;
}

const char* codeName(ErrorCode c) {
  switch (c) {
    case ErrorCode::BadUsage:
      return "BadUsage";
    case ErrorCode::BadInput:
      return "BadInput";
    case ErrorCode::Budget:
      return "Budget";
    case ErrorCode::Topology:
      return "Topology";
    case ErrorCode::Io:
      return "Io";
    case ErrorCode::Vulkan:
      return "Vulkan";
    case ErrorCode::Internal:
      return "Internal";
  }
  return "?";
}

// Empty when the image is sound: undefined samples are NaN in X, Y, Z with kUndefinedChart, defined ones are
// finite with a chart id below chart_count, the §3 normals are finite, and it is watertight against `mesh`.
std::string checkImage(const GeometryImage& image, const Mesh& mesh) {
  if (image.width <= 0 || image.height <= 0 || image.position.size() != image.size() ||
      image.chart.size() != image.size())
    return "malformed image " + std::to_string(image.width) + "x" + std::to_string(image.height);
  for (size_t i = 0; i < image.size(); ++i) {
    const Float3& p = image.position[i];
    if (image.defined(i)) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        return "non-finite defined sample " + std::to_string(i);
      if (image.chart[i] >= image.chart_count) return "chart id out of range at sample " + std::to_string(i);
    } else if (!std::isnan(p[0]) || !std::isnan(p[1]) || !std::isnan(p[2])) {
      return "undefined sample " + std::to_string(i) + " is not NaN";
    }
  }
  Reconstruction rec = reconstruct(image);
  for (const Float3& n : rec.normals)
    if (!std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2])) return "non-finite normal";
  Watertightness w = measureWatertightness(image, measureMesh(mesh));
  if (!w.watertight) return "not watertight: " + w.reason;
  return {};
}

// MCGIM_ROBUST_VERBOSE=1: each stage and its start time (seconds since the case began) on stderr, to tell
// which stage a hang or a slow case is in.
class StageLog : public Progress {
 public:
  void stage(std::string_view name) override {
    double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "  [%7.2f s] %.*s\n", t, int(name.size()), name.data());
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// The child's work: build, then check the image or the error.
std::string buildAndCheck(const Mesh& mesh, const BuildOptions& options) {
  StageLog log;
  auto image = build(mesh, options, std::getenv("MCGIM_ROBUST_VERBOSE") ? static_cast<Progress&>(log) : nullProgress());
  if (!image) {
    const Error& e = image.error();
    if (e.message.empty()) return std::string("empty error message (") + codeName(e.code) + ")";
    if (e.message.find('\n') != std::string::npos) return "multi-line error message";
    if (e.code == ErrorCode::Internal) return "internal error: " + e.message;
    return std::string("error ") + codeName(e.code) + ": " + e.message;
  }
  std::string why = checkImage(*image, mesh);
  if (!why.empty()) return "broken output: " + why;
  return "ok " + std::to_string(image->width) + "x" + std::to_string(image->height) + ", " +
         std::to_string(image->chart_count) + " charts";
}

struct Case {
  std::string name;
  std::function<Mesh()> mesh;  // made in the child, so a generator's crash is the case's crash
  int charts = 10;
  size_t budget = 16384;
  bool optimize = true;
  int outer_iterations = 2;  // §4.6 projections: 2 is the smallest that re-projects once; full runs are the
                             // other tests' job
  double close_holes = CloseHolesOptions{}.min_samples;
};

BuildOptions caseOptions(const Case& c) {
  BuildOptions o;
  o.chartify.charts = c.charts;
  o.pack.budget = c.budget;
  o.optimize_enabled = c.optimize;
  o.optimize.outer_iterations = c.outer_iterations;
  o.close_holes.min_samples = c.close_holes;
  return o;
}

// MCGIM_ROBUST_ONLY=text runs only the cases whose name contains it. must_build: a clear error fails too.
void runCases(const std::vector<Case>& cases, bool must_build = false) {
  const char* only = std::getenv("MCGIM_ROBUST_ONLY");
  for (const Case& c : cases) {
    if (only && c.name.find(only) == std::string::npos) continue;
    Outcome r = isolated([&] {
      Mesh m = c.mesh();
      if (m.faces.empty()) return std::string("error BadInput: the mesh has no faces after clean-up");
      return buildAndCheck(m, caseOptions(c));
    });
    std::printf("%-28s %7.2f s  %s\n", c.name.c_str(), r.seconds, r.line.c_str());
    EXPECT_TRUE(must_build ? r.built() : r.ok()) << c.name << ": " << r.line;
  }
}

Mesh transformed(Mesh m, Vec3 scale, Vec3 offset, const std::string& name) {
  for (Vec3& p : m.positions) p = Vec3{p.x * scale.x, p.y * scale.y, p.z * scale.z} + offset;
  m.source = name;
  return m;
}

Mesh appended(Mesh a, const Mesh& b) {
  uint32_t base = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (Face f : b.faces) a.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  return a;
}

// A sphere listed three times (the same faces again, and a copy on its own vertices at the same positions)
// plus two coplanar grids overlapping by half, crossing the sphere: clean-up must weld and drop the copies,
// and the overlapping sheets stay as two components that intersect each other.
Mesh duplicateOverlapping() {
  Mesh sphere = makeIcosphere(3);
  Mesh m = sphere;
  m.faces.insert(m.faces.end(), sphere.faces.begin(), sphere.faces.end());
  m = appended(std::move(m), sphere);
  m = appended(std::move(m), transformed(makeGrid(12, 12), {2, 2, 1}, {-1, -1, 0}, "grid"));
  m = appended(std::move(m), transformed(makeGrid(12, 12), {2, 2, 1}, {0, -0.5, 0}, "grid"));
  m.source = "duplicate_overlapping";
  LoadReport report;
  Mesh cleaned = cleanMesh(std::move(m), {}, &report);
  if (report.duplicate_faces == 0 || report.welded_vertices == 0) return {};  // the premise of the case
  return cleaned;
}

// Stress cases that build watertight or stop with a clear error (small sizes; `big` for the by-hand run).
std::vector<Case> stressCases(bool big) {
  std::vector<Case> cases;
  cases.push_back({"needle bicone", [big] { return cleanMesh(makeNeedleBicone(big ? 20000 : 2000, 0.05)); }, 10,
                   big ? 65536u : 16384u});
  cases.push_back({"needle fan, open",
                   [big] {
                     Mesh m = makeNeedleBicone(big ? 20000 : 2000, 0.05);
                     m.faces.resize(m.faces.size() / 2 + 1);  // the top fan and one bottom face
                     return cleanMesh(std::move(m));
                   },
                   4, big ? 65536u : 16384u});
  cases.push_back({"nearly flat sphere 1e-6", [] {
                     return cleanMesh(transformed(makeIcosphere(3), {1, 1, 1e-6}, {}, "flat_sphere"));
                   }});
  cases.push_back({"nearly flat sphere 1e-3", [] {
                     return cleanMesh(transformed(makeIcosphere(3), {1, 1, 1e-3}, {}, "flat_sphere"));
                   }});
  cases.push_back({"duplicate overlapping", duplicateOverlapping, 10});
  cases.push_back({"torus scaled 1e6", [] {
                     return cleanMesh(transformed(makeTorus(1, 0.35, 48, 24), {1e6, 1e6, 1e6}, {}, "torus_1e6"));
                   }});
  cases.push_back({"torus scaled 1e-6", [] {
                     return cleanMesh(transformed(makeTorus(1, 0.35, 48, 24), {1e-6, 1e-6, 1e-6}, {}, "torus_1e-6"));
                   }});
  // At the common scale the small sphere's charts get no sample (the sphere was lost); build enlarges them.
  cases.push_back(
      {"sphere + 1e6 sphere", [] {
         Mesh m = appended(makeIcosphere(3), transformed(makeIcosphere(2), {1e6, 1e6, 1e6}, {3e6, 0, 0}, "big"));
         m.source = "sphere_and_big_sphere";
         return cleanMesh(std::move(m));
       }});
  // Many tiny components (before: 280 s, then "no budget up to 944784 works"; the 100K are
  // Robust.MoreChartsThanTheBudgetHoldsAreRefusedAtOnce).
  cases.push_back({"tetrahedra 30", [] { return cleanMesh(makeTetrahedra(30, 0.01)); }, 10, 16384});
  // An open tube 1e6 long of radius 1, 4800 needles (aspect ~1e4): its rims get a fraction of a sample and
  // close.
  cases.push_back({"rod 1e6 long", [] { return cleanMesh(makeCylinderPatch(1, 1e6, 7, 12, 200)); }});
  return cases;
}

// Real models' trouble, made procedurally (seeded, so each mesh is fixed): many small open components; a
// body with missing single faces, fins on its edges (non-manifold edges the loader splits), thin open
// tubes of three sides and lone triangles and pairs; one-face-wide slivers between square holes.
Mesh scattered(Mesh m, double scale, Vec3 at, double turn) {
  const double c = std::cos(turn), s = std::sin(turn);
  for (Vec3& p : m.positions) p = Vec3{c * p.x - s * p.y, s * p.x + c * p.y, p.z} * scale + at;
  return m;
}

Mesh openComponents() {
  std::mt19937_64 rng(3);
  const auto u = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  Mesh m = scattered(makeTorus(1, 0.3, 64, 24), 1, {2, 2, 2}, 0);
  for (int i = 0; i < 40; ++i) {
    Mesh part = i % 3 == 0   ? makeHemisphere(1 + i % 3)
                : i % 3 == 1 ? makeGrid(1 + i % 4, 1)
                             : makeCylinderPatch(0.1, 0.3, 7, 5, 1);
    m = appended(std::move(m), scattered(std::move(part), 0.2 + 0.1 * u(), {4 * u(), 4 * u(), 4 * u()}, 6 * u()));
  }
  m.source = "open_components";
  return cleanMesh(std::move(m));
}

Mesh finsTubesAndLoneTriangles() {
  std::mt19937_64 rng(3);
  const auto u = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  Mesh body = makeIcosphere(2);
  std::vector<Face> kept;
  for (size_t f = 0; f < body.faces.size(); ++f)
    if (f % 37 != 5) kept.push_back(body.faces[f]);  // single-face holes
  body.faces = kept;
  const size_t n = body.faces.size();
  for (size_t f = 0; f < n; f += 9) {  // a fin on an edge: a third face there
    const Face t = body.faces[f];
    body.positions.push_back((body.positions[t[0]] + body.positions[t[1]]) * 0.7);
    body.faces.push_back({t[1], t[0], uint32_t(body.positions.size() - 1)});
  }
  Mesh m = body;
  for (int i = 0; i < 16; ++i)
    m = appended(std::move(m), scattered(makeCylinderPatch(0.02, 0.9, 7, 3, 6), 1,
                                         {std::cos(i * 0.4) * 0.9, std::sin(i * 0.4) * 0.9, -0.7}, 0.4 * i));
  for (int i = 0; i < 10; ++i) {
    Mesh t;
    const Vec3 o{2 * u() - 1, 2 * u() - 1, 1.2 + u()};
    t.positions = {o, o + Vec3{0.05, 0, 0}, o + Vec3{0, 0.05, 0.01}, o + Vec3{0.05, 0.05, 0.02}};
    t.faces = {{0, 1, 2}};
    if (i % 2) t.faces.push_back({1, 3, 2});
    m = appended(std::move(m), t);
  }
  m.source = "fins_tubes_lone_triangles";
  return cleanMesh(std::move(m));
}

Mesh sliversBetweenHoles() {
  Mesh m = makeGrid(60, 60);
  std::vector<Face> kept;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const size_t q = f / 2, x = q % 60, y = q / 60;
    if ((x % 4 == 1 || x % 4 == 2) && (y % 4 == 1 || y % 4 == 2)) continue;  // 2×2-quad holes, 2 quads apart
    kept.push_back(m.faces[f]);
  }
  m.faces = kept;
  m.source = "slivers_between_holes";
  return cleanMesh(std::move(m));
}

// `m` turned by `angle` about the x axis, then moved by `at`.
Mesh tilted(Mesh m, double angle, Vec3 at) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (Vec3& p : m.positions) p = Vec3{p.x, c * p.y - s * p.z, s * p.y + c * p.z} + at;
  return m;
}

// An insect of the kind scans and game assets give (2,958 faces, 60 components and 69 boundary loops after the
// non-manifold split): an ellipsoid body with fins on 46 of its edges (non-manifold edges, split into lone
// triangles, some of them slivers), a head and eyes touching nothing, six open tube legs, two thin tube
// antennae (their rims a few samples around) and two open wings.
Mesh insect() {
  Mesh body = transformed(makeIcosphere(3), {1, 0.35, 0.3}, {0, 0, 0}, "body");
  const size_t body_faces = body.faces.size();
  for (size_t f = 0; f < body_faces; f += 28) {
    const Face t = body.faces[f];
    body.positions.push_back((body.positions[t[0]] + body.positions[t[1]]) * 0.5 + Vec3{0, 0, 0.08});
    body.faces.push_back({t[1], t[0], uint32_t(body.positions.size() - 1)});
  }
  Mesh m = appended(std::move(body), transformed(makeIcosphere(2), {0.22, 0.22, 0.22}, {1.15, 0, 0.05}, "head"));
  for (double side : {-1.0, 1.0}) {
    m = appended(std::move(m), transformed(makeIcosphere(1), {0.05, 0.05, 0.05}, {1.3, side * 0.12, 0.12}, "eye"));
    for (int k = 0; k < 3; ++k)
      m = appended(std::move(m),
                   tilted(makeCylinderPatch(0.025, 0.8, 7, 6, 10), side * 2.3, {-0.4 + 0.4 * k, side * 0.2, -0.1}));
    m = appended(std::move(m), tilted(makeCylinderPatch(0.008, 0.6, 7, 5, 12), side * 0.9, {1.3, side * 0.05, 0.2}));
    Mesh wing = transformed(makeGrid(8, 6), {1, side * 0.9, 0.2}, {-0.5, side * 0.05, 0.3}, "wing");
    if (side < 0)
      for (Face& f : wing.faces) std::swap(f[1], f[2]);
    m = appended(std::move(m), wing);
  }
  m.source = "insect";
  return cleanMesh(std::move(m));
}

// Built at the default settings, §4.6 included: watertight (a clear error is a failure).
TEST(Robust, AnInsectOfTubesFinsAndSmallPartsBuildsWatertightAtTheDefaultSettings) {
  const MeshStats stats = measureMesh(insect());
  ASSERT_GE(stats.components, 50u);  // the premise: the fins split off, every part its own component
  ASSERT_GE(stats.boundary_loops, 60u);
  Case c{"insect", insect, BuildOptions{}.chartify.charts, BuildOptions{}.pack.budget, true};
  c.outer_iterations = BuildOptions{}.optimize.outer_iterations;
  runCases({c}, true);
}

// Lone sliver triangles (corners of 5° to 15°) beside a sphere: each is a chart of its own, which flattened
// isometrically pinches at its sharp corners at every scale. Watertight at 16K, without §4.6.
TEST(Robust, LoneSliverTrianglesBuildWatertight) {
  Case c{"lone slivers",
         [] {
           Mesh m = makeIcosphere(2);
           for (int i = 0; i < 8; ++i) {
             const double corner = (5 + 10 * i / 7.0) * std::numbers::pi / 180, x = 1.5 + 0.3 * i;
             Mesh t;
             t.positions = {{x, 0, 0}, {x + 0.2, 0, 0}, {x + 0.1, 0.1 * std::tan(corner), 0.01 * i}};
             t.faces = {{0, 1, 2}};
             m = appended(std::move(m), t);
           }
           m.source = "lone_slivers";
           return cleanMesh(std::move(m));
         },
         25, 16384, false};
  runCases({c}, true);
}

// Each builds watertight (a clear error is a failure here) at 25 charts and 16K samples, without §4.6.
TEST(Robust, OpenComponentsFinsAndSliversBuildWatertight) {
  std::vector<Case> cases;
  cases.push_back({"open components", openComponents, 25, 16384, false});
  cases.push_back({"fins, tubes, lone triangles", finsTubesAndLoneTriangles, 25, 16384, false});
  cases.push_back({"slivers between holes", sliversBetweenHoles, 25, 16384, false});
  runCases(cases, true);
}

Mesh asset(const std::string& name);

// The bunny with every `stride`-th face removed (from face 3): holes of one face each.
Mesh bunnyWithOneFaceHoles(size_t stride) {
  Mesh m = asset("stanford-bunny.obj");
  std::vector<Face> kept;
  for (size_t f = 0; f < m.faces.size(); ++f)
    if (f % stride != 3) kept.push_back(m.faces[f]);
  m.faces = kept;
  return cleanMesh(std::move(m));
}

// A mesh hole of one missing face gets about as many samples around it as the face has (4–6 at the default
// budget), too few to stay open when zippered. Kept open (close_holes 0), build enlarges the charts around
// such holes before packing: the bunny with five faces removed is watertight at the default budget.
TEST(Robust, OneFaceHolesKeptOpenBuildWatertightAtTheDefaultBudget) {
  Case c{"bunny, 5 one-face holes kept", [] { return bunnyWithOneFaceHoles(14000); }, BuildOptions{}.chartify.charts,
         BuildOptions{}.pack.budget, false};
  c.close_holes = 0;
  runCases({c}, true);
}

// With holes in nearly every chart, enlarging the charts around them enlarges them all, and the holes stay as
// coarse as before: the bunny with 69 one-face holes kept open fails at the default settings. build closes the
// holes too small for the budget instead (nearly all here; a larger face's hole stays open, its chart enlarged):
// watertight with the holes left open, the image naming those it closed, and within 1 dB (against the holed
// input, which the fills do not follow) of the bunny's own build.
TEST(Robust, ManySmallHolesCloseAndBuildWatertightAtTheDefaultSettings) {
  const Mesh bunny = asset("stanford-bunny.obj");
  const Mesh holed = bunnyWithOneFaceHoles(1000);
  const size_t holes = measureMesh(holed).boundary_loops - measureMesh(bunny).boundary_loops;
  ASSERT_GE(holes, 60u);
  BuildReport report;
  auto image = build(holed, BuildOptions{}, nullProgress(), &report);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_GE(report.closed_holes, holes * 9 / 10);
  EXPECT_LE(report.closed_holes, holes);
  EXPECT_EQ(closedHoles(*image), report.closed_holes);
  EXPECT_EQ(checkImage(*image, holed), "");  // boundary loops: the holed bunny's less those closed
  auto plain = build(bunny, BuildOptions{});
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(closedHoles(*plain), 0u);  // the bunny's own holes are large
  CompareOptions co;
  co.samples = 400000;
  const double closed_psnr = compareSurfaces(holed, {}, reconstructionMesh(*image, true), {}, co).geometry_psnr;
  const double plain_psnr = compareSurfaces(bunny, {}, reconstructionMesh(*plain, true), {}, co).geometry_psnr;
  std::printf("geometry PSNR %.2f dB, %zu of %zu holes closed; the bunny's own %.2f dB\n", closed_psnr,
              report.closed_holes, holes, plain_psnr);
  EXPECT_GT(closed_psnr, plain_psnr - 1.0);
}

// Cases that end in a clear Budget error, but only after build's search for a working budget: the unit sphere
// at a 1e6 offset (float samples resolve 1/16 of its radius) 105 s, "no budget up to 944784 works".
std::vector<Case> slowErrors() {
  std::vector<Case> cases;
  cases.push_back({"sphere at 1e6 offset", [] {
                     return cleanMesh(transformed(makeIcosphere(3), {1, 1, 1}, {1e6, -1e6, 1e6}, "sphere_far"));
                   }});
  return cases;
}

std::vector<Case> assetCases(size_t budget, int charts);

std::vector<Case> assetCases(size_t budget, int charts) {
  std::vector<Case> cases;
  for (const char* name : {"woody.obj", "cow.ply", "teapot.obj", "spot.obj", "spot.glb", "fandisk.obj", "fandisk.gltf",
                           "rocker-arm.off", "stanford-bunny.obj", "horse.ply"}) {
    std::string path = std::string(MCGIM_ASSETS_DIR) + "/" + name;
    cases.push_back({name,
                     [path] {
                       auto m = loadMesh(path);
                       return m ? std::move(*m) : Mesh{};
                     },
                     charts, budget});
  }
  return cases;
}

TEST(Robust, StressMeshesBuildWatertightOrStopWithAClearError) { runCases(stressCases(false)); }

TEST(Robust, EveryAssetBuildsWatertightOrStopsWithAClearError) {
  for (const auto& entry : fs::directory_iterator(MCGIM_ASSETS_DIR)) {
    std::string ext = entry.path().extension().string();
    if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".gltf" && ext != ".glb") continue;
    bool listed = false;
    for (const Case& c : assetCases(0, 0)) listed |= c.name == entry.path().filename().string();
    EXPECT_TRUE(listed) << entry.path() << " is not in assetCases";
  }
  runCases(assetCases(16384, 25));
}

// Options of an unoptimized build (the stages a remedy changes are before §4.6).
BuildOptions unoptimized(int charts, size_t budget) {
  BuildOptions o;
  o.chartify.charts = charts;
  o.pack.budget = budget;
  o.optimize_enabled = false;
  return o;
}

Mesh asset(const std::string& name) {
  auto m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + name);
  EXPECT_TRUE(m) << name << ": " << (m ? "" : m.error().message);
  return m ? std::move(*m) : Mesh{};
}

// §4.4 "some discretized charts could become annuli for coarse samplings": the bunny at 16K with 10 charts has
// charts that pinch at the common scale (a Budget error without enlargement); build gives them a larger scale.
TEST(Robust, ChartsTooCoarseAtTheCommonScaleAreEnlarged) {
  Mesh bunny = asset("stanford-bunny.obj");
  BuildOptions o = unoptimized(10, 16384);
  o.pack.grow_charts = false;  // so only enlargement sets a chart's scale above the common one
  BuildReport report;
  BuildArtifacts a;
  auto image = build(bunny, o, nullProgress(), &report, &a);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(checkImage(*image, bunny), "");
  EXPECT_GT(report.enlarged_charts, 0u);
  EXPECT_GT(report.largest_chart_scale, 1.0);
  EXPECT_LE(size_t(image->width) * size_t(image->height), o.pack.budget);
  size_t larger = 0;
  for (const ChartPlacement& p : a.layout.placements) {
    EXPECT_GE(p.scale, a.layout.scale);
    larger += p.scale > a.layout.scale;
  }
  EXPECT_EQ(larger, report.enlarged_charts);
}

// The bunny chartified into 25 charts and parametrized (build's defaults) and packed at 16K and 32K samples: the
// frozen input of the tests that rebuild a defect of those layouts.
const std::string kFrozenBunny = std::string(MCGIM_TEST_DATA_DIR) + "/bunny_25_charts.frozen";

// Writes those frozen inputs from today's chartify → parametrize → pack. Run it by hand, and check that the
// tests reading them still show their defect, only where those stages change on purpose:
//   build/tests/test_robust --gtest_also_run_disabled_tests --gtest_filter='*FreezeTheBunnysStages*'
TEST(Robust, DISABLED_FreezeTheBunnysStages) {
  Mesh bunny = asset("stanford-bunny.obj");
  const Topology topology = buildTopology(bunny);
  const BuildOptions o = unoptimized(25, 16384);
  FrozenStages s;
  s.charts = chartify(bunny, topology, o.chartify);
  s.atlas = parametrize(bunny, s.charts, o.parametrize);
  for (size_t budget : {size_t(16384), size_t(32768)}) {
    PackOptions po = o.pack;
    po.budget = budget;
    po.chart_scale = detail::smallHoleChartScale(bunny, topology, s.charts, s.atlas, po.budget);
    auto layout = pack(bunny, s.charts, s.atlas, po);
    ASSERT_TRUE(layout) << layout.error().message;
    s.layouts.push_back(*layout);
  }
  ASSERT_TRUE(writeFrozenStages(kFrozenBunny, bunny, s));
  auto back = readFrozenStages(kFrozenBunny, bunny, topology);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->charts.face_chart, s.charts.face_chart);
  ASSERT_EQ(back->charts.charts.size(), s.charts.charts.size());
  for (size_t c = 0; c < s.charts.charts.size(); ++c)
    EXPECT_EQ(back->charts.charts[c].boundary, s.charts.charts[c].boundary) << c;
  EXPECT_EQ(back->charts.cut_paths.size(), s.charts.cut_paths.size());
  ASSERT_EQ(back->layouts.size(), 2u);
  for (size_t k = 0; k < 2; ++k) EXPECT_EQ(back->layouts[k].defined_samples, s.layouts[k].defined_samples);
}

// A chart whose uv nearly touches itself is sampled across the gap at any scale, and zipper then matches a
// cut-path to the wrong part of its boundary (the bunny's frozen 25 charts packed at 32K;
// SampleZipper.ZipperRefuses... shows the samples it would move). The recovery splits such charts and the
// image is watertight and accurate.
TEST(Robust, ChartsSampledAcrossAUvGapAreSplit) {
  Mesh bunny = asset("stanford-bunny.obj");
  const BuildOptions o = unoptimized(25, 32768);
  BuildArtifacts a;
  a.topology = buildTopology(bunny);
  auto frozen = readFrozenStages(kFrozenBunny, bunny, a.topology);
  ASSERT_TRUE(frozen) << frozen.error().message;
  ASSERT_EQ(frozen->layouts.size(), 2u);
  const Layout& at32k = frozen->layouts[1];
  ASSERT_LE(size_t(at32k.width) * at32k.height, 32768u);
  auto sampled = sample(bunny, frozen->charts, frozen->atlas, at32k);
  ASSERT_TRUE(sampled) << sampled.error().message;
  auto first = zipper(bunny, a.topology, frozen->charts, *sampled);
  ASSERT_FALSE(first);
  EXPECT_EQ(first.error().remedy, Error::Remedy::Split) << first.error().message;

  a.charts = frozen->charts;
  a.atlas = frozen->atlas;
  detail::Recovery recovery;
  recovery.restart = [&](const BuildArtifacts& now, double last_scale) {
    PackOptions po = o.pack;
    po.start_scale_hint = last_scale;
    po.chart_scale = detail::smallHoleChartScale(bunny, now.topology, now.charts, now.atlas, po.budget);
    return po;
  };
  recovery.max_splits = 4;
  recovery.accept_far_moves = false;
  ParamCache maps;
  detail::RecoveryReport recovered;
  auto z = detail::packSampleZipper(bunny, o, recovery, a, maps, recovered, nullptr, nullProgress(), at32k);
  ASSERT_TRUE(z) << z.error().message;
  EXPECT_GT(recovered.split_charts, 0u);
  EXPECT_FALSE(recovered.far_moves_accepted);
  EXPECT_EQ(a.charts.charts.size(), frozen->charts.charts.size() + recovered.split_charts);
  GeometryImage image = detail::finishImage(std::move(*z), bunny, a, o);
  EXPECT_EQ(checkImage(image, bunny), "");
  CompareOptions co;
  co.samples = 400000;
  DistanceReport d = compareSurfaces(bunny, {}, reconstructionMesh(image, true), {}, co);
  EXPECT_GT(d.geometry_psnr, 72.0);
  EXPECT_GT(d.normal_psnr, 30.0);
}

// BuildOptions::seed_tries: every seed is packed, the one whose packing holds the most samples is built, and
// the result is the plain build of that seed (same samples, the header naming it). Woody, 4K, 10 charts.
TEST(Robust, SeedTriesBuildTheSeedWhosePackingHoldsTheMostSamples) {
  Mesh woody = asset("woody.obj");
  BuildOptions o = unoptimized(10, 4096);
  o.seed_tries = 4;
  BuildReport report;
  auto image = build(woody, o, nullProgress(), &report);
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_EQ(report.seed_tries.size(), 4u);
  size_t most = 0;
  for (size_t k = 0; k < 4; ++k) {
    const SeedTry& t = report.seed_tries[k];
    EXPECT_EQ(t.seed, o.chartify.seed + k);
    // Each try is that seed's own chartify → parametrize → pack.
    ChartifyOptions co = o.chartify;
    co.seed = t.seed;
    Topology topology = buildTopology(woody);
    Charts charts = chartify(woody, topology, co);
    auto layout = pack(woody, charts, parametrize(woody, charts, o.parametrize), o.pack);
    ASSERT_TRUE(layout) << layout.error().message;
    EXPECT_EQ(t.defined_samples, layout->defined_samples) << "seed " << t.seed;
    most = std::max(most, t.defined_samples);
  }
  const auto winner = std::find_if(report.seed_tries.begin(), report.seed_tries.end(),
                                   [&](const SeedTry& t) { return t.defined_samples == most; });
  EXPECT_EQ(report.seed, winner->seed) << "the first seed with the most samples";
  BuildOptions plain = o;
  plain.seed_tries = 1;
  plain.chartify.seed = report.seed;
  auto same = build(woody, plain);
  ASSERT_TRUE(same) << same.error().message;
  ASSERT_EQ(image->position.size(), same->position.size());
  // Bit for bit (undefined samples are NaN, which == would call different).
  EXPECT_EQ(std::memcmp(image->position.data(), same->position.data(), image->position.size() * sizeof(Float3)), 0);
  EXPECT_EQ(image->chart, same->chart);
  for (const SeedTry& t : report.seed_tries)
    std::printf("seed %llu: %zu defined samples, %.2f%%\n", (unsigned long long)t.seed, t.defined_samples,
                100 * t.packing_efficiency);
  EXPECT_EQ(image->attributes.at("options"), same->attributes.at("options"));
  EXPECT_NE(image->attributes.at("options").find("seed=" + std::to_string(report.seed)), std::string::npos);
}

// Counts the stages build enters by name.
class StageCount : public Progress {
 public:
  void stage(std::string_view name) override { ++counts_[std::string(name)]; }
  int operator[](const std::string& name) const {
    auto it = counts_.find(name);
    return it == counts_.end() ? 0 : it->second;
  }

 private:
  std::map<std::string, int> counts_;
};

// More charts than the budget can hold (100K tetrahedra are 200K charts, each needing at least 3 samples and
// a gutter) is a Budget error at once, naming the chart count, without a scale walk or a budget search.
TEST(Robust, MoreChartsThanTheBudgetHoldsAreRefusedAtOnce) {
  Mesh m = cleanMesh(makeTetrahedra(100000, 0.01));
  StageCount stages;
  auto image = build(m, unoptimized(10, 65536), stages);
  ASSERT_FALSE(image);
  EXPECT_EQ(image.error().code, ErrorCode::Budget);
  EXPECT_NE(image.error().message.find("200000 charts need more than 1600000 samples"), std::string::npos)
      << image.error().message;
  EXPECT_EQ(stages["pack"], 1);
  EXPECT_EQ(stages["budget search"], 0);
}

// A tetrahedron in two charts pinches at a sharp corner of the one-triangle chart at every scale: enlarging
// a chart that dominates the atlas changes nothing, so the error comes back word for word and build stops
// enlarging (it packed 13 times before). budget_search_seconds = 0 reports the error without a search.
TEST(Robust, ABudgetErrorThatEnlargingDoesNotChangeEndsTheEnlargements) {
  Mesh m = cleanMesh(makeTetrahedra(1, 0.01));
  BuildOptions o = unoptimized(2, 16384);
  o.budget_search_seconds = 0;
  StageCount stages;
  auto image = build(m, o, stages);
  if (image) {
    EXPECT_EQ(checkImage(*image, m), "");
    return;
  }
  EXPECT_EQ(image.error().code, ErrorCode::Budget);
  EXPECT_LE(stages["pack"], 3) << image.error().message;
  EXPECT_EQ(stages["budget search"], 0);
}

// Records when the budget search began.
class SearchClock : public Progress {
 public:
  void stage(std::string_view name) override {
    if (name == "budget search") began = std::chrono::steady_clock::now();
  }
  std::optional<std::chrono::steady_clock::time_point> began;
};

// The budget search's bound is a bound on the command: the budget being tried when it passes stops too. 30
// tetrahedra pinch at their corners at every budget, and each budget tried runs up to two dozen enlargements
// (seconds): the build answers within a second of the bound, 8 s after it began or 2 s after the search began.
TEST(Robust, TheBudgetSearchEndsTheCommandAtItsBound) {
  const Mesh m = cleanMesh(makeTetrahedra(30, 0.01));
  BuildOptions o = unoptimized(10, 4096);
  o.budget_search_seconds = 8;
  SearchClock clock;
  const auto start = std::chrono::steady_clock::now();
  auto image = build(m, o, clock);
  const auto end = std::chrono::steady_clock::now();
  ASSERT_FALSE(image);
  EXPECT_EQ(image.error().code, ErrorCode::Budget);
  ASSERT_TRUE(clock.began) << image.error().message;
  const double before = std::chrono::duration<double>(*clock.began - start).count();
  const double search = std::chrono::duration<double>(end - *clock.began).count();
  std::printf("remedies %.2f s, search %.2f s: %s\n", before, search, image.error().message.c_str());
  EXPECT_LT(search, std::max(2.0, 8 - before) + 1.0) << image.error().message;
}

// The watertightness acceptance matrix through `mcgim build` (no §4.6 optimization): every mesh at 16K, 64K and
// 256K samples with 10, 25 and 50 charts, watertight, with its geometry PSNR printed. By hand (about 20
// minutes): --gtest_also_run_disabled_tests --gtest_filter=*Matrix*; subsets: MCGIM_MATRIX_MESHES="horse bunny",
// MCGIM_MATRIX_BUDGETS="16384", MCGIM_MATRIX_CHARTS="25".
TEST(Robust, DISABLED_AcceptanceMatrix) {
  std::vector<std::pair<std::string, std::function<Mesh()>>> meshes = {
      {"sphere", [] { return makeIcosphere(4); }},
      {"torus", [] { return makeTorus(1.0, 0.35, 64, 32); }},
      {"genus3", [] { return makeGenus3(4); }},
      {"horse", [] { return asset("horse.ply"); }},
      {"rocker-arm", [] { return asset("rocker-arm.off"); }},
      {"spot", [] { return asset("spot.obj"); }},
      {"fandisk", [] { return asset("fandisk.obj"); }},
      {"bunny", [] { return asset("stanford-bunny.obj"); }},
      {"teapot", [] { return asset("teapot.obj"); }},
      {"cow", [] { return asset("cow.ply"); }},
      {"woody", [] { return asset("woody.obj"); }},
  };
  auto list = [](const char* env, const std::string& fallback) {
    const char* v = std::getenv(env);
    std::istringstream in(v ? v : fallback);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
  };
  const std::vector<std::string> names = list("MCGIM_MATRIX_MESHES", "");
  const std::vector<std::string> budgets = list("MCGIM_MATRIX_BUDGETS", "16384 65536 262144");
  const std::vector<std::string> chart_counts = list("MCGIM_MATRIX_CHARTS", "10 25 50");
  int pass = 0, total = 0;
  for (auto& [name, make] : meshes) {
    if (!names.empty() && std::find(names.begin(), names.end(), name) == names.end()) continue;
    const Mesh mesh = make();
    for (const std::string& budget : budgets)
      for (const std::string& charts : chart_counts) {
        const BuildOptions o = unoptimized(std::stoi(charts), std::stoul(budget));
        BuildReport report;
        const auto t0 = std::chrono::steady_clock::now();
        auto image = build(mesh, o, nullProgress(), &report);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::string why = image ? checkImage(*image, mesh) : image.error().message;
        double psnr = 0;
        if (image) {
          CompareOptions co;
          co.samples = 200000;
          psnr = compareSurfaces(mesh, {}, reconstructionMesh(*image, true), {}, co).geometry_psnr;
        }
        const bool ok = why.empty();
        pass += ok;
        ++total;
        std::printf("%-10s %6s %2s  %-4s %6.2f s  %5.1f dB  charts %zu (split +%zu, enlarged %zu)  %s\n", name.c_str(),
                    budget.c_str(), charts.c_str(), ok ? "ok" : "FAIL", seconds, psnr, report.chartify.charts,
                    report.split_charts, report.enlarged_charts, why.c_str());
        std::fflush(stdout);
      }
  }
  std::printf("%d / %d watertight\n", pass, total);
  EXPECT_EQ(pass, total);
}

// Bigger variants, by hand: ./test_robust --gtest_also_run_disabled_tests --gtest_filter=*DISABLED_*
TEST(Robust, DISABLED_StressMeshesAtFullSize) { runCases(stressCases(true)); }
TEST(Robust, DISABLED_SlowBudgetErrorsAreClear) { runCases(slowErrors()); }
TEST(Robust, DISABLED_EveryAssetAtTheDefaultBudget) {
  std::vector<Case> cases = assetCases(65536, 25);
  for (Case& c : cases) c.optimize = true;
  runCases(cases);
}

// The harness itself: a crash and a hang in a case are reported, not fatal.
TEST(Robust, IsolationReportsCrashesAndHangs) {
  Outcome crash = isolated([]() -> std::string { std::abort(); });
  EXPECT_EQ(crash.line.rfind("crash", 0), 0u) << crash.line;
  setenv("MCGIM_ROBUST_TIMEOUT", "1", 1);
  Outcome hang = isolated([]() -> std::string {
    for (;;) pause();
  });
  unsetenv("MCGIM_ROBUST_TIMEOUT");
  EXPECT_EQ(hang.line.rfind("hang", 0), 0u) << hang.line;
  Outcome fine = isolated([] { return std::string("ok"); });
  EXPECT_TRUE(fine.ok()) << fine.line;
}

std::vector<char> slurp(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Every input a fuzzer once crashed on (fuzz/regressions/<harness>/) is now refused with a one-line error or
// loads into finite, in-range data; builder inputs build watertight or stop with a clear error.
TEST(Robust, FuzzRegressionInputsLoadOrFailCleanly) {
  const fs::path root = fs::path(MCGIM_TEST_DATA_DIR) / ".." / ".." / "fuzz" / "regressions";
  ASSERT_TRUE(fs::is_directory(root)) << root;
  size_t files = 0;
  for (const auto& dir : fs::directory_iterator(root)) {
    const std::string harness = dir.path().filename().string();
    for (const auto& entry : fs::directory_iterator(dir.path())) {
      const std::string path = entry.path().string();
      ++files;
      Outcome r = isolated([&]() -> std::string {
        if (harness == "build") {
          std::vector<char> bytes = slurp(path);
          auto in = fuzz::decodeBuildInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
          return in ? buildAndCheck(in->mesh, in->options) : std::string("ok (nothing to build)");
        }
        if (harness == "exr") {
          auto image = readMcgim(path);
          if (!image)
            return image.error().message.find('\n') == std::string::npos ? "error " + image.error().message
                                                                         : "multi-line error";
          return "ok";
        }
        auto mesh = loadMesh(path);
        if (!mesh)
          return mesh.error().message.find('\n') == std::string::npos ? "error " + mesh.error().message
                                                                      : "multi-line error";
        for (const Vec3& p : mesh->positions)
          if (!isFinite(p)) return std::string("loaded a non-finite coordinate");
        for (const Face& f : mesh->faces)
          for (uint32_t v : f)
            if (v >= mesh->positions.size()) return std::string("loaded an index out of range");
        return std::string("ok");
      });
      std::printf("%-60s %s\n", (harness + "/" + entry.path().filename().string()).c_str(), r.line.c_str());
      EXPECT_TRUE(r.ok()) << path << ": " << r.line;
    }
  }
  EXPECT_GE(files, 1u);
}

// ---------------------------------------------------------------------------------------------------------
// Vulkan, on lavapipe with the validation layers: errors, never a hang, and no validation message.

using test::kLavapipeEnvironment;

std::unique_ptr<Device> validatedDevice() {
  EXPECT_TRUE(kLavapipeEnvironment);
  DeviceOptions o;
  o.validation = true;
  auto d = createDevice(o);
  EXPECT_TRUE(d) << (d ? "" : d.error().message);
  return d ? std::move(*d) : nullptr;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(RobustVulkan, LostDeviceRefusesLaterWorkWithAClearError) {
  auto dev = validatedDevice();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(submitAndWait(*dev, [](VkCommandBuffer) {}));
  dev->inject_submit_failure = VK_ERROR_DEVICE_LOST;
  Status s = submitAndWait(*dev, [](VkCommandBuffer) {});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::Vulkan);
  EXPECT_TRUE(has(s.error().message, "device was lost")) << s.error().message;
  EXPECT_TRUE(dev->lost);
  Status again = submitAndWait(*dev, [](VkCommandBuffer) {});
  ASSERT_FALSE(again);
  EXPECT_TRUE(has(again.error().message, "VK_ERROR_DEVICE_LOST")) << again.error().message;
  auto buffer = createBuffer(*dev, 256, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
  ASSERT_FALSE(buffer);
  EXPECT_TRUE(has(buffer.error().message, "device was lost")) << buffer.error().message;
  EXPECT_EQ(dev->messageCount(), 0u);
}

TEST(RobustVulkan, FailedAllocationsAreClearErrorsAndLeaveTheDeviceUsable) {
  auto dev = validatedDevice();
  ASSERT_TRUE(dev);
  dev->inject_allocation_failure = VK_ERROR_OUT_OF_DEVICE_MEMORY;
  auto refused = createBuffer(*dev, 1 << 20, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::Vulkan);
  EXPECT_TRUE(has(refused.error().message, "VK_ERROR_OUT_OF_DEVICE_MEMORY")) << refused.error().message;
  EXPECT_TRUE(has(refused.error().message, "1048576")) << refused.error().message;
  auto huge = createBuffer(*dev, VkDeviceSize(1) << 62, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Readback);
  ASSERT_FALSE(huge);
  EXPECT_TRUE(has(huge.error().message, std::to_string(VkDeviceSize(1) << 62))) << huge.error().message;
  EXPECT_FALSE(createBuffer(*dev, 0, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device));
  auto no_side = createImage(*dev, 0, 16, VK_FORMAT_R8G8B8A8_UNORM, VK_IMAGE_USAGE_SAMPLED_BIT);
  ASSERT_FALSE(no_side);
  auto wide = createImage(*dev, 1u << 30, 16, VK_FORMAT_R8G8B8A8_UNORM, VK_IMAGE_USAGE_SAMPLED_BIT);
  ASSERT_FALSE(wide);
  EXPECT_TRUE(has(wide.error().message, "maxImageDimension2D") || has(wide.error().message, "per side"))
      << wide.error().message;
  EXPECT_FALSE(dev->lost);
  auto fine = createBuffer(*dev, 1 << 20, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Readback);
  EXPECT_TRUE(fine) << (fine ? "" : fine.error().message);
  EXPECT_EQ(dev->messageCount(), 0u);
}

// The submission waits for an event the host sets only after submitAndWait has given up: the wait must end
// at fence_timeout_ns with an error, and the device must then refuse work until it is recreated.
TEST(RobustVulkan, GpuWorkThatDoesNotFinishTimesOutInsteadOfHanging) {
  auto dev = validatedDevice();
  ASSERT_TRUE(dev);
  dev->fence_timeout_ns = 200'000'000;
  VkEventCreateInfo event_info{VK_STRUCTURE_TYPE_EVENT_CREATE_INFO};
  VkEvent event = VK_NULL_HANDLE;
  ASSERT_EQ(vkCreateEvent(dev->device, &event_info, nullptr, &event), VK_SUCCESS);
  auto start = std::chrono::steady_clock::now();
  Status s = submitAndWait(*dev, [&](VkCommandBuffer cmd) {
    vkCmdWaitEvents(cmd, 1, &event, VK_PIPELINE_STAGE_HOST_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, nullptr, 0, nullptr,
                    0, nullptr);
  });
  double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::Vulkan);
  EXPECT_TRUE(has(s.error().message, "did not finish within 0.2 s")) << s.error().message;
  EXPECT_GE(waited, 0.2);
  EXPECT_TRUE(dev->lost);
  EXPECT_FALSE(submitAndWait(*dev, [](VkCommandBuffer) {}));
  ASSERT_EQ(dev->abandoned.size(), 1u);
  vkSetEvent(dev->device, event);
  EXPECT_EQ(vkWaitForFences(dev->device, 1, &dev->abandoned[0].first, VK_TRUE, 60'000'000'000ull), VK_SUCCESS);
  vkDestroyEvent(dev->device, event, nullptr);
  EXPECT_EQ(dev->messageCount(), 0u);
}

TEST(RobustVulkan, BadGpuTimeoutSettingIsRefused) {
  ASSERT_TRUE(kLavapipeEnvironment);
  setenv("MCGIM_GPU_TIMEOUT", "soon", 1);
  auto d = createDevice({});
  unsetenv("MCGIM_GPU_TIMEOUT");
  ASSERT_FALSE(d);
  EXPECT_TRUE(has(d.error().message, "MCGIM_GPU_TIMEOUT")) << d.error().message;
}

}  // namespace
}  // namespace mcgim
