// Scenes (scene.h): the JSON scene file's checks and defaults, instance transforms, the grid layout, scene
// bounds, the mesh cache's file name and reading the sources' level chains.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mcgim_file.h"
#include "scene.h"

namespace mcgim {
namespace {

namespace fs = std::filesystem;

// A private folder for one test, removed at its end; files in it hold whatever the test writes.
class SceneFiles : public testing::Test {
 protected:
  void SetUp() override {
    const std::string test = testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / ("mcgim_test_scene_" + std::to_string(::getpid()) + "_" + test);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Writes `bytes` to dir/name (creating its folder) and returns the path.
  std::string write(const std::string& name, const std::string& bytes) const {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << bytes;
    return path.string();
  }
  std::string scenePath() const { return (dir_ / "scene.json").string(); }
  Result<Scene> parse(const std::string& json) const { return parseScene(json, scenePath()); }

  fs::path dir_;
};

constexpr double kPi = 3.14159265358979323846;

// The quaternion of a rotation by `degrees` about the unit `axis`.
std::array<double, 4> axisAngle(Vec3 axis, double degrees) {
  const double half = degrees * kPi / 360;
  return {axis.x * std::sin(half), axis.y * std::sin(half), axis.z * std::sin(half), std::cos(half)};
}

void expectNear(Vec3 a, Vec3 b, double tolerance = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

// parseScene refuses `json` with BadInput, one line naming scene.json and `key_path`.
void expectRefused(const Result<Scene>& scene, const std::string& key_path, const std::string& why = "") {
  ASSERT_FALSE(scene.ok()) << key_path;
  EXPECT_EQ(scene.error().code, ErrorCode::BadInput) << scene.error().message;
  const std::string& message = scene.error().message;
  EXPECT_NE(message.find("scene.json: " + key_path), std::string::npos) << message;
  EXPECT_NE(message.find(why), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST_F(SceneFiles, AValidSceneSharesSourcesNormalizesTheRotationAndFillsDefaults) {
  write("horse.exr", "");
  write("meshes/bunny.obj", "");
  auto scene = parse(R"({
    "instances": [
      {"mcgim": "horse.exr", "rotation": [0, 0, 0, 1.0005]},
      {"mesh": "meshes/bunny.obj", "translation": [0.3, 0, 0]},
      {"mcgim": "meshes/../horse.exr", "scale": 2, "rotation": [0, 0, 0.7071, 0.7071]},
      {"mesh": ")" + (dir_ / "meshes/bunny.obj").string() +
                     R"("}
    ],
    "camera": {"eye": [0, 0.1, 1], "target": [0, 0, 0]}
  })");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->path, scenePath());
  ASSERT_EQ(scene->sources.size(), 2u);
  EXPECT_EQ(scene->sources[0].path, (dir_ / "horse.exr").lexically_normal().string());
  EXPECT_EQ(scene->sources[0].kind, SourceKind::Mcgim);
  EXPECT_EQ(scene->sources[1].path, (dir_ / "meshes/bunny.obj").lexically_normal().string());
  EXPECT_EQ(scene->sources[1].kind, SourceKind::Mesh);
  ASSERT_EQ(scene->instances.size(), 4u);
  const std::vector<size_t> sources = {0, 1, 0, 1};
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(scene->instances[i].source, sources[i]);
  const SceneTransform& first = scene->instances[0].transform;
  EXPECT_EQ(first.translation, (Vec3{0, 0, 0}));
  EXPECT_EQ(first.rotation, (std::array<double, 4>{0, 0, 0, 1}));
  EXPECT_EQ(first.scale, 1);
  EXPECT_EQ(scene->instances[1].transform.translation, (Vec3{0.3, 0, 0}));
  const std::array<double, 4>& q = scene->instances[2].transform.rotation;
  EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1, 1e-15);
  EXPECT_NEAR(q[2], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(scene->instances[2].transform.scale, 2);
  ASSERT_TRUE(scene->camera.has_value());
  EXPECT_EQ(scene->camera->eye, (Vec3{0, 0.1, 1}));
  EXPECT_EQ(scene->camera->target, (Vec3{0, 0, 0}));
  EXPECT_EQ(scene->camera->up, (Vec3{0, 1, 0}));
  EXPECT_EQ(scene->camera->fov_deg, 40);
}

TEST_F(SceneFiles, ASceneWithoutACameraHasNone) {
  write("horse.exr", "");
  auto scene = parse(R"({"instances": [{"mcgim": "horse.exr"}]})");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_FALSE(scene->camera.has_value());
}

TEST_F(SceneFiles, UnknownKeysAreRefusedNamingTheKeyPath) {
  write("horse.exr", "");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}], "lights": []})"), "lights", "unknown key");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}, {"mcgim": "horse.exr", "colour": 1}]})"),
                "instances[1].colour", "unknown key");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}],
                          "camera": {"eye": [0, 0, 1], "target": [0, 0, 0], "near": 0.1}})"),
                "camera.near", "unknown key");
}

