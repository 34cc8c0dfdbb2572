// The `mcgim` command line behaves like a good Unix tool: --help everywhere, exit codes 0/1/2, one-line
// errors that name the file, no output left behind on failure, inputs never modified.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "mcgim_file.h"
#include "mesh.h"
#include "png.h"
#include "reconstruct.h"

namespace fs = std::filesystem;

namespace {

using Outcome = mcgim::testing::CliOutcome;
using SplitOutcome = mcgim::testing::CliOutcome;

// `mcgim ARGS`, stdout and stderr together in `out`.
Outcome run(const std::string& args) { return mcgim::testing::runCli(args, true); }

std::string asset(const char* name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }
std::string output(const std::string& name) {
  fs::create_directories(MCGIM_TEST_OUTPUT_DIR);
  return std::string(MCGIM_TEST_OUTPUT_DIR) + "/cli_" + name;
}
size_t lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
// Files in the test output folder whose name starts with `prefix` (an output and its temporary siblings).
std::vector<std::string> leftovers(const std::string& prefix) {
  std::vector<std::string> found;
  std::string name = fs::path(prefix).filename().string();
  for (const auto& e : fs::directory_iterator(MCGIM_TEST_OUTPUT_DIR))
    if (e.path().filename().string().rfind(name, 0) == 0) found.push_back(e.path().string());
  return found;
}
void removeAll(const std::string& prefix) {
  for (const std::string& f : leftovers(prefix)) fs::remove(f);
}
// Each command is refused with one line and exit code 2.
void expectRefusedInOneLine(const std::vector<std::string>& commands) {
  for (const std::string& args : commands) {
    Outcome bad = run(args);
    EXPECT_EQ(bad.code, 2) << args << ": " << bad.out;
    EXPECT_EQ(lines(bad.out), 1u) << args << ": " << bad.out;
  }
}
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// `mcgim ARGS` with stdout and stderr apart.
SplitOutcome runApart(const std::string& args) { return mcgim::testing::runCli(args, false); }

// The whole stdout of a --json run parsed, expected to be one line; a discarded value when it is not JSON.
nlohmann::json stdoutJson(const SplitOutcome& r) {
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  return nlohmann::json::parse(r.out, nullptr, false);
}

// `mcgim ARGS` and `mcgim ARGS --json`: the text run, the JSON run and the one JSON object it printed.
struct TextAndJson {
  SplitOutcome text, json_run;
  nlohmann::json json;
  bool ok() const { return text.code == 0 && json_run.code == 0 && json.is_object(); }
};
TextAndJson runTextAndJson(const std::string& args) {
  TextAndJson r;
  r.text = runApart(args);
  r.json_run = runApart(args + " --json");
  r.json = stdoutJson(r.json_run);
  return r;
}

// Each key of `types` is in `j`, its value of one of the types (nlohmann's type_name()) listed "|" apart.
void expectTypes(const nlohmann::json& j, const std::vector<std::pair<std::string, std::string>>& types) {
  for (const auto& [key, names] : types) {
    ASSERT_TRUE(j.contains(key)) << key << " in " << j.dump();
    const std::string name = j.at(key).type_name();
    EXPECT_NE(("|" + names + "|").find("|" + name + "|"), std::string::npos)
        << key << ": " << name << " in " << j.dump();
  }
}

// printf into a string (a line of the text output to look for).
template <class... T>
std::string format(const char* pattern, T... args) {
  std::array<char, 512> buf;
  std::snprintf(buf.data(), buf.size(), pattern, args...);
  return buf.data();
}

// `a` / `b`, as the benchmarks compute their ratios, equals `ratio` up to floating-point noise.
void expectRatio(double ratio, double a, double b) { EXPECT_NEAR(ratio, a / b, 1e-9 * std::abs(a / b)); }

}  // namespace

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"", "build", "batch", "info", "compare", "export", "chartify", "pack", "render", "demo"}) {
    Outcome r = run(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub << ": " << r.out;
  }
}

TEST(Cli, UnknownSubcommandOrMissingArgumentIsBadUsage) {
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("info").code, 2);
  EXPECT_EQ(run("build " + asset("woody.obj")).code, 2);  // no -o
}

TEST(Cli, InfoPrintsMeshStatistics) {
  Outcome r = run("info " + asset("woody.obj"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("genus"), std::string::npos);
  EXPECT_NE(r.out.find("boundary loops"), std::string::npos);
}

// `chartify` reports the faces boundary smoothing moved; --no-smooth-boundaries keeps §4.1's partition.
// Every mesh format loads through the command line (the loaders' tests link the builder alone; a library linked
// into the executable must not take the place of one of theirs).
TEST(Cli, InfoReadsEveryMeshFormat) {
  for (const char* name : {"woody.obj", "cow.ply", "rocker-arm.off", "fandisk.gltf", "spot.glb"}) {
    Outcome r = run("info " + asset(name));
    EXPECT_EQ(r.code, 0) << name << ": " << r.out;
    EXPECT_NE(r.out.find("faces"), std::string::npos) << name << ": " << r.out;
  }
}

TEST(Cli, ChartifyReportsSmoothedFacesAndCanKeepTheGrownBoundaries) {
  auto smoothed = [](const std::string& out) {
    size_t at = out.find("smoothed faces");
    return at == std::string::npos ? -1L : std::stol(out.substr(at + 14));
  };
  Outcome a = run("chartify " + asset("horse.ply") + " -o " + output("smooth.ply"));
  ASSERT_EQ(a.code, 0) << a.out;
  EXPECT_GT(smoothed(a.out), 0) << a.out;
  Outcome b = run("chartify " + asset("horse.ply") + " -o " + output("rough.ply") + " --no-smooth-boundaries");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_EQ(smoothed(b.out), 0) << b.out;
}

// Spot with three one-face holes at 1024 samples (a fifth of a sample per face): chartify, pack and build close
// them and say so, chartify's PLY holds the closed mesh, the MCGIM names them and is watertight against the
// holed file, and --close-holes 0 keeps them.
TEST(Cli, SmallHolesAreClosedByEveryCommandThatBuildsAndNamedInTheFile) {
  mcgim::Result<mcgim::Mesh> spot = mcgim::loadMesh(asset("spot.obj"));
  ASSERT_TRUE(spot.ok()) << spot.error().message;
  const std::string off = output("spot_holed.off");
  {
    std::ofstream f(off);
    f.precision(17);
    f << "OFF\n" << spot->positions.size() << ' ' << spot->faces.size() - 3 << " 0\n";
    for (mcgim::Vec3 p : spot->positions) f << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (size_t i = 0; i < spot->faces.size(); ++i) {
      if (i == 100 || i == 2500 || i == 5000) continue;
      const mcgim::Face& t = spot->faces[i];
      f << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    }
  }
  const std::string options = " --budget 1024 --charts 10";
  Outcome c = run("chartify " + off + " -o " + output("spot_holed.ply") + options);
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("closed holes       3 (3 faces"), std::string::npos) << c.out;
  Outcome info = run("info " + output("spot_holed.ply"));
  EXPECT_NE(info.out.find("faces              " + std::to_string(spot->faces.size()) + "\n"), std::string::npos)
      << info.out;
  Outcome p = run("pack " + off + " --png " + output("spot_holed.png") + options);
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_NE(p.out.find("closed holes       3"), std::string::npos) << p.out;
  Outcome b = run("build " + off + " -o " + output("spot_holed.exr") + options + " --levels 1 --metric-samples 0");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("closed holes       3"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("watertight         yes"), std::string::npos) << b.out;
  Outcome i = run("info " + output("spot_holed.exr"));
  EXPECT_NE(i.out.find("closed_holes       3"), std::string::npos) << i.out;
  Outcome kept = run("build " + off + " -o " + output("spot_kept.exr") + options +
                     " --levels 1 --metric-samples 0 --close-holes 0");
  EXPECT_EQ(kept.out.find("closed holes"), std::string::npos) << kept.out;
  EXPECT_EQ(run("info " + output("spot_kept.exr")).out.find("closed_holes"), std::string::npos);
}

