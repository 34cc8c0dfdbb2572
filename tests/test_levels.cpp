// Levels of detail (build.h buildLevels, mcgim_file.h chains): every level watertight with the mesh's
// topology, each with at most a quarter of the samples of the one above, one chart set, errors that grow
// towards the coarse end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "build.h"
#include "chart_count.h"
#include "mcgim_file.h"
#include "reconstruct.h"

namespace mcgim {
namespace {

namespace fs = std::filesystem;

std::string asset(const std::string& name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }

const char* const kAssets[] = {"cow.ply",  "fandisk.obj", "horse.ply",          "rocker-arm.off",
                               "spot.obj", "teapot.obj",  "stanford-bunny.obj", "woody.obj"};

class EveryAsset : public testing::TestWithParam<const char*> {};

TEST_P(EveryAsset, EveryLevelIsWatertightWithAQuarterOfTheSamplesAndOneChartSet) {
  auto mesh = loadMesh(asset(GetParam()));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  BuildOptions options;
  options.pack.budget = 16384;
  options.levels = 0;
  BuildReport report;
  auto levels = buildLevels(*mesh, options, nullProgress(), &report);
  ASSERT_TRUE(levels.ok()) << levels.error().message;
  ASSERT_GE(levels->size(), 2u) << report.chain_end;
  ASSERT_EQ(report.levels.size(), levels->size());
  const MeshStats stats = measureMesh(*mesh);
  for (size_t k = 0; k < levels->size(); ++k) {
    const GeometryImage& level = (*levels)[k];
    std::printf("%s level %zu: %dx%d, %zu defined, error RMS %.3g max %.3g\n", GetParam(), k, level.width, level.height,
                countDefined(level), level.error ? level.error->rms : 0.0, level.error ? level.error->max : 0.0);
    SCOPED_TRACE("level " + std::to_string(k));
    const Watertightness w = measureWatertightness(level, stats);
    EXPECT_TRUE(w.watertight) << w.reason;
    EXPECT_EQ(level.chart_count, (*levels)[0].chart_count);
    EXPECT_EQ(level.attributes.at("charts_id"), (*levels)[0].attributes.at("charts_id"));
    ASSERT_TRUE(level.error.has_value());
    EXPECT_GT(level.error->rms, 0);
    EXPECT_GE(level.error->max, level.error->rms);
    EXPECT_EQ(report.levels[k].defined_samples, countDefined(level));
    if (k == 0) continue;
    const GeometryImage& finer = (*levels)[k - 1];
    EXPECT_LE(4 * level.size(), finer.size());
    EXPECT_LE(4 * countDefined(level), countDefined(finer));
    EXPECT_GT(level.error->rms, finer.error->rms);
  }
  // The automatic chain ends at about 1,000 defined samples: the coarsest has at most kAutoCoarsestSamples,
  // or the chain says which level could not be built.
  const size_t coarsest = countDefined(levels->back());
  if (report.chain_end.find("defined samples, at most") != std::string::npos) {
    EXPECT_LE(coarsest, kAutoCoarsestSamples);
    EXPECT_GT(4 * coarsest, kAutoCoarsestSamples / 4);
  } else {
    EXPECT_NE(report.chain_end.find("level " + std::to_string(levels->size())), std::string::npos) << report.chain_end;
  }
  // The file keeps every level and its error.
  const std::string path =
      std::string(MCGIM_TEST_OUTPUT_DIR) + "/levels_" + fs::path(GetParam()).stem().string() + ".exr";
  ASSERT_TRUE(writeMcgimLevels(*levels, path).ok());
  auto back = readMcgimLevels(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), levels->size());
  for (size_t k = 0; k < levels->size(); ++k) {
    EXPECT_EQ((*back)[k].width, (*levels)[k].width);
    ASSERT_TRUE((*back)[k].error.has_value());
    EXPECT_EQ((*back)[k].error->max, (*levels)[k].error->max);
  }
}

INSTANTIATE_TEST_SUITE_P(Levels, EveryAsset, testing::ValuesIn(kAssets), [](const auto& param) {
  std::string name = fs::path(param.param).stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
});

// Fandisk at a budget of 4,096 with `levels` levels.
BuildOptions smallFandisk(int levels) {
  BuildOptions options;
  options.pack.budget = 4096;
  options.levels = levels;
  return options;
}

TEST(Levels, OneLevelIsBuildsImage) {
  auto mesh = loadMesh(asset("fandisk.obj"));
  ASSERT_TRUE(mesh.ok());
  const BuildOptions options = smallFandisk(1);
  auto levels = buildLevels(*mesh, options);
  ASSERT_TRUE(levels.ok()) << levels.error().message;
  ASSERT_EQ(levels->size(), 1u);
  auto image = build(*mesh, options);
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image->width, levels->front().width);
  ASSERT_EQ(image->height, levels->front().height);
  EXPECT_EQ(image->chart, levels->front().chart);
  for (size_t i = 0; i < image->size(); ++i)
    if (image->defined(i)) {
      ASSERT_EQ(image->position[i], levels->front().position[i]) << i;
    }
}