TEST_F(SceneFiles, InstanceFilesAreCheckedWhenParsed) {
  write("horse.exr", "");
  write("bunny.obj", "");
  write("other.json", R"({"instances": [{"mcgim": "horse.exr"}]})");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr", "mesh": "bunny.obj"}]})"), "instances[0]",
                "both mcgim and mesh");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}, {"scale": 2}]})"), "instances[1]",
                "expected mcgim or mesh");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}, {"mesh": "meshes/bunny.obj"}]})"), "instances[1].mesh",
                "no such file meshes/bunny.obj");
  expectRefused(parse(R"({"instances": [{"mcgim": "other.json"}]})"), "instances[0].mcgim",
                "a scene cannot be an instance of a scene");
  expectRefused(parse(R"({"instances": [{"mesh": "other.json"}]})"), "instances[0].mesh",
                "a scene cannot be an instance of a scene");
  expectRefused(parse(R"({"instances": [{"mcgim": "bunny.obj"}]})"), "instances[0].mcgim", "expected an MCGIM file");
  expectRefused(parse(R"({"instances": [{"mesh": "horse.exr"}]})"), "instances[0].mesh", "expected a mesh file");
  expectRefused(parse(R"({"instances": [{"mcgim": 3}]})"), "instances[0].mcgim", "expected a file path");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}, 7]})"), "instances[1]", "expected an object");
}

TEST_F(SceneFiles, TransformNumbersAreCheckedForArityAndRange) {
  write("horse.exr", "");
  auto instance = [&](const std::string& keys) {
    return parse(R"({"instances": [{"mcgim": "horse.exr", )" + keys + "}]}");
  };
  expectRefused(instance(R"("translation": [0, 0])"), "instances[0].translation", "expected 3 numbers");
  expectRefused(instance(R"("translation": [0, "a", 0])"), "instances[0].translation", "expected 3 numbers");
  expectRefused(instance(R"("translation": 1)"), "instances[0].translation", "expected 3 numbers");
  expectRefused(instance(R"("rotation": [0, 0, 1])"), "instances[0].rotation", "expected 4 numbers");
  expectRefused(instance(R"("rotation": [0, 0, 0, 1.01])"), "instances[0].rotation", "not a unit quaternion");
  expectRefused(instance(R"("rotation": [0, 0, 0, 0])"), "instances[0].rotation", "not a unit quaternion");
  expectRefused(instance(R"("scale": 0)"), "instances[0].scale", "expected a positive number");
  expectRefused(instance(R"("scale": -1)"), "instances[0].scale", "expected a positive number");
  expectRefused(instance(R"("scale": [1])"), "instances[0].scale", "expected a number");
  // JSON has no infinity: a number beyond the doubles is refused by the parser.
  auto huge = instance(R"("scale": 1e999)");
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.error().code, ErrorCode::BadInput);
  EXPECT_NE(huge.error().message.find("scene.json: not JSON: "), std::string::npos) << huge.error().message;
}