// `--seeds N` lists every seed's packing and names the seed it packs; --seeds 0 is bad usage.
TEST(Cli, PackWithSeedsListsEveryTryAndTheSeedPacked) {
  Outcome r =
      run("pack " + asset("woody.obj") + " --png " + output("seeds.png") + " --budget 4096 --charts 10 --seeds 3");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("seeds tried        1: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", 3: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; kept seed "), std::string::npos) << r.out;
  EXPECT_EQ(run("pack " + asset("woody.obj") + " --png " + output("seeds0.png") + " --seeds 0").code, 2);
}

TEST(Cli, MissingInputIsOneLineErrorNamingTheFile) {
  Outcome r = run("info /nonexistent/mesh.obj");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/mesh.obj"), std::string::npos) << r.out;
}

TEST(Cli, MalformedMeshIsOneLineErrorAndNoOutput) {
  std::string bad = output("truncated.ply");
  std::ofstream(bad) << "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
                        "property float y\nproperty float z\nelement face 10\nproperty list uchar int vertex_indices\n"
                        "end_header\n\x01\x02";
  std::string out = output("truncated.exr");
  fs::remove(out);
  Outcome r = run("build " + bad + " -o " + out + " -q");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find(bad), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, OutputInMissingFolderIsRefused) {
  Outcome r = run("build " + asset("woody.obj") + " -o /nonexistent-folder/out.exr -q");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
}

TEST(Cli, OutputEqualToInputIsRefusedAndInputUntouched) {
  std::string copy = output("same.exr");
  // Any existing file will do as the "input": export refuses before reading it.
  std::ofstream(copy) << "not an exr";
  std::string before = slurp(copy);
  Outcome r = run("export " + copy + " -o " + copy);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("overwrite the input"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(copy), before);
}

TEST(Cli, NotAnExrIsRejectedByExport) {
  std::string fake = output("fake.exr");
  std::ofstream(fake) << "definitely not an OpenEXR file";
  std::string out = output("fake_out.ply");
  fs::remove(out);
  Outcome r = run("export " + fake + " -o " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find(fake), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

// --json: one JSON object with the figures the text prints (the same values), infinite PSNRs as null.
TEST(Cli, JsonOutputHoldsTheFiguresTheTextPrints) {
  const std::string exr = output("teapot_json.exr");
  Outcome built =
      run("build " + asset("teapot.obj") + " -o " + exr + " --budget 4096 --levels 2 --json --metric-samples 0");
  ASSERT_EQ(built.code, 0) << built.out;
  const auto b = nlohmann::json::parse(built.out);
  EXPECT_EQ(b.at("output").get<std::string>(), exr);
  EXPECT_TRUE(b.at("watertight").get<bool>());
  EXPECT_TRUE(b.at("quality").is_null());
  ASSERT_EQ(b.at("levels").size(), 2u);
  EXPECT_TRUE(b.at("levels")[1].at("watertight").get<bool>());
  EXPECT_GT(b.at("build").at("packing_efficiency").get<double>(), 0.5);
  Outcome text = run("compare " + asset("teapot.obj") + " " + exr + " --samples 20000");
  Outcome json = run("compare " + asset("teapot.obj") + " " + exr + " --samples 20000 --json");
  ASSERT_EQ(json.code, 0) << json.out;
  const auto c = nlohmann::json::parse(json.out);
  char geometry[64];
  std::snprintf(geometry, sizeof(geometry), "geometry PSNR      %.2f dB", c.at("geometry_psnr_db").get<double>());
  EXPECT_NE(text.out.find(geometry), std::string::npos) << geometry << "\n" << text.out;
  EXPECT_EQ(c.at("samples").get<size_t>(), 20000u);
  EXPECT_EQ(c.at("approx").get<std::string>(), exr);
  const auto same = nlohmann::json::parse(
      run("compare " + asset("woody.obj") + " " + asset("woody.obj") + " --samples 20000 --json").out);
  EXPECT_TRUE(same.at("geometry_psnr_db").is_null());
  const auto info = nlohmann::json::parse(run("info " + exr + " --json").out);
  auto levels = mcgim::readMcgimLevels(exr);
  ASSERT_TRUE(levels.ok());
  EXPECT_EQ(info.at("kind"), "mcgim");
  EXPECT_EQ(info.at("width").get<int>(), levels->front().width);
  EXPECT_EQ(b.at("build").at("width").get<int>(), levels->front().width);
  EXPECT_EQ(b.at("build").at("charts").get<size_t>(), size_t(levels->front().chart_count));
  ASSERT_EQ(info.at("levels").size(), levels->size());
  EXPECT_EQ(info.at("levels")[1].at("defined_samples").get<size_t>(), mcgim::countDefined((*levels)[1]));
  EXPECT_EQ(info.at("reconstruction").at("triangles").get<size_t>(),
            mcgim::measureReconstruction(levels->front()).triangles);
  const auto mesh = nlohmann::json::parse(run("info " + asset("teapot.obj") + " --json").out);
  EXPECT_EQ(mesh.at("kind"), "mesh");
  auto teapot = mcgim::loadMesh(asset("teapot.obj"));
  ASSERT_TRUE(teapot.ok());
  EXPECT_EQ(mesh.at("mesh").at("faces").get<size_t>(), teapot->faces.size());
}

TEST(Cli, CompareMeshWithItselfIsInfinitePsnr) {
  Outcome r = run("compare " + asset("woody.obj") + " " + asset("woody.obj") + " --samples 20000");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("geometry PSNR      inf"), std::string::npos) << r.out;
}

// A copy of the horse with three holes and every face reversed: the loader cannot orient it outward (it is
// open), so compare orients it by agreement with the reference and says so; its normals then agree.
TEST(Cli, CompareOrientsAnInsideOutHoledCopyAndSaysSo) {
  mcgim::Result<mcgim::Mesh> horse = mcgim::loadMesh(asset("horse.ply"));
  ASSERT_TRUE(horse.ok()) << horse.error().message;
  std::string off = output("horse_holed_reversed.off");
  {
    std::ofstream f(off);
    f.precision(17);
    f << "OFF\n" << horse->positions.size() << ' ' << horse->faces.size() - 3 << " 0\n";
    for (mcgim::Vec3 p : horse->positions) f << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (size_t i = 0; i < horse->faces.size(); ++i) {
      if (i == 7 || i == 40007 || i == 80007) continue;  // three holes
      const mcgim::Face& t = horse->faces[i];
      f << "3 " << t[0] << ' ' << t[2] << ' ' << t[1] << '\n';
    }
  }
  Outcome r = run("compare " + asset("horse.ply") + " " + off + " --samples 50000");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("orientation        1 of 1 components of APPROX flipped"), std::string::npos) << r.out;
  double normal = 0;
  const size_t at = r.out.find("normal PSNR        ");
  ASSERT_NE(at, std::string::npos) << r.out;
  normal = std::stod(r.out.substr(at + 19));
  EXPECT_GT(normal, 40) << r.out;  // unoriented: 0 dB
}

TEST(Cli, BuildWritesWatertightMcgimThatRoundTripsThroughInfoAndExport) {
  std::string exr = output("woody.exr");
  std::string ply = output("woody.ply");
  fs::remove(exr);
  fs::remove(ply);
  Outcome b =
      run("build " + asset("woody.obj") + " -o " + exr + " --budget 16384 --charts 10 -q --metric-samples 20000");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("watertight         yes"), std::string::npos) << b.out;
  ASSERT_TRUE(fs::exists(exr));
  Outcome i = run("info " + exr);
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("charts"), std::string::npos);
  Outcome e = run("export " + exr + " -o " + ply);
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_TRUE(fs::exists(ply));
  Outcome c = run("compare " + asset("woody.obj") + " " + exr + " --samples 20000");
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("geometry PSNR"), std::string::npos);
}

