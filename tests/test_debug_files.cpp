// The debug files of `mcgim chartify` and `mcgim pack` (apps/mcgim/debug_files.h): each reads back as what it
// claims to hold, and a path that cannot be written leaves no file and an error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "debug_files.h"
#include "procedural.h"
#include "rgba_image.h"

namespace mcgim {
namespace {

std::string outputPath(const std::string& name) { return std::string(MCGIM_TEST_OUTPUT_DIR) + "/" + name; }

// An icosphere chartified into 6 charts, parametrized and packed into 4,096 samples.
struct Packed {
  Mesh mesh;
  Charts charts;
  Atlas atlas;
  Layout layout;
};
const Packed& packed() {
  static const Packed p = [] {
    Packed r;
    r.mesh = makeIcosphere(3);
    ChartifyOptions c;
    c.charts = 6;
    r.charts = chartify(r.mesh, buildTopology(r.mesh), c);
    r.atlas = parametrize(r.mesh, r.charts, {});
    PackOptions o;
    o.budget = 4096;
    auto l = pack(r.mesh, r.charts, r.atlas, o);
    EXPECT_TRUE(l) << l.error().message;
    if (l) r.layout = std::move(*l);
    return r;
  }();
  return p;
}

TEST(DebugFiles, ChartColouredPlyReadsBackAsTheMeshWithDistinctChartColours) {
  const Packed& p = packed();
  const std::string path = outputPath("debug_charts.ply");
  ASSERT_TRUE(writeChartColoredPly(p.mesh, p.charts, path).ok());
  Result<Mesh> back = loadMesh(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->faces.size(), p.mesh.faces.size());
  EXPECT_EQ(back->positions.size(), p.mesh.positions.size());
  for (uint32_t c = 0; c + 1 < 64; ++c) EXPECT_NE(chartColor(c), chartColor(c + 1)) << c;
  EXPECT_FALSE(writeChartColoredPly(p.mesh, p.charts, "/nonexistent-dir/x.ply").ok());
  Charts wrong = p.charts;
  wrong.face_chart.pop_back();
  EXPECT_FALSE(writeChartColoredPly(p.mesh, wrong, outputPath("debug_wrong.ply")).ok());
  EXPECT_FALSE(std::filesystem::exists(outputPath("debug_wrong.ply")));
}

TEST(DebugFiles, AtlasObjHasOneUvPerChartCornerInsideTheUnitSquare) {
  const Packed& p = packed();
  const std::string path = outputPath("debug_atlas.obj");
  ASSERT_TRUE(writeAtlasObj(p.mesh, p.charts, p.atlas, path).ok());
  std::ifstream in(path);
  std::string line;
  size_t v = 0, vt = 0, f = 0, groups = 0, uvs = 0;
  bool in_unit = true;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    v += tag == "v";
    f += tag == "f";
    groups += tag == "g";
    if (tag == "vt") {
      double s, t;
      ss >> s >> t;
      in_unit = in_unit && s >= 0 && s <= 1 && t >= 0 && t <= 1;
      ++vt;
    }
  }
  for (const ChartParam& c : p.atlas.charts) uvs += c.uv.size();
  EXPECT_EQ(v, p.mesh.positions.size());
  EXPECT_EQ(vt, uvs);
  EXPECT_EQ(f, p.mesh.faces.size());
  EXPECT_EQ(groups, p.charts.charts.size());
  EXPECT_TRUE(in_unit);
  Result<Mesh> back = loadMesh(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->faces.size(), p.mesh.faces.size());
  EXPECT_FALSE(writeAtlasObj(p.mesh, p.charts, p.atlas, "/nonexistent-dir/x.obj").ok());
}

TEST(DebugFiles, LayoutPngColoursExactlyTheDefinedSamples) {
  const Packed& p = packed();
  const std::string path = outputPath("debug_layout.png");
  ASSERT_TRUE(writeLayoutPng(p.mesh, p.charts, p.atlas, p.layout, path).ok());
  Result<RgbaImage> png = readImage(path);
  ASSERT_TRUE(png.ok()) << png.error().message;
  ASSERT_EQ(png->width, p.layout.width);
  ASSERT_EQ(png->height, p.layout.height);
  size_t coloured = 0;
  for (size_t i = 0; i < png->rgba.size(); i += 4) {
    coloured += png->rgba[i] != 0 || png->rgba[i + 1] != 0 || png->rgba[i + 2] != 0;
    EXPECT_EQ(png->rgba[i + 3], 255);
  }
  EXPECT_EQ(coloured, p.layout.defined_samples);
}

TEST(DebugFiles, ChartMapPngRefusesAMapOfTheWrongSizeOrAnUnwritablePath) {
  const std::string path = outputPath("debug_chart_map.png");
  std::vector<uint32_t> map(6 * 4, kNoPackedChart);
  map[0] = 0;
  map[23] = 5;
  ASSERT_TRUE(writeChartMapPng(6, 4, map, path));
  Result<RgbaImage> png = readImage(path);
  ASSERT_TRUE(png.ok()) << png.error().message;
  EXPECT_EQ(png->rgba[0], chartColor(0)[0]);
  EXPECT_EQ(png->rgba[23 * 4 + 2], chartColor(5)[2]);
  EXPECT_EQ(png->rgba[4], 0);
  EXPECT_FALSE(writeChartMapPng(6, 4, map, "/nonexistent-dir/x.png"));
  std::filesystem::remove(outputPath("debug_bad_map.png"));
  EXPECT_FALSE(writeChartMapPng(5, 4, map, outputPath("debug_bad_map.png")));
  EXPECT_FALSE(std::filesystem::exists(outputPath("debug_bad_map.png")));
}

}  // namespace
}  // namespace mcgim