TEST_F(SceneFiles, BadCamerasAreRefusedNamingTheKey) {
  write("horse.exr", "");
  auto camera = [&](const std::string& keys) {
    return parse(R"({"instances": [{"mcgim": "horse.exr"}], "camera": {)" + keys + "}}");
  };
  expectRefused(camera(R"("eye": [0, 0, 1], "target": [0, 0, 1])"), "camera.target", "equal to camera.eye");
  expectRefused(camera(R"("eye": [0, 0, 1], "target": [0, 0, 0], "up": [0, 0, 2])"), "camera.up", "parallel");
  expectRefused(camera(R"("eye": [0, 0, 1], "target": [0, 0, 0], "up": [0, 0, 0])"), "camera.up", "nonzero");
  expectRefused(camera(R"("eye": [0, 0, 1], "target": [0, 0, 0], "fov": 0.5)"), "camera.fov", "[1, 170]");
  expectRefused(camera(R"("eye": [0, 0, 1], "target": [0, 0, 0], "fov": 171)"), "camera.fov", "[1, 170]");
  expectRefused(camera(R"("target": [0, 0, 0])"), "camera.eye", "missing");
  expectRefused(camera(R"("eye": [0, 0, 1])"), "camera.target", "missing");
  expectRefused(camera(R"("eye": [0, 0], "target": [0, 0, 0])"), "camera.eye", "expected 3 numbers");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"}], "camera": 1})"), "camera", "expected an object");
  auto good = camera(R"("eye": [0, 0, 1], "target": [0, 0, 0], "up": [0, 0.5, 0], "fov": 170)");
  ASSERT_TRUE(good.ok()) << good.error().message;
  EXPECT_EQ(good->camera->up, (Vec3{0, 0.5, 0}));
  EXPECT_EQ(good->camera->fov_deg, 170);
}

TEST_F(SceneFiles, MalformedDocumentsAreRefusedWithoutThrowing) {
  write("horse.exr", "");
  expectRefused(parse(R"({"instances": [{"mcgim": "horse.exr"})"), "not JSON");
  expectRefused(parse(""), "not JSON");
  expectRefused(parse("\xff\xfe"), "not JSON");
  expectRefused(parse(R"([{"mcgim": "horse.exr"}])"), "expected a JSON object");
  expectRefused(parse(R"({"instances": []})"), "instances", "expected a non-empty array");
  expectRefused(parse(R"({"instances": {"mcgim": "horse.exr"}})"), "instances", "expected a non-empty array");
  expectRefused(parse(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}})"), "instances",
                "expected a non-empty array");
}

TEST_F(SceneFiles, ReadSceneReadsTheFileAndNamesAMissingOne) {
  write("horse.exr", "");
  write("scene.json", R"({"instances": [{"mcgim": "horse.exr"}]})");
  auto scene = readScene(scenePath());
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->instances.size(), 1u);
  const std::string missing = (dir_ / "missing.json").string();
  auto none = readScene(missing);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::BadInput);
  EXPECT_NE(none.error().message.find(missing + ": cannot open"), std::string::npos) << none.error().message;
}

TEST(Scene, ScenePathsEndInJson) {
  EXPECT_TRUE(isScenePath("a/scene.json"));
  EXPECT_TRUE(isScenePath("SCENE.JSON"));
  EXPECT_FALSE(isScenePath("horse.exr"));
  EXPECT_FALSE(isScenePath("json"));
}

TEST(Scene, ARotationOf90DegreesAboutZMapsXToY) {
  SceneTransform t;
  t.rotation = axisAngle({0, 0, 1}, 90);
  expectNear(t.rotate({1, 0, 0}), {0, 1, 0});
  expectNear(t.rotate({0, 1, 0}), {-1, 0, 0});
  expectNear(t.rotate({0, 0, 1}), {0, 0, 1});
  expectNear(t.apply({1, 0, 0}), {0, 1, 0});
}

TEST(Scene, ApplyScalesThenRotatesThenTranslates) {
  SceneTransform t;
  t.rotation = axisAngle({0, 0, 1}, 90);
  t.scale = 2;
  t.translation = {1, 2, 3};
  expectNear(t.apply({1, 0, 0}), {1, 4, 3});
  expectNear(t.apply({0, 0, 1}), {1, 2, 5});
  const Vec3 p{0.3, -0.7, 1.1};
  expectNear(t.apply(p), t.rotate(2 * p) + Vec3{1, 2, 3});
  // The rotation alone keeps lengths.
  EXPECT_NEAR(length(t.rotate(p)), length(p), 1e-12);
}