// Every parallel stage writes per-index results: one thread and two write the same bytes (two levels,
// optimized); --threads 0 or negative is a one-line usage error.
TEST(Cli, OneThreadAndTwoWriteTheSameBytes) {
  for (const char* mesh : {"fandisk.obj", "stanford-bunny.obj"}) {
    std::string files[2];
    for (int threads : {1, 2}) {
      files[threads - 1] = output(std::string("threads") + std::to_string(threads) + "_" + mesh + ".exr");
      fs::remove(files[threads - 1]);
      Outcome b = run("build " + asset(mesh) + " -o " + files[threads - 1] +
                      " --budget 16384 --levels 2 -q --metric-samples 0" + " --threads " + std::to_string(threads));
      ASSERT_EQ(b.code, 0) << mesh << ": " << b.out;
    }
    const std::string one = slurp(files[0]);
    EXPECT_FALSE(one.empty()) << mesh;
    EXPECT_TRUE(one == slurp(files[1])) << mesh << ": --threads 1 and 2 wrote different files";
  }
  const std::string exr = output("threads_bad.exr");
  expectRefusedInOneLine({"build " + asset("teapot.obj") + " -o " + exr + " --threads 0",
                          "build " + asset("teapot.obj") + " -o " + exr + " --threads -2",
                          "--threads 0 info " + asset("teapot.obj")});
  EXPECT_FALSE(fs::exists(exr));
}

// --charts auto lists the counts it tried (text and JSON) and builds the best; a count out of range or a word
// other than auto is a one-line usage error.
TEST(Cli, ChartsAutoListsTheCountsTriedAndBuildsTheBest) {
  const std::string exr = output("charts_auto.exr");
  fs::remove(exr);
  const std::string args = "build " + asset("spot.obj") + " -o " + exr + " --budget 4096 --levels 1 --charts auto";
  Outcome text = run(args + " -q --metric-samples 0");
  ASSERT_EQ(text.code, 0) << text.out;
  EXPECT_NE(text.out.find("chart count        tried 25: "), std::string::npos) << text.out;
  Outcome json = run(args + " --json --metric-samples 0");
  ASSERT_EQ(json.code, 0) << json.out;
  const auto j = nlohmann::json::parse(json.out.substr(json.out.find('{')), nullptr, false);
  ASSERT_TRUE(j.is_object()) << json.out;
  const nlohmann::json& tries = j.at("build").at("chart_count_tries");
  ASSERT_GE(tries.size(), 3u);
  double best = -1e300;
  for (const auto& t : tries) best = std::max(best, t.at("geometry_psnr_db").get<double>());
  Outcome info = run("info " + exr);
  bool chosen_is_best = false;
  for (const auto& t : tries)
    if (t.at("geometry_psnr_db").get<double>() == best)
      chosen_is_best = chosen_is_best ||
                       info.out.find("charts=" + std::to_string(t.at("charts").get<int>()) + " ") != std::string::npos;
  EXPECT_TRUE(chosen_is_best) << info.out << "\n" << tries.dump();
  expectRefusedInOneLine({"build " + asset("spot.obj") + " -o " + exr + " --charts 0",
                          "build " + asset("spot.obj") + " -o " + exr + " --charts many"});
}

// Levels of detail from the command line: build writes the chain, info lists it, export takes any level,
// render --lod picks one (auto: never finer farther away), and a level the file lacks is one line, exit 2.
// build --up records the up axis; render takes it from the header unless --up overrides it; a bad axis is a
// one-line usage error.
TEST(Cli, TheUpAxisBuildRecordsIsTheOneRenderUses) {
  const std::string exr = output("teapot_up.exr"), a = output("up_recorded.png"), b = output("up_y.png"),
                    c = output("up_z.png");
  Outcome built =
      run("build " + asset("teapot.obj") + " -o " + exr + " --budget 4096 --levels 1 -q --metric-samples 0 --up +z");
  ASSERT_EQ(built.code, 0) << built.out;
  Outcome info = run("info " + exr);
  EXPECT_NE(info.out.find("\nup                 +z\n"), std::string::npos) << info.out;
  for (const auto& [png, flag] : {std::pair{a, ""}, std::pair{b, " --up +y"}, std::pair{c, " --up z"}}) {
    Outcome r = run("render " + exr + " -o " + png + " --size 96x96" + flag);
    ASSERT_EQ(r.code, 0) << r.out;
  }
  auto recorded = mcgim::readPng(a), y = mcgim::readPng(b), z = mcgim::readPng(c);
  ASSERT_TRUE(recorded && y && z);
  EXPECT_EQ(recorded->rgba, z->rgba);
  EXPECT_NE(recorded->rgba, y->rgba);
  Outcome bad = run("render " + exr + " -o " + output("up_bad.png") + " --up w");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--up w: expected +x, -x, +y, -y, +z or -z"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(output("up_bad.png")));
}

TEST(Cli, LevelsAreBuiltListedExportedAndRenderedByProjectedError) {
  const std::string exr = output("fandisk_levels.exr"), ply = output("fandisk_level2.ply"), png = output("lod.png");
  for (const std::string& f : {exr, ply, png}) fs::remove(f);
  Outcome b = run("build " + asset("fandisk.obj") + " -o " + exr + " --budget 16384 --levels 3 -q --metric-samples 0");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("levels             3\n"), std::string::npos) << b.out;
  Outcome i = run("info " + exr);
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("levels             3"), std::string::npos) << i.out;
  for (const char* row : {"\n  0  ", "\n  1  ", "\n  2  "})
    EXPECT_NE(i.out.find(row), std::string::npos) << row << i.out;
  Outcome e = run("export " + exr + " --level 2 -o " + ply);
  ASSERT_EQ(e.code, 0) << e.out;
  ASSERT_TRUE(fs::exists(ply));
  auto level2 = mcgim::loadMesh(ply);
  ASSERT_TRUE(level2.ok());
  auto levels = mcgim::readMcgimLevels(exr);
  ASSERT_TRUE(levels.ok());
  EXPECT_EQ(level2->faces.size(), mcgim::measureReconstruction((*levels)[2]).triangles -
                                      mcgim::measureReconstruction((*levels)[2]).degenerate_triangles);
  auto drawnAt = [&](const std::string& zoom) {
    Outcome r = run("render " + exr + " -o " + png + " --size 256x256 --lod auto --zoom " + zoom);
    EXPECT_EQ(r.code, 0) << r.out;
    const size_t at = r.out.find("level              ");
    EXPECT_NE(at, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("the coarsest within 1 pixel"), std::string::npos) << r.out;
    return at == std::string::npos ? -1 : std::atoi(r.out.c_str() + at + 19);
  };
  int previous = 0;
  for (const char* zoom : {"2", "1", "0.5", "0.25", "0.125"}) {  // each twice as far as the last
    const int drawn = drawnAt(zoom);
    EXPECT_GE(drawn, previous) << "zoom " << zoom;
    previous = drawn;
  }
  EXPECT_EQ(previous, 2) << "far away, the coarsest level";
  Outcome fixed = run("render " + exr + " -o " + png + " --size 64x64 --lod 1");
  EXPECT_EQ(fixed.code, 0) << fixed.out;
  EXPECT_NE(fixed.out.find("level              1 of 3"), std::string::npos) << fixed.out;
  expectRefusedInOneLine({"export " + exr + " --level 3 -o " + output("x.ply"),
                          "render " + exr + " -o " + output("x.png") + " --lod 3",
                          "render " + exr + " -o " + output("x.png") + " --lod fine",
                          "render " + exr + " -o " + output("x.png") + " --lod auto --pixel-error 0"});
  EXPECT_FALSE(fs::exists(output("x.ply")));
  EXPECT_FALSE(fs::exists(output("x.png")));
  // A chain cut short (its last level's samples gone) is refused by every reader in one line.
  const std::string cut = output("fandisk_levels_cut.exr");
  const std::string bytes = slurp(exr);
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 9 / 10);
  expectRefusedInOneLine({"info " + cut, "export " + cut + " --level 0 -o " + output("x.ply"),
                          "render " + cut + " -o " + output("x.png")});
  EXPECT_FALSE(fs::exists(output("x.ply")));
}