TEST(Levels, DeterministicForASeed) {
  auto mesh = loadMesh(asset("fandisk.obj"));
  ASSERT_TRUE(mesh.ok());
  const BuildOptions options = smallFandisk(0);
  auto a = buildLevels(*mesh, options), b = buildLevels(*mesh, options);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  for (size_t k = 0; k < a->size(); ++k) {
    EXPECT_EQ((*a)[k].chart, (*b)[k].chart);
    EXPECT_EQ((*a)[k].error->max, (*b)[k].error->max);
  }
}

TEST(Levels, AnExplicitLevelThatCannotBeBuiltIsAnErrorNamingIt) {
  auto mesh = loadMesh(asset("fandisk.obj"));
  ASSERT_TRUE(mesh.ok());
  BuildOptions options = smallFandisk(8);  // level 5 would get 4 samples
  auto levels = buildLevels(*mesh, options);
  ASSERT_FALSE(levels.ok());
  EXPECT_EQ(levels.error().code, ErrorCode::Budget);
  EXPECT_NE(levels.error().message.find("level "), std::string::npos) << levels.error().message;
  EXPECT_NE(levels.error().message.find(mesh->source), std::string::npos) << levels.error().message;
  options.levels = int(kMaxLevels) + 1;
  auto too_many = buildLevels(*mesh, options);
  ASSERT_FALSE(too_many.ok());
  EXPECT_EQ(too_many.error().code, ErrorCode::BadUsage);
}

}  // namespace
// --charts auto: a hill climb over 5, 10, 25, 50, 100 from 25 that stops at a count no neighbour beats, which is
// the best of the counts tried; the same twice; the image built is the chosen count's.
TEST(ChartCount, TheSearchStopsAtTheBestCountTriedTheSameTwiceAndBuildsIt) {
  auto mesh = loadMesh(asset("spot.obj"));
  ASSERT_TRUE(mesh) << mesh.error().message;
  BuildOptions options;
  options.pack.budget = 4096;
  options.auto_charts = true;
  BuildReport first, second;
  auto image = build(*mesh, options, nullProgress(), &first);
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_TRUE(build(*mesh, options, nullProgress(), &second));
  EXPECT_EQ(first.chart_count, second.chart_count);
  ASSERT_EQ(first.chart_count_tries.size(), second.chart_count_tries.size());
  ASSERT_GE(first.chart_count_tries.size(), 3u);  // the start and both its neighbours at least
  EXPECT_EQ(first.chart_count_tries[0].charts, 25);
  const std::vector<int> c = ChartCountOptions{}.candidates;
  const size_t at = size_t(std::find(c.begin(), c.end(), first.chart_count) - c.begin());
  ASSERT_LT(at, c.size());
  double chosen = 0;
  for (const ChartCountTry& t : first.chart_count_tries)
    if (t.charts == first.chart_count) chosen = t.geometry_psnr;
  size_t neighbours = 0;
  for (const ChartCountTry& t : first.chart_count_tries) {
    EXPECT_TRUE(t.built) << t.charts << ": " << t.error;
    EXPECT_LE(t.geometry_psnr, chosen) << t.charts << " beats the chosen " << first.chart_count;
    const size_t i = size_t(std::find(c.begin(), c.end(), t.charts) - c.begin());
    neighbours += i + 1 == at || i == at + 1;
  }
  EXPECT_EQ(neighbours, at == 0 || at + 1 == c.size() ? 1u : 2u);
  EXPECT_NE(image->attributes.at("options").find("charts=" + std::to_string(first.chart_count) + " "),
            std::string::npos)
      << image->attributes.at("options");
  ASSERT_TRUE(image->error);
  EXPECT_NEAR(-20 * std::log10(image->error->rms), chosen, 1e-9);
  ASSERT_GE(first.times.size(), 2u);
  EXPECT_EQ(first.times[0].stage, "close holes");  // before every count's chartification
  EXPECT_EQ(first.times[1].stage, "chart count");
}

}  // namespace mcgim