TEST(Scene, GridScenePlacesColumnsTimesRowsInstancesCentredInThePlanePerpendicularToUp) {
  Box3 bounds;
  bounds.add({0, 0, 0});
  bounds.add({2, 1, 0.5});
  const SceneSource source{"horse.exr", SourceKind::Mcgim};
  auto scene = gridScene(source, bounds, {0, 0, 1}, 4, 3);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->path, "");
  ASSERT_EQ(scene->sources.size(), 1u);
  EXPECT_EQ(scene->sources[0].path, "horse.exr");
  ASSERT_EQ(scene->instances.size(), 12u);
  const double spacing = 1.25 * 2;
  Vec3 sum;
  for (int row = 0; row < 3; ++row)
    for (int column = 0; column < 4; ++column) {
      const SceneInstance& instance = scene->instances[size_t(row * 4 + column)];
      EXPECT_EQ(instance.source, 0u);
      EXPECT_EQ(instance.transform.rotation, (std::array<double, 4>{0, 0, 0, 1}));
      EXPECT_EQ(instance.transform.scale, 1);
      const Vec3 point = instance.transform.apply(bounds.center());
      expectNear(point, {(column - 1.5) * spacing, (row - 1.0) * spacing, 0});
      EXPECT_EQ(instance.transform.translation.z, scene->instances[0].transform.translation.z);
      sum += point;
    }
  expectNear(sum, {0, 0, 0});
  // Up +y: the grid lies in x and z.
  auto flat = gridScene(source, bounds, {0, 1, 0}, 2, 2);
  ASSERT_TRUE(flat.ok()) << flat.error().message;
  for (const SceneInstance& instance : flat->instances)
    EXPECT_EQ(instance.transform.translation.y, flat->instances[0].transform.translation.y);
  expectNear(flat->instances[1].transform.translation - flat->instances[0].transform.translation, {spacing, 0, 0});
  expectNear(flat->instances[2].transform.translation - flat->instances[0].transform.translation, {0, 0, spacing});
}

TEST(Scene, GridSceneRefusesBadSizesAndUpVectors) {
  Box3 bounds;
  bounds.add({0, 0, 0});
  bounds.add({1, 1, 1});
  const SceneSource source{"horse.exr", SourceKind::Mcgim};
  for (auto [columns, rows] : std::vector<std::pair<int, int>>{{0, 3}, {3, 0}, {-1, 2}, {101, 100}}) {
    auto scene = gridScene(source, bounds, {0, 1, 0}, columns, rows);
    ASSERT_FALSE(scene.ok()) << columns << "x" << rows;
    EXPECT_EQ(scene.error().code, ErrorCode::BadUsage);
  }
  EXPECT_TRUE(gridScene(source, bounds, {0, 1, 0}, 100, 100).ok());
  EXPECT_TRUE(gridScene(source, bounds, {0, -1, 0}, 1, 1).ok());
  auto tilted = gridScene(source, bounds, normalize({0, 1, 1}), 2, 2);
  ASSERT_FALSE(tilted.ok());
  EXPECT_EQ(tilted.error().code, ErrorCode::BadUsage);
  auto empty = gridScene(source, Box3{}, {0, 1, 0}, 2, 2);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::BadUsage);
}

TEST(Scene, GridSizesAreColumnsByRows) {
  for (auto [text, columns, rows] : std::vector<std::tuple<std::string, int, int>>{
           {"10x10", 10, 10}, {"3x7", 3, 7}, {"1x1", 1, 1}, {"100X2", 100, 2}}) {
    auto size = parseGridSize(text);
    ASSERT_TRUE(size.ok()) << text << ": " << size.error().message;
    EXPECT_EQ(size->first, columns) << text;
    EXPECT_EQ(size->second, rows) << text;
  }
  for (const std::string text :
       {"", "10", "x10", "10x", "-1x3", "0x3", "3x0", "10x10x2", " 10x10", "axb", "1.5x2", "+3x3", "9999999999x1"}) {
    auto size = parseGridSize(text);
    ASSERT_FALSE(size.ok()) << text;
    EXPECT_EQ(size.error().code, ErrorCode::BadUsage);
    EXPECT_EQ(size.error().message, "--grid " + text + ": expected COLUMNSxROWS, e.g. 10x10");
  }
}