// --normal-map K writes each level's normal map beside the chain; render --normal-map shades every level with
// its own and names a missing one.
TEST(Cli, NormalMapsAreWrittenBesideTheChainAndShadeEveryLevel) {
  const std::string exr = output("nm_fandisk.exr"), png = output("nm.png");
  const std::string map0 = output("nm_fandisk.normals0.png"), map1 = output("nm_fandisk.normals1.png");
  for (const std::string& f : {exr, png, map0, map1}) fs::remove(f);
  Outcome b = run("build " + asset("fandisk.obj") + " -o " + exr +
                  " --budget 4096 --levels 2 --normal-map 2 -q --metric-samples 0");
  ASSERT_EQ(b.code, 0) << b.out;
  ASSERT_TRUE(fs::exists(map0)) << b.out;
  ASSERT_TRUE(fs::exists(map1)) << b.out;
  auto levels = mcgim::readMcgimLevels(exr);
  ASSERT_TRUE(levels.ok());
  auto m1 = mcgim::readPng(map1);
  ASSERT_TRUE(m1.ok());
  EXPECT_EQ((m1->width - 1) % ((*levels)[1].width - 1), 0) << "a k× texture of level 1's grid";
  for (const char* lod : {"0", "1", "auto"}) {
    Outcome r = run("render " + exr + " -o " + png + " --size 96x96 --normal-map --lod " + lod);
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("normal-map"), std::string::npos) << r.out;
  }
  fs::remove(map1);
  Outcome missing = run("render " + exr + " -o " + output("nm_missing.png") + " --normal-map --lod 1");
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_EQ(lines(missing.out), 1u) << missing.out;
  EXPECT_NE(missing.out.find(map1), std::string::npos) << missing.out;
  EXPECT_FALSE(fs::exists(output("nm_missing.png")));
}

// The compact form: `build -o X.mcz` writes it directly, every reader takes it, decode → encode reproduces its
// bytes, and the default bits are measured against the source.
TEST(Cli, McZFilesRoundTripThroughEveryReaderAndBackToTheSameBytes) {
  const std::string mcz = output("woody.mcz"), exr = output("woody_decoded.exr"), again = output("woody_again.mcz");
  const std::string measured = output("woody_measured.mcz"), ply = output("woody_mcz.ply"),
                    png = output("woody_mcz.png");
  for (const std::string& f : {mcz, exr, again, measured, ply, png}) fs::remove(f);
  Outcome b = run("build " + asset("woody.obj") + " -o " + mcz +
                  " --budget 4096 --charts 10 --bits 12 -q --metric-samples 20000");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("watertight         yes"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("12 bits per coordinate"), std::string::npos) << b.out;
  Outcome i = run("info " + mcz);
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("quantization       12 bits per coordinate"), std::string::npos) << i.out;
  EXPECT_EQ(run("export " + mcz + " -o " + ply).code, 0);
  EXPECT_TRUE(fs::exists(ply));
  EXPECT_EQ(run("compare " + asset("woody.obj") + " " + mcz + " --samples 20000").code, 0);
  Outcome r = run("render " + mcz + " -o " + png + " --size 64x64");
  EXPECT_EQ(r.code, 0) << r.out;
  Outcome d = run("decode " + mcz + " -o " + exr);
  ASSERT_EQ(d.code, 0) << d.out;
  Outcome e = run("encode " + exr + " -o " + again);
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_EQ(slurp(again), slurp(mcz)) << "decode then encode must give the same file";
  // Without --bits, an unquantized MCGIM is measured against its source (recorded in the header).
  const std::string plain = output("woody_plain.exr");
  ASSERT_EQ(
      run("build " + asset("woody.obj") + " -o " + plain + " --budget 4096 --charts 10 -q --metric-samples 0").code, 0);
  Outcome m = run("encode " + plain + " -o " + measured + " --metric-samples 20000");
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NE(m.out.find("bits tried"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("the fewest within 0.50 dB"), std::string::npos) << m.out;
  // Refusals: one line, exit 2, nothing written.
  expectRefusedInOneLine({"encode " + plain + " -o " + output("x.exr"), "decode " + mcz + " -o " + output("x.mcz"),
                          "encode " + plain + " -o " + output("x.mcz") + " --bits 0",
                          "encode " + plain + " -o " + output("x.mcz") + " --bits 25"});
  EXPECT_FALSE(fs::exists(output("x.mcz")));
  EXPECT_FALSE(fs::exists(output("x.exr")));
}

// `--regularize N` (§4.6 regularization across the zippered boundaries) reports the variables it moved and keeps
// the MCGIM watertight; a negative count is bad usage and writes nothing.
TEST(Cli, BuildRegularizeReportsTheMovedSamplesAndRefusesANegativeCount) {
  std::string exr = output("woody_regularized.exr");
  fs::remove(exr);
  Outcome bad = run("build " + asset("woody.obj") + " -o " + exr + " --budget 16384 --charts 10 --regularize -1");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_FALSE(fs::exists(exr));
  Outcome b = run("build " + asset("woody.obj") + " -o " + exr +
                  " --budget 16384 --charts 10 -q --metric-samples 20000 --regularize 5");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("regularized        "), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("watertight         yes"), std::string::npos) << b.out;
  EXPECT_TRUE(fs::exists(exr));
}

// Pixels of a render that differ from its top-left (background) pixel.
size_t coveredPixels(const std::string& png) {
  auto im = mcgim::readPng(png);
  EXPECT_TRUE(im) << png;
  if (!im) return 0;
  size_t covered = 0;
  for (size_t i = 0; i < im->rgba.size(); i += 4)
    covered += !std::equal(im->rgba.begin() + long(i), im->rgba.begin() + long(i) + 3, im->rgba.begin());
  return covered;
}

// `render --zoom` magnifies towards the box centre: the model covers more of the picture, and an
// out-of-range zoom or an unknown --filter is refused.
TEST(Cli, RenderZoomMagnifiesAndOutOfRangeZoomIsRefused) {
  setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 0);  // lavapipe unless set
  const std::string framed = output("zoom1.png"), zoomed = output("zoom3.png");
  fs::remove(framed);
  fs::remove(zoomed);
  const std::string args = " --budget 4096 --charts 10 --no-optimize --size 160x120 --mode normals";
  Outcome a = run("render " + asset("woody.obj") + " -o " + framed + args);
  ASSERT_EQ(a.code, 0) << a.out;
  Outcome b = run("render " + asset("woody.obj") + " -o " + zoomed + args + " --zoom 3");
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_GT(coveredPixels(zoomed), 2 * coveredPixels(framed));
  Outcome c = run("render " + asset("woody.obj") + " -o " + output("zoom0.png") + args + " --zoom 0");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.out.find("--zoom"), std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(output("zoom0.png")));
  Outcome d = run("render " + asset("woody.obj") + " -o " + output("filter.png") + args + " --filter bilinear");
  EXPECT_EQ(d.code, 2);
  EXPECT_EQ(lines(d.out), 1u) << d.out;
  EXPECT_NE(d.out.find("unknown texture filter 'bilinear'"), std::string::npos) << d.out;
  EXPECT_FALSE(fs::exists(output("filter.png")));
}

// `render --supersample N` antialiases at the same output size; N outside [1, 8] is refused before any work.
TEST(Cli, RenderSupersampleAntialiasesAtTheSameSizeAndRefusesZero) {
  setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 0);  // lavapipe unless set
  const std::string exr = output("supersample_woody.exr"), one = output("ss1.png"), two = output("ss2.png");
  Outcome b = run("build " + asset("woody.obj") + " -o " + exr +
                  " --budget 4096 --charts 10 --no-optimize -q "
                  "--metric-samples 0");
  ASSERT_EQ(b.code, 0) << b.out;
  const std::string args = " --size 160x120 --mode shaded";
  Outcome r1 = run("render " + exr + " -o " + one + args);
  ASSERT_EQ(r1.code, 0) << r1.out;
  Outcome r2 = run("render " + exr + " -o " + two + args + " --supersample 2");
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_NE(r2.out.find("rendered 160x120"), std::string::npos) << r2.out;
  auto a = mcgim::readPng(one), c = mcgim::readPng(two);
  ASSERT_TRUE(a && c);
  EXPECT_EQ(c->width, 160);
  EXPECT_EQ(c->height, 120);
  EXPECT_NE(a->rgba, c->rgba);
  for (const char* bad : {"0", "9"}) {
    fs::remove(output("ss_bad.png"));
    Outcome r = run("render " + exr + " -o " + output("ss_bad.png") + args + " --supersample " + bad);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_EQ(lines(r.out), 1u) << r.out;
    EXPECT_NE(r.out.find("--supersample"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(output("ss_bad.png")));
  }
}