TEST(Scene, SceneBoundsContainEveryTransformedCorner) {
  Box3 a, b;
  a.add({-1, -0.5, 0});
  a.add({1, 0.5, 2});
  b.add({0, 0, 0});
  b.add({0.1, 3, 0.2});
  Scene scene;
  scene.sources = {{"a.exr", SourceKind::Mcgim}, {"b.obj", SourceKind::Mesh}};
  SceneInstance i0, i1, i2;
  i0.transform.rotation = axisAngle(normalize({1, 2, 3}), 37);
  i0.transform.translation = {5, 0, 0};
  i1.source = 1;
  i1.transform.scale = 3;
  i1.transform.rotation = axisAngle({0, 1, 0}, 120);
  i2.transform.translation = {-2, -2, -2};
  scene.instances = {i0, i1, i2};
  const std::vector<Box3> source_bounds = {a, b};
  const Box3 all = sceneBounds(scene, source_bounds);
  for (const SceneInstance& instance : scene.instances) {
    const Box3& s = source_bounds[instance.source];
    const Box3 one = instanceBounds(instance, s);
    for (int k = 0; k < 8; ++k) {
      const Vec3 p =
          instance.transform.apply({k & 1 ? s.hi.x : s.lo.x, k & 2 ? s.hi.y : s.lo.y, k & 4 ? s.hi.z : s.lo.z});
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_GE(p[axis], all.lo[axis] - 1e-12);
        EXPECT_LE(p[axis], all.hi[axis] + 1e-12);
        EXPECT_GE(p[axis], one.lo[axis] - 1e-12);
        EXPECT_LE(p[axis], one.hi[axis] + 1e-12);
      }
    }
  }
  // Identity: the source's own box; the scene's box is no larger than the union of the instances' boxes.
  const Box3 same = instanceBounds(SceneInstance{}, a);
  expectNear(same.lo, a.lo);
  expectNear(same.hi, a.hi);
  EXPECT_NEAR(all.lo.x, -3, 1e-12);  // i2: a.lo.x - 2
  EXPECT_TRUE(instanceBounds(SceneInstance{}, Box3{}).empty());
}

TEST_F(SceneFiles, MeshCachePathFollowsTheMeshBytesAndTheOptions) {
  const std::string mesh = write("meshes/bunny.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write("scene.json", R"({"instances": [{"mesh": "meshes/bunny.obj"}]})");
  auto scene = readScene(scenePath());
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  const SceneSource& source = scene->sources[0];
  BuildOptions options;
  auto first = meshCachePath(*scene, source, options);
  ASSERT_TRUE(first.ok()) << first.error().message;
  const std::string prefix = (dir_ / ".mcgim-cache" / "bunny-").string();
  ASSERT_EQ(first->size(), prefix.size() + 16 + 4) << *first;
  EXPECT_EQ(first->substr(0, prefix.size()), prefix);
  EXPECT_EQ(first->substr(prefix.size() + 16), ".exr");
  EXPECT_EQ(first->substr(prefix.size(), 16).find_first_not_of("0123456789abcdef"), std::string::npos) << *first;
  EXPECT_EQ(meshCachePath(*scene, source, options).value(), *first);

  BuildOptions budget = options;
  budget.pack.budget *= 2;
  EXPECT_NE(meshCachePath(*scene, source, budget).value(), *first);
  BuildOptions levels = options;
  levels.levels = 3;
  EXPECT_NE(meshCachePath(*scene, source, levels).value(), *first);
  BuildOptions seeds = options;
  seeds.seed_tries = 4;
  EXPECT_NE(meshCachePath(*scene, source, seeds).value(), *first);
  BuildOptions smoothness = options;
  smoothness.optimize.smoothness *= 2;
  EXPECT_NE(meshCachePath(*scene, source, smoothness).value(), *first);

  write("meshes/bunny.obj", "v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n");
  EXPECT_NE(meshCachePath(*scene, source, options).value(), *first);
  write("meshes/bunny.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(meshCachePath(*scene, source, options).value(), *first);

  // Without a scene file the cache sits next to the mesh.
  Scene grid;
  const std::string beside = (dir_ / "meshes" / ".mcgim-cache" / "bunny-").string();
  EXPECT_EQ(meshCachePath(grid, source, options).value().substr(0, beside.size()), beside);

  fs::remove(mesh);
  auto gone = meshCachePath(*scene, source, options);
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().code, ErrorCode::Io);
  EXPECT_NE(gone.error().message.find("bunny.obj"), std::string::npos) << gone.error().message;
}

// The small MCGIM of the test data, its levels as read directly.
const std::string kSpot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";

// Everything `write` put into `file` since it was opened.
std::string logged(FILE* file) {
  std::fflush(file);
  std::rewind(file);
  std::string text;
  char buffer[4096];
  size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) text.append(buffer, got);
  return text;
}

TEST_F(SceneFiles, LoadSceneSourcesReadsAnMcgimSourcesLevels) {
  auto direct = readMcgimLevels(kSpot);
  ASSERT_TRUE(direct.ok()) << direct.error().message;
  write("scene.json",
        R"({"instances": [{"mcgim": ")" + kSpot + R"("}, {"mcgim": ")" + kSpot + R"(", "translation": [1, 0, 0]}]})");
  auto scene = readScene(scenePath());
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->sources.size(), 1u);
  FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  auto chains = loadSceneSources(*scene, BuildOptions{}, nullProgress(), log);
  const std::string text = logged(log);
  std::fclose(log);
  ASSERT_TRUE(chains.ok()) << chains.error().message;
  ASSERT_EQ(chains->size(), 1u);
  ASSERT_EQ((*chains)[0].size(), direct->size());
  for (size_t k = 0; k < direct->size(); ++k) {
    EXPECT_EQ((*chains)[0][k].width, (*direct)[k].width);
    EXPECT_EQ((*chains)[0][k].height, (*direct)[k].height);
    EXPECT_EQ(countDefined((*chains)[0][k]), countDefined((*direct)[k]));
  }
  EXPECT_EQ(text, "scene: read spot_8k.exr\n");
}

TEST_F(SceneFiles, LoadSceneSourcesTakesAMeshFromItsCacheWithoutBuilding) {
  // The mesh's bytes are never parsed when its cache file reads: a chain copied to the cache path stands for it.
  write("bunny.obj", "not a mesh\n");
  write("scene.json", R"({"instances": [{"mesh": "bunny.obj"}]})");
  auto scene = readScene(scenePath());
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  const BuildOptions options;
  auto cache = meshCachePath(*scene, scene->sources[0], options);
  ASSERT_TRUE(cache.ok()) << cache.error().message;
  fs::create_directories(fs::path(*cache).parent_path());
  fs::copy_file(kSpot, *cache);
  FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  auto chains = loadSceneSources(*scene, options, nullProgress(), log);
  const std::string text = logged(log);
  std::fclose(log);
  ASSERT_TRUE(chains.ok()) << chains.error().message;
  ASSERT_EQ(chains->size(), 1u);
  EXPECT_EQ((*chains)[0].size(), readMcgimLevels(kSpot).value().size());
  EXPECT_EQ(text, "scene: bunny.obj from the cache " + *cache + "\n");
}

TEST_F(SceneFiles, LoadSceneSourcesNamesAnUnreadableSource) {
  write("broken.exr", "not an EXR file");
  write("scene.json", R"({"instances": [{"mcgim": "broken.exr"}]})");
  auto scene = readScene(scenePath());
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  auto chains = loadSceneSources(*scene, BuildOptions{});
  ASSERT_FALSE(chains.ok());
  EXPECT_EQ(chains.error().code, ErrorCode::BadInput);
  EXPECT_NE(chains.error().message.find("broken.exr"), std::string::npos) << chains.error().message;
}

}  // namespace
}  // namespace mcgim