// The corpus of malformed files: every one is refused with exit code 2 and one line naming the file, by the
// subcommand a user would run first, and `build` leaves no output behind.
TEST(Cli, EveryBadFileIsOneLineErrorWithExitCode2) {
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(std::string(MCGIM_TEST_DATA_DIR) + "/bad")) {
    std::string path = entry.path().string();
    if (entry.path().filename().string().rfind("bad_", 0) != 0) continue;
    ++files;
    Outcome r = run("info '" + path + "'");
    EXPECT_EQ(r.code, 2) << path << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << path << ": " << r.out;
    EXPECT_NE(r.out.find(path), std::string::npos) << r.out;
    if (entry.path().extension() != ".exr" && entry.path().extension() != ".mcz") {
      std::string out = output("bad_build.exr");
      fs::remove(out);
      Outcome b = run("build '" + path + "' -o " + out + " -q --metric-samples 0");
      EXPECT_EQ(b.code, 2) << path << ": " << b.out;
      EXPECT_FALSE(fs::exists(out)) << path;
    }
  }
  EXPECT_GE(files, 30u);
}

// A budget too small for the charts is a one-line error (exit code 2) about the budget, and nothing
// is written.
TEST(Cli, BudgetTooSmallIsOneLineErrorAndNoOutput) {
  std::string out = output("tiny_budget.exr");
  removeAll(out);
  for (const char* budget : {"16", "64"}) {
    Outcome r = run("build " + asset("woody.obj") + " -o " + out + " --budget " + budget +
                    " --charts 25 -q --metric-samples 0");
    EXPECT_EQ(r.code, 2) << budget << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << r.out;
    EXPECT_NE(r.out.find("budget"), std::string::npos) << r.out;
    EXPECT_TRUE(leftovers(out).empty()) << r.out;
  }
}

// ... and names the smallest budget that would work end to end (pack, sample and zipper), and that budget does
// work.
TEST(Cli, BudgetTooSmallNamesTheSmallestBudgetThatWorks) {
  std::string out = output("small_budget.exr");
  removeAll(out);
  Outcome r = run("build " + asset("woody.obj") + " -o " + out + " --budget 64 --charts 10 -q --metric-samples 0");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_TRUE(leftovers(out).empty()) << r.out;
  const std::string named = "smallest budget that fits is ";
  const size_t at = r.out.find(named);
  ASSERT_NE(at, std::string::npos) << r.out;
  const size_t digits = at + named.size();
  const std::string budget = r.out.substr(digits, r.out.find_first_not_of("0123456789", digits) - digits);
  ASSERT_FALSE(budget.empty()) << r.out;
  EXPECT_GT(std::stoul(budget), 64u);
  Outcome ok =
      run("build " + asset("woody.obj") + " -o " + out + " --budget " + budget + " --charts 10 -q --metric-samples 0");
  EXPECT_EQ(ok.code, 0) << "--budget " << budget << ": " << ok.out;
  EXPECT_TRUE(fs::exists(out));
  removeAll(out);
}

// The output of `build` may not be its input, however the path is spelt; the input stays as it was.
TEST(Cli, BuildRefusesToOverwriteItsInput) {
  std::string in = output("build_self.exr");
  std::ofstream(in) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::string before = slurp(in);
  fs::path dir = fs::path(in).parent_path();
  std::string respelt = (dir / ".." / dir.filename() / fs::path(in).filename()).string();
  for (const std::string& o : {in, respelt}) {
    Outcome r = run("build " + in + " -o " + o + " -q --metric-samples 0");
    EXPECT_EQ(r.code, 2) << o << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << r.out;
    EXPECT_NE(r.out.find("overwrite the input"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(in), before);
  }
  fs::remove(in);
}

// A missing output folder is refused before any work, for every subcommand that writes a file.
TEST(Cli, OutputInMissingFolderIsRefusedBySubcommandsThatWrite) {
  const std::string missing = "/nonexistent-folder-mcgim/out";
  std::string exr = output("missing_src.exr");
  fs::remove(exr);
  ASSERT_EQ(run("build " + asset("woody.obj") + " -o " + exr + " --budget 4096 --charts 8 -q --metric-samples 0").code,
            0);
  for (const std::string& args :
       {"build " + asset("woody.obj") + " -o " + missing + ".exr -q", "export " + exr + " -o " + missing + ".ply",
        "chartify " + asset("woody.obj") + " -o " + missing + ".ply"}) {
    Outcome r = run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << args << ": " << r.out;
    EXPECT_NE(r.out.find("does not exist"), std::string::npos) << args << ": " << r.out;
  }
  EXPECT_FALSE(fs::exists("/nonexistent-folder-mcgim"));
  fs::remove(exr);
}

// No failure leaves a file behind: neither the output nor a temporary sibling, for bad input, a bad budget or
// an input that does not exist, whatever the subcommand.
TEST(Cli, NoFailureLeavesAFileBehind) {
  const std::string bad_mesh = std::string(MCGIM_TEST_DATA_DIR) + "/bad/bad_truncated.ply";
  const std::string bad_exr = std::string(MCGIM_TEST_DATA_DIR) + "/bad/bad_truncated.exr";
  std::string out = output("nothing_left");
  removeAll(out);
  struct Attempt {
    std::string args;
    int code;
  };
  for (const Attempt& a : std::vector<Attempt>{
           {"build " + bad_mesh + " -o " + out + ".exr -q --metric-samples 0", 2},
           {"build " + asset("woody.obj") + " -o " + out + ".exr --budget 64 -q --metric-samples 0", 2},
           {"build /nonexistent/mesh.obj -o " + out + ".exr -q", 2},
           {"export " + bad_exr + " -o " + out + ".ply", 2},
           {"export /nonexistent/in.exr -o " + out + ".obj", 2},
           {"chartify " + bad_mesh + " -o " + out + ".ply", 2},
           {"pack " + bad_mesh + " --png " + out + ".png", 2},
           {"render " + bad_exr + " -o " + out + ".png", 2},
           {"encode " + bad_exr + " -o " + out + ".mcz --bits 12", 2},
           {"decode " + std::string(MCGIM_TEST_DATA_DIR) + "/bad/bad_checksum.mcz -o " + out + ".exr", 2},
       }) {
    Outcome r = run(a.args);
    EXPECT_EQ(r.code, a.code) << a.args << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << a.args << ": " << r.out;
    EXPECT_TRUE(leftovers(out).empty()) << a.args << " left " << leftovers(out).front();
    removeAll(out);
  }
}

namespace {

// Writes `json` to the test output folder as NAME.json; its path.
std::string writeScene(const std::string& name, const std::string& json) {
  const std::string path = output(name + ".json");
  std::ofstream(path) << json;
  return path;
}

}  // namespace

TEST(Cli, BadSceneFilesAreRefusedInOneLineNamingTheKeyAndDrawNothing) {
  const std::string spot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"instances": [{"mcgim": ")" + spot + R"(", "colour": 1}]})", "instances[0].colour"},
      {R"({"instances": [{"mcgim": "missing.exr"}]})", "instances[0].mcgim"},
      {R"({"instances": [{"mcgim": ")" + spot + R"(", "rotation": [0, 0, 0, 2]}]})", "instances[0].rotation"},
      {R"({"instances": [{"mcgim": ")" + spot + R"(", "scale": -1}]})", "instances[0].scale"},
      {R"({"instances": []})", "instances"},
      {R"({"instances": [{"mcgim": ")" + spot + R"("}], "camera": {"eye": [0, 0, 0], "target": [0, 0, 0]}})", "camera"},
      {R"({"instances": [)", "not JSON"}};
  const std::string out = output("bad_scene.png");
  removeAll(out);
  for (size_t k = 0; k < cases.size(); ++k) {
    const std::string scene = writeScene("bad_scene" + std::to_string(k), cases[k].first);
    Outcome bad = run("render " + scene + " -o " + out);
    EXPECT_EQ(bad.code, 2) << cases[k].first << ": " << bad.out;
    EXPECT_EQ(lines(bad.out), 1u) << bad.out;
    EXPECT_NE(bad.out.find("bad_scene" + std::to_string(k) + ".json: " + cases[k].second), std::string::npos)
        << bad.out;
  }
  EXPECT_TRUE(leftovers(out).empty());
  expectRefusedInOneLine({"render " + spot + " --grid 3 -o " + out, "render " + spot + " --grid 0x2 -o " + out,
                          "render " + spot + " --grid 2x2 --cull maybe -o " + out});
}

TEST(Cli, ASceneFileAndAGridRenderCulledAndUnculledAlike) {
  const std::string spot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";
  const std::string scene = writeScene("scene", R"({"instances": [
      {"mcgim": ")" + spot + R"("},
      {"mcgim": ")" + spot + R"(", "translation": [1.5, 0, 0], "rotation": [0, 0.7071068, 0, 0.7071068]},
      {"mcgim": ")" + spot + R"(", "translation": [-1.5, 0, 0], "scale": 0.5}],
    "camera": {"eye": [0, 0.5, 3], "target": [0, 0, 0], "fov": 50}})");
  for (const std::string& input : {scene, spot + " --grid 3x2"}) {
    const std::string on = output("scene_on.png"), off = output("scene_off.png");
    Outcome culled = run("render " + input + " -o " + on + " --size 320x240 --validation");
    Outcome unculled = run("render " + input + " -o " + off + " --size 320x240 --cull off --validation");
    ASSERT_EQ(culled.code, 0) << culled.out;
    ASSERT_EQ(unculled.code, 0) << unculled.out;
    EXPECT_EQ(culled.out.find("validation"), std::string::npos) << culled.out;
    EXPECT_NE(culled.out.find("tiles drawn"), std::string::npos) << culled.out;
    EXPECT_NE(unculled.out.find("culling off"), std::string::npos) << unculled.out;
    auto a = mcgim::readPng(on), b = mcgim::readPng(off);
    ASSERT_TRUE(a && b);
    EXPECT_LE(mcgim::diffImages(*a, *b, 0).fraction, 0.0005) << input;
    EXPECT_GT(coveredPixels(on), 1000u) << input;
  }
}

TEST(Cli, BenchSceneTimesTheCulledAndUnculledRowsAskedFor) {
  const std::string spot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";
  const std::string args = "bench scene " + spot + " --grid 3x2 --frames 1 --size 160x120";
  Outcome both = run(args + " --occlusion");
  ASSERT_EQ(both.code, 0) << both.out;
  for (const char* row : {"inside   on ", "inside   occl", "inside   off", "outside  on ", "above    off"})
    EXPECT_NE(both.out.find(row), std::string::npos) << row << "\n" << both.out;
  EXPECT_NE(both.out.find("unculled / culled frame time"), std::string::npos) << both.out;
  Outcome off = run(args + " --cull off");
  ASSERT_EQ(off.code, 0) << off.out;
  EXPECT_EQ(off.out.find("inside   on "), std::string::npos) << off.out;
  EXPECT_NE(off.out.find("inside   off"), std::string::npos) << off.out;
  expectRefusedInOneLine({args + " --cull maybe"});
}

// bench scene --json: the rows asked for, each view's culled rows against its unculled one (the ratio of their
// frame times), and with a mesh input the build's lines stay off stdout.
TEST(Cli, BenchSceneJsonHoldsEveryRowTheTextPrints) {
  const std::string spot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";
  const std::string args = "bench scene " + spot + " --grid 3x2 --frames 1 --size 160x120";
  const TextAndJson run = runTextAndJson(args + " --occlusion");
  ASSERT_TRUE(run.ok()) << run.json_run.out << run.json_run.err;
  const SplitOutcome& text = run.text;
  const nlohmann::json& j = run.json;
  expectTypes(j, {{"input", "string"},
                  {"grid", "string"},
                  {"instances", "number"},
                  {"width", "number"},
                  {"height", "number"},
                  {"device", "string"},
                  {"frames", "number"},
                  {"up", "string"},
                  {"lod", "number|string"},
                  {"pixel_error", "number"},
                  {"cull", "string"},
                  {"occlusion", "boolean"},
                  {"rows", "array"},
                  {"comparisons", "array"}});
  EXPECT_EQ(j.at("instances").get<size_t>(), 6u);
  EXPECT_EQ(j.at("width").get<int>(), 160);
  const nlohmann::json& rows = j.at("rows");
  ASSERT_EQ(rows.size(), 9u);  // inside, outside, above × on, occl, off
  auto row = [&](const std::string& view, const std::string& cull) -> const nlohmann::json& {
    for (const nlohmann::json& r : rows)
      if (r.at("view") == view && r.at("cull") == cull) return r;
    ADD_FAILURE() << view << " " << cull << " missing in " << rows.dump();
    return rows[0];
  };
  for (const nlohmann::json& r : rows) {
    expectTypes(r, {{"view", "string"},
                    {"cull", "string"},
                    {"tiles_drawn", "number"},
                    {"tiles", "number"},
                    {"triangles_drawn", "number"},
                    {"triangles", "number"},
                    {"draws", "number"},
                    {"frame_ms", "number"}});
    const std::string line =
        format("%-8s %-4s %9zu %9zu %11zu %11zu %7zu ", r.at("view").get<std::string>().c_str(),
               r.at("cull").get<std::string>().c_str(), r.at("tiles_drawn").get<size_t>(), r.at("tiles").get<size_t>(),
               r.at("triangles_drawn").get<size_t>(), r.at("triangles").get<size_t>(), r.at("draws").get<size_t>());
    EXPECT_NE(text.out.find(line), std::string::npos) << line << "\n" << text.out;
    EXPECT_LE(r.at("tiles_drawn").get<size_t>(), r.at("tiles").get<size_t>()) << r.dump();
    if (r.at("cull") == "off") {
      EXPECT_EQ(r.at("tiles_drawn"), r.at("tiles")) << r.dump();
    }
  }
  EXPECT_EQ(row("above", "on").at("tiles_drawn").get<size_t>(), 0u);
  const nlohmann::json& comparisons = j.at("comparisons");
  ASSERT_EQ(comparisons.size(), 6u);  // per view: on and occl against off
  for (const nlohmann::json& c : comparisons) {
    expectTypes(c, {{"view", "string"},
                    {"cull", "string"},
                    {"unculled_per_culled", "number|null"},
                    {"identical", "boolean"},
                    {"differing_pixels", "number"}});
    EXPECT_EQ(c.at("identical").get<bool>(), c.at("differing_pixels").get<size_t>() == 0) << c.dump();
    const double on = row(c.at("view"), c.at("cull")).at("frame_ms"), off = row(c.at("view"), "off").at("frame_ms");
    if (on > 0) expectRatio(c.at("unculled_per_culled").get<double>(), off, on);
  }
  const auto off = stdoutJson(runApart(args + " --cull off --json"));
  ASSERT_TRUE(off.is_object());
  EXPECT_EQ(off.at("rows").size(), 3u);
  EXPECT_EQ(off.at("comparisons").size(), 0u);
  const SplitOutcome built = runApart("bench scene " + asset("woody.obj") +
                                      " --budget 1024 --grid 2x1 --frames 1 --size 160x120 --cull on --json");
  ASSERT_EQ(built.code, 0) << built.out << built.err;
  const auto b = stdoutJson(built);
  ASSERT_TRUE(b.is_object()) << built.out;
  EXPECT_EQ(b.at("instances").get<size_t>(), 2u);
  EXPECT_EQ(b.at("rows").size(), 3u);
}

// bench builder --json: the text's rows (faces, budget, defined samples), each row's stages adding up to its total,
// the growth between the subdivision levels as the ratio of their rows; the JSON file holds the same rows.
TEST(Cli, BenchBuilderJsonHoldsEveryRowTheTextPrints) {
  const std::string file = output("bench_builder.json");
  const std::string args = "bench builder --mesh " + asset("woody.obj") +
                           " --budgets 1024,2048 --subdivisions 1 --speedup-threads 2 --charts 8 --no-optimize --csv " +
                           output("bench_builder.csv") + " --json-file " + file;
  const TextAndJson run = runTextAndJson(args);
  ASSERT_TRUE(run.ok()) << run.json_run.out << run.json_run.err;
  const SplitOutcome& text = run.text;
  const nlohmann::json& j = run.json;
  expectTypes(j, {{"mesh", "string"},
                  {"budgets", "array"},
                  {"subdivisions", "number"},
                  {"subdivision_budget", "number"},
                  {"charts", "number"},
                  {"optimize", "boolean"},
                  {"rows", "array"},
                  {"growth", "array"},
                  {"speedup", "object"},
                  {"ok", "boolean"},
                  {"csv_file", "string"},
                  {"json_file", "string"}});
  EXPECT_EQ(j.at("subdivision_budget").get<size_t>(), 2048u);
  EXPECT_TRUE(j.at("ok").get<bool>());
  const nlohmann::json& rows = j.at("rows");
  ASSERT_EQ(rows.size(), 5u);  // two budgets, one subdivision, the middle budget on 1 and 2 threads
  for (const nlohmann::json& r : rows) {
    expectTypes(r, {{"mesh", "string"},
                    {"subdivisions", "number"},
                    {"faces", "number"},
                    {"budget", "number"},
                    {"ok", "boolean"},
                    {"error", "null"},
                    {"total_seconds", "number"},
                    {"peak_mib", "number"},
                    {"defined_samples", "number"},
                    {"stage_seconds", "object"}});
    const std::string line = format("%9zu %8zu ", r.at("faces").get<size_t>(), r.at("budget").get<size_t>());
    EXPECT_NE(text.out.find(line), std::string::npos) << line << "\n" << text.out;
    const std::string defined = format(" MiB %8zu ", r.at("defined_samples").get<size_t>());
    EXPECT_NE(text.out.find(defined), std::string::npos) << defined << "\n" << text.out;
    double stages = 0;
    for (const auto& [stage, seconds] : r.at("stage_seconds").items()) stages += seconds.get<double>();
    EXPECT_NEAR(stages, r.at("total_seconds").get<double>(), 1e-9) << r.dump();
  }
  EXPECT_EQ(rows[2].at("subdivisions").get<int>(), 1);
  EXPECT_EQ(rows[2].at("faces").get<size_t>(), 4 * rows[1].at("faces").get<size_t>());
  ASSERT_EQ(j.at("growth").size(), 1u);
  const nlohmann::json& g = j.at("growth")[0];
  EXPECT_EQ(g.at("from_faces"), rows[1].at("faces"));
  EXPECT_EQ(g.at("to_faces"), rows[2].at("faces"));
  expectRatio(g.at("time_ratio").get<double>(), rows[2].at("total_seconds").get<double>(),
              rows[1].at("total_seconds").get<double>());
  EXPECT_DOUBLE_EQ(g.at("faces_ratio").get<double>(), 4.0);
  const std::string growth =
      format("growth %zu -> %zu faces", g.at("from_faces").get<size_t>(), g.at("to_faces").get<size_t>());
  EXPECT_NE(text.out.find(growth), std::string::npos) << growth << "\n" << text.out;
  const nlohmann::json& speedup = j.at("speedup");
  EXPECT_EQ(rows[3].at("threads").get<int>(), 1);
  EXPECT_EQ(rows[4].at("threads").get<int>(), 2);
  EXPECT_TRUE(rows[2].at("threads").is_null());
  EXPECT_EQ(speedup.at("budget").get<size_t>(), 2048u);
  EXPECT_EQ(speedup.at("threads").get<int>(), 2);
  EXPECT_TRUE(speedup.at("identical_defined").get<bool>());
  EXPECT_EQ(rows[3].at("defined_samples"), rows[1].at("defined_samples"));
  expectRatio(speedup.at("speedup").get<double>(), rows[3].at("total_seconds").get<double>(),
              rows[4].at("total_seconds").get<double>());
  EXPECT_NE(text.out.find("speed-up 2 threads over 1: x"), std::string::npos) << text.out;
  EXPECT_EQ(nlohmann::json::parse(slurp(file), nullptr, false), rows);
}

// --json-file names the rows' JSON file (bench-builder.json unless given); --json is a flag, not a file name.
TEST(Cli, BenchBuilderJsonFileWritesTheRowsThere) {
  const std::string csv = output("bench_builder_file.csv"), file = output("bench_builder_file.json");
  fs::remove(csv);
  fs::remove(file);
  const std::string args = "bench builder --mesh " + asset("woody.obj") +
                           " --budgets 1024 --subdivisions 0 --speedup-threads 1 --charts 8 --no-optimize --csv " + csv;
  Outcome r = run(args + " --json-file " + file);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("wrote " + csv + " and " + file), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(csv));
  const auto rows = nlohmann::json::parse(slurp(file), nullptr, false);
  ASSERT_TRUE(rows.is_array()) << slurp(file);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("budget").get<size_t>(), 1024u);
  EXPECT_TRUE(rows[0].at("ok").get<bool>());
  expectRefusedInOneLine({args + " --json " + file});
}

// bench engine --json: a row per size with the text's triangle counts, its ratios those of its times.
TEST(Cli, BenchEngineJsonHoldsEveryRowTheTextPrints) {
  const std::string args = "bench engine --sizes 16,32 --repetitions 1";
  const TextAndJson run = runTextAndJson(args);
  ASSERT_TRUE(run.ok()) << run.json_run.out << run.json_run.err;
  const SplitOutcome& text = run.text;
  const nlohmann::json& j = run.json;
  expectTypes(j, {{"device", "string"},
                  {"clock", "string"},
                  {"sizes", "array"},
                  {"repetitions", "number"},
                  {"frame_size", "number"},
                  {"rows", "array"},
                  {"expand_per_copy_goal", "number"},
                  {"draw_per_ordinary_goal", "number"}});
  const std::string device = "device: " + j.at("device").get<std::string>() + " (" + j.at("clock").get<std::string>();
  EXPECT_NE(text.out.find(device), std::string::npos) << device << "\n" << text.out;
  const nlohmann::json& rows = j.at("rows");
  ASSERT_EQ(rows.size(), 2u);
  for (size_t k = 0; k < rows.size(); ++k) {
    const nlohmann::json& r = rows[k];
    expectTypes(r, {{"size", "number"},
                    {"triangles", "number"},
                    {"fixed_indices", "number"},
                    {"compacted", "boolean"},
                    {"expand_ms", "number"},
                    {"expand_compacted_ms", "number|null"},
                    {"copy_ms", "number"},
                    {"expand_per_copy", "number|null"},
                    {"draw_compacted_ms", "number|null"},
                    {"draw_fixed_ms", "number"},
                    {"draw_ordinary_ms", "number"},
                    {"compacted_per_ordinary", "number|null"},
                    {"fixed_per_ordinary", "number|null"}});
    EXPECT_EQ(r.at("size").get<int>(), k == 0 ? 16 : 32);
    const std::string line = format("%6d %10zu ", r.at("size").get<int>(), r.at("triangles").get<size_t>());
    EXPECT_NE(text.out.find(line), std::string::npos) << line << "\n" << text.out;
    EXPECT_EQ(r.at("compacted").get<bool>(), !r.at("draw_compacted_ms").is_null()) << r.dump();
    if (r.at("copy_ms").get<double>() > 0)
      expectRatio(r.at("expand_per_copy").get<double>(), r.at("expand_ms").get<double>(),
                  r.at("copy_ms").get<double>());
    if (r.at("draw_ordinary_ms").get<double>() > 0)
      expectRatio(r.at("fixed_per_ordinary").get<double>(), r.at("draw_fixed_ms").get<double>(),
                  r.at("draw_ordinary_ms").get<double>());
  }
}

// bench compress --json: the .mcz and Draco rows of the text (the same bytes), the JSON file's rows, and the
// summary's ratio that of its bytes (null where the text shows "-").
TEST(Cli, BenchCompressJsonHoldsEveryRowTheTextPrints) {
  const std::string dir = output("bench_compress");
  const std::string args = "bench compress --meshes " + asset("woody.obj") +
                           " --budgets 2048 --bits 12 --qp 4,8 --targets 70,80 --metric-samples 20000 "
                           "--repetitions 1 --out-dir " +
                           dir;
  const TextAndJson run = runTextAndJson(args);
  ASSERT_TRUE(run.ok()) << run.json_run.out << run.json_run.err;
  const SplitOutcome& text = run.text;
  const nlohmann::json& j = run.json;
  expectTypes(j, {{"meshes", "array"},
                  {"budgets", "array"},
                  {"bits", "array"},
                  {"qp", "array"},
                  {"targets_psnr_db", "array"},
                  {"metric_samples", "number"},
                  {"repetitions", "number"},
                  {"seams", "boolean"},
                  {"rows", "array"},
                  {"failed_builds", "array"},
                  {"equal_psnr", "array"},
                  {"out_dir", "string"},
                  {"csv_file", "string"},
                  {"json_file", "string"},
                  {"png_file", "string|null"},
                  {"plot_script", "string"}});
  const nlohmann::json& rows = j.at("rows");
  ASSERT_EQ(rows.size(), 3u);  // one .mcz (one budget, one bits), Draco at two -qp
  for (const nlohmann::json& r : rows) {
    const bool mcz = r.at("codec") == "mcz";
    expectTypes(r, {{"mesh", "string"},
                    {"codec", "string"},
                    {"budget", mcz ? "number" : "null"},
                    {"bits", "number"},
                    {"bytes", "number"},
                    {"geometry_psnr_db", "number|null"},
                    {"decode_ms", "number"},
                    {"decode_mb_per_s", "number"},
                    {"decoded_bytes", "number"},
                    {"watertight", mcz ? "boolean" : "null"}});
    const std::string line = format("%-18s %-6s %7zu %5d %9zu ", r.at("mesh").get<std::string>().c_str(),
                                    r.at("codec").get<std::string>().c_str(), mcz ? r.at("budget").get<size_t>() : 0,
                                    r.at("bits").get<int>(), r.at("bytes").get<size_t>());
    EXPECT_NE(text.out.find(line), std::string::npos) << line << "\n" << text.out;
  }
  EXPECT_EQ(rows[0].at("codec"), "mcz");
  EXPECT_EQ(rows[1].at("bits").get<int>(), 4);
  EXPECT_EQ(nlohmann::json::parse(slurp(j.at("json_file").get<std::string>()), nullptr, false), rows);
  EXPECT_TRUE(fs::exists(j.at("csv_file").get<std::string>()));
  const nlohmann::json& summary = j.at("equal_psnr");
  ASSERT_EQ(summary.size(), 2u);  // one mesh, two targets
  for (const nlohmann::json& e : summary) {
    expectTypes(e, {{"mesh", "string"},
                    {"target_psnr_db", "number"},
                    {"draco_bytes", "number|null"},
                    {"mcz_bytes", "number|null"},
                    {"mcz_per_draco", "number|null"},
                    {"mcz_budget", "number|null"},
                    {"mcz_bits", "number|null"},
                    {"decode_speedup", "number|null"}});
    EXPECT_EQ(e.at("mcz_per_draco").is_null(), e.at("mcz_bytes").is_null() || e.at("draco_bytes").is_null());
    if (!e.at("mcz_per_draco").is_null())
      expectRatio(e.at("mcz_per_draco").get<double>(), e.at("mcz_bytes").get<double>(),
                  e.at("draco_bytes").get<double>());
  }
  EXPECT_FALSE(summary[0].at("mcz_per_draco").is_null()) << summary.dump();  // 70 dB: both reach it
  EXPECT_EQ(summary[0].at("mcz_bytes"), rows[0].at("bytes"));
}

namespace {

// `levels` (bench lod's level rows) have the keys of the README, and the CSV text `csv` their rows in order.
void expectLevelRowsAsCsv(const nlohmann::json& levels, const std::string& csv) {
  std::istringstream csv_lines(csv);
  std::string line;
  std::getline(csv_lines, line);  // the header
  for (const nlohmann::json& r : levels) {
    expectTypes(r, {{"mesh", "string"},
                    {"level", "number"},
                    {"width", "number"},
                    {"height", "number"},
                    {"defined_samples", "number"},
                    {"triangles", "number"},
                    {"geometry_psnr_db", "number|null"},
                    {"normal_psnr_db", "number|null"},
                    {"meshopt_triangles", "number"},
                    {"meshopt_geometry_psnr_db", "number|null"},
                    {"meshopt_normal_psnr_db", "number|null"},
                    {"geometry_psnr_delta_db", "number|null"}});
    ASSERT_TRUE(std::getline(csv_lines, line));
    const std::string start = format("%s,%zu,%d,%d,%zu,%zu,", r.at("mesh").get<std::string>().c_str(),
                                     r.at("level").get<size_t>(), r.at("width").get<int>(), r.at("height").get<int>(),
                                     r.at("defined_samples").get<size_t>(), r.at("triangles").get<size_t>());
    EXPECT_EQ(line.rfind(start, 0), 0u) << start << "\n" << line;
  }
}

}  // namespace

// bench lod --json: every level of the chain (the rows of the text's table, as its CSV has them), each mesh's chain
// figures, and the scene's triangles those of the levels its instances drew.
TEST(Cli, BenchLodJsonHoldsEveryLevelRowChainAndScene) {
  const std::string csv = output("bench_lod.csv");
  fs::remove(csv);
  const SplitOutcome json =
      runApart("bench lod --meshes " + asset("woody.obj") + " --scene-mesh " + asset("woody.obj") +
               " --samples 20000 --budget 2048 --scene-side 2 --frames 1 --size 160x120 "
               "--image-size 64 --csv " +
               csv + " --json");
  ASSERT_EQ(json.code, 0) << json.out << json.err;
  const nlohmann::json j = stdoutJson(json);
  ASSERT_TRUE(j.is_object()) << json.out;
  expectTypes(j, {{"meshes", "array"},
                  {"samples", "number"},
                  {"budget", "number"},
                  {"scene_mesh", "string"},
                  {"scene_side", "number"},
                  {"frames", "number"},
                  {"pixel_error", "number"},
                  {"size", "string"},
                  {"normal_map_scale", "number"},
                  {"image_size", "number"},
                  {"csv_file", "string"},
                  {"levels", "array"},
                  {"chains", "array"},
                  {"scene", "object"}});
  ASSERT_EQ(j.at("chains").size(), 1u);
  const nlohmann::json& chain = j.at("chains")[0];
  expectTypes(chain, {{"mesh", "string"},
                      {"levels", "number"},
                      {"chain_seconds", "number"},
                      {"one_level_seconds", "number"},
                      {"chain_per_one_level", "number|null"},
                      {"fast_chain_seconds", "number"},
                      {"fast_chain_per_one_level", "number|null"},
                      {"fast_chain_levels", "number"},
                      {"chain_end", "string|null"},
                      {"normal_map_level", "number"},
                      {"shaded_image_psnr_db", "number|null"},
                      {"normal_mapped_image_psnr_db", "number|null"}});
  expectRatio(chain.at("chain_per_one_level").get<double>(), chain.at("chain_seconds").get<double>(),
              chain.at("one_level_seconds").get<double>());
  const nlohmann::json& levels = j.at("levels");
  ASSERT_EQ(levels.size(), chain.at("levels").get<size_t>());
  expectLevelRowsAsCsv(levels, slurp(csv));
  const size_t triangles0 = levels.at(0).at("triangles").get<size_t>();
  const nlohmann::json& scene = j.at("scene");
  expectTypes(scene, {{"instances", "number"},
                      {"mesh", "string"},
                      {"width", "number"},
                      {"height", "number"},
                      {"device", "string"},
                      {"instances_per_level", "array"},
                      {"lod_ms", "number"},
                      {"lod_triangles", "number"},
                      {"finest_ms", "number"},
                      {"finest_triangles", "number"},
                      {"finest_per_lod", "number"}});
  EXPECT_EQ(scene.at("instances").get<size_t>(), 4u);
  size_t instances = 0;
  for (const nlohmann::json& n : scene.at("instances_per_level")) instances += n.get<size_t>();
  EXPECT_EQ(instances, 4u);
  EXPECT_EQ(scene.at("finest_triangles").get<size_t>(), 4 * triangles0);
  EXPECT_LE(scene.at("lod_triangles").get<size_t>(), scene.at("finest_triangles").get<size_t>());
  if (scene.at("lod_ms").get<double>() > 0)
    expectRatio(scene.at("finest_per_lod").get<double>(), scene.at("finest_ms").get<double>(),
                scene.at("lod_ms").get<double>());
}
