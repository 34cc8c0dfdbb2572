// `mcgim batch`, run as a user would: one JSON line per mesh in the set's order, outputs mirroring the inputs,
// resumable by the provenance in each output's header, failures reported and not fatal, shards that partition
// the set, files that do not depend on --jobs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "common.h"
#include "mcgim_file.h"

namespace fs = std::filesystem;

namespace {

// Small and fast: about a second a mesh.
const std::string kFast = " --budget 2048 --levels 1 --metric-samples 0";

struct Outcome : mcgim::testing::CliOutcome {
  std::vector<nlohmann::json> lines;  // stdout, a JSON value a line
};

// `mcgim ARGS`, stdout and stderr apart.
Outcome runMcgim(const std::string& args) {
  Outcome r{mcgim::testing::runCli(args, false), {}};
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) r.lines.push_back(nlohmann::json::parse(line, nullptr, false));
  return r;
}

std::string asset(const std::string& name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }

// An empty folder of the test outputs.
std::string freshFolder(const std::string& name) {
  const std::string dir = std::string(MCGIM_TEST_OUTPUT_DIR) + "/batch_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Copies assets into `dir`: each {asset, path below dir}.
void copyAssets(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& [name, below] : files) {
    fs::create_directories(fs::path(dir / fs::path(below)).parent_path());
    fs::copy_file(asset(name), fs::path(dir) / below, fs::copy_options::overwrite_existing);
  }
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The statuses of the lines, in order.
std::vector<std::string> statuses(const Outcome& r) {
  std::vector<std::string> out;
  for (const auto& line : r.lines) out.push_back(line.value("status", "?"));
  return out;
}

// Every line has the documented keys, an index in order (within the run), and names its input and output.
void expectWellFormed(const Outcome& r) {
  size_t last = 0;
  for (size_t k = 0; k < r.lines.size(); ++k) {
    const nlohmann::json& line = r.lines[k];
    ASSERT_TRUE(line.is_object()) << r.out;
    for (const char* key :
         {"index", "input", "output", "status", "reason", "error", "seconds", "source_hash", "watertight", "report"})
      EXPECT_TRUE(line.contains(key)) << key << ": " << line.dump();
    if (k > 0) {
      EXPECT_GT(line.at("index").get<size_t>(), last) << r.out;
    }
    last = line.at("index").get<size_t>();
  }
}

}  // namespace

// A folder of three meshes (one in each of two sub-folders, a non-mesh file beside them) gives three lines in
// path order and three readable outputs mirroring the folders, each recording its source's hash; a second run
// skips all three; other options would rebuild all; an edited source and a damaged output rebuild those alone.
TEST(Batch, BuildsAFolderOnceThenOnlyWhatChanged) {
  const std::string dir = freshFolder("folder"), out = freshFolder("folder_out");
  copyAssets(dir, {{"woody.obj", "a/woody.obj"}, {"teapot.obj", "b/teapot.obj"}, {"spot.obj", "spot.obj"}});
  std::ofstream(dir + "/notes.txt") << "not a mesh\n";
  const std::string args = "batch " + dir + " --out-dir " + out + kFast;
  Outcome first = runMcgim(args);
  ASSERT_EQ(first.code, 0) << first.out << first.err;
  expectWellFormed(first);
  ASSERT_EQ(first.lines.size(), 3u) << first.out;
  EXPECT_EQ(statuses(first), (std::vector<std::string>{"built", "built", "built"}));
  const std::vector<std::string> inputs = {"a/woody.obj", "b/teapot.obj", "spot.obj"};
  const std::vector<std::string> outputs = {out + "/a/woody.exr", out + "/b/teapot.exr", out + "/spot.exr"};
  for (size_t k = 0; k < 3; ++k) {
    const nlohmann::json& line = first.lines[k];
    EXPECT_EQ(line["index"], k);
    EXPECT_EQ(line["input"], dir + "/" + inputs[k]);
    EXPECT_EQ(line["output"], outputs[k]);
    EXPECT_TRUE(line["error"].is_null());
    EXPECT_TRUE(line["report"].is_object());
    EXPECT_EQ(line["report"]["watertight"], line["watertight"]);
    EXPECT_TRUE(mcgim::readMcgimLevels(outputs[k]).ok()) << outputs[k];
    const std::string hash = "fnv1a64:" + mcgim::hex64(mcgim::fnv1a64(slurp(dir + "/" + inputs[k])));
    EXPECT_EQ(line["source_hash"], hash);
    auto attributes = mcgim::readMcgimAttributes(outputs[k]);
    ASSERT_TRUE(attributes.ok()) << attributes.error().message;
    EXPECT_EQ(attributes->at("source_hash"), hash);
    EXPECT_NE(attributes->at("build_options").find("budget=2048"), std::string::npos);
  }
  EXPECT_NE(first.err.find("3 built"), std::string::npos) << first.err;
  const std::string teapot_bytes = slurp(outputs[1]);

  Outcome again = runMcgim(args);
  ASSERT_EQ(again.code, 0) << again.out << again.err;
  expectWellFormed(again);
  EXPECT_EQ(statuses(again), (std::vector<std::string>{"skipped", "skipped", "skipped"}));
  EXPECT_NE(again.err.find("3 skipped"), std::string::npos) << again.err;

  Outcome other = runMcgim(args + " --seed 2 --dry-run");
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_EQ(statuses(other), (std::vector<std::string>{"would_build", "would_build", "would_build"}));
  for (const auto& line : other.lines) EXPECT_EQ(line["reason"], "options changed");
  Outcome forced = runMcgim(args + " --dry-run --force");
  for (const auto& line : forced.lines) EXPECT_EQ(line["reason"], "forced");
  EXPECT_EQ(slurp(outputs[1]), teapot_bytes);  // dry runs write nothing

  std::ofstream(dir + "/a/woody.obj", std::ios::app) << "# edited\n";
  fs::resize_file(outputs[1], fs::file_size(outputs[1]) / 2);
  Outcome changed = runMcgim(args);
  ASSERT_EQ(changed.code, 0) << changed.out << changed.err;
  EXPECT_EQ(statuses(changed), (std::vector<std::string>{"built", "built", "skipped"}));
  ASSERT_EQ(changed.lines.size(), 3u);
  EXPECT_EQ(changed.lines[0]["reason"], "source changed");
  const std::string damaged = changed.lines[1]["reason"].get<std::string>();
  EXPECT_TRUE(damaged.starts_with("corrupt output") || damaged.starts_with("unreadable output")) << damaged;
  EXPECT_TRUE(mcgim::readMcgimLevels(outputs[1]).ok());
}

// A mesh that does not load is a "failed" line naming it; the others are still built, and the exit code is 1.
TEST(Batch, ABadMeshFailsAloneAndTheRunExitsWith1) {
  const std::string dir = freshFolder("bad"), out = freshFolder("bad_out");
  copyAssets(dir, {{"spot.obj", "spot.obj"}});
  std::ofstream(dir + "/garbage.obj") << "v 0 0 0\nf 1 2 9\nthis is no mesh\n";
  Outcome r = runMcgim("batch " + dir + " --out-dir " + out + kFast + " -q");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  expectWellFormed(r);
  EXPECT_EQ(statuses(r), (std::vector<std::string>{"failed", "built"}));
  ASSERT_EQ(r.lines.size(), 2u);
  EXPECT_NE(r.lines[0]["error"].get<std::string>().find("garbage.obj"), std::string::npos) << r.out;
  EXPECT_TRUE(r.lines[0]["report"].is_null());
  EXPECT_FALSE(fs::exists(out + "/garbage.exr"));
  EXPECT_TRUE(fs::exists(out + "/spot.exr"));
  EXPECT_NE(r.err.find("1 failed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("[1/2]"), std::string::npos) << "-q: no per-mesh lines: " << r.err;
}

// --shard I/N takes the meshes whose index modulo N is I: shards 0/2 and 1/2 partition the set. Two jobs write
// the same bytes as one, and the lines stay in the set's order.
TEST(Batch, ShardsPartitionTheSetAndJobsDoNotChangeTheFiles) {
  const std::string dir = freshFolder("shards");
  copyAssets(dir, {{"woody.obj", "woody.obj"}, {"spot.obj", "spot.obj"}, {"teapot.obj", "x/teapot.obj"}});
  std::set<size_t> seen;
  for (const char* shard : {"0/2", "1/2"}) {
    Outcome r = runMcgim("batch " + dir + " --out-dir " + dir + "_unused --dry-run --shard " + shard + kFast);
    ASSERT_EQ(r.code, 0) << r.err;
    expectWellFormed(r);
    for (const auto& line : r.lines) {
      const size_t index = line["index"].get<size_t>();
      EXPECT_EQ(index % 2, size_t(shard[0] - '0')) << shard;
      EXPECT_TRUE(seen.insert(index).second) << index;
    }
  }
  EXPECT_EQ(seen, (std::set<size_t>{0, 1, 2}));
  EXPECT_FALSE(fs::exists(dir + "_unused"));  // a dry run creates nothing

  const std::string one = freshFolder("shards_jobs1"), two = freshFolder("shards_jobs2");
  Outcome a = runMcgim("batch " + dir + " --out-dir " + one + " --jobs 1 --shard 0/2" + kFast);
  Outcome b = runMcgim("batch " + dir + " --out-dir " + two + " --jobs 2 --shard 0/2" + kFast);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  expectWellFormed(b);
  EXPECT_EQ(statuses(b), (std::vector<std::string>{"built", "built"}));
  for (const char* name : {"/spot.exr", "/x/teapot.exr"}) {
    ASSERT_TRUE(fs::exists(one + name)) << name;
    EXPECT_EQ(slurp(one + name), slurp(two + name)) << name;
  }
  EXPECT_FALSE(fs::exists(one + "/woody.exr"));  // index 1: shard 1
}

// A list file: paths relative to its folder, blank lines and comments skipped, outputs mirroring the paths below
// the deepest folder of the listed files; a listed file that is missing fails alone.
TEST(Batch, AListFileResolvesPathsAgainstItsFolder) {
  const std::string dir = freshFolder("list");
  copyAssets(dir, {{"spot.obj", "meshes/spot.obj"}, {"teapot.obj", "meshes/sub/teapot.obj"}});
  fs::create_directories(dir + "/lists");
  std::ofstream(dir + "/lists/set.txt") << "# the set\n\n  ../meshes/sub/teapot.obj  \r\n"
                                        << dir << "/meshes/spot.obj\n../meshes/missing.obj\n";
  Outcome r = runMcgim("batch " + dir + "/lists/set.txt --out-dir " + dir + "/out --dry-run" + kFast);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  expectWellFormed(r);
  ASSERT_EQ(r.lines.size(), 3u) << r.out;
  EXPECT_EQ(statuses(r), (std::vector<std::string>{"would_build", "would_build", "failed"}));
  EXPECT_EQ(r.lines[0]["output"], dir + "/out/sub/teapot.exr");
  EXPECT_EQ(r.lines[1]["output"], dir + "/out/spot.exr");
  EXPECT_EQ(r.lines[1]["input"], dir + "/meshes/spot.obj");
  EXPECT_TRUE(r.lines[0]["source_hash"].is_string());
  EXPECT_NE(r.lines[2]["error"].get<std::string>().find("missing.obj"), std::string::npos) << r.out;
}

// Every MCGIM build writes records its source and options, so batch skips what build wrote with the same options;
// a .mcz output resumes the same way.
TEST(Batch, SkipsWhatBuildWroteWithTheSameOptionsAndResumesMczOutputs) {
  const std::string dir = freshFolder("provenance"), out = freshFolder("provenance_out");
  copyAssets(dir, {{"spot.obj", "spot.obj"}});
  Outcome built = runMcgim("build " + dir + "/spot.obj -o " + out + "/spot.exr -q" + kFast);
  ASSERT_EQ(built.code, 0) << built.err;
  Outcome r = runMcgim("batch " + dir + " --out-dir " + out + kFast);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(statuses(r), (std::vector<std::string>{"skipped"}));
  const std::string mcz = " --format mcz --bits 12";
  Outcome first = runMcgim("batch " + dir + " --out-dir " + out + kFast + mcz);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_EQ(statuses(first), (std::vector<std::string>{"built"}));
  EXPECT_EQ(first.lines[0]["report"]["mcz_bits"], 12);
  EXPECT_TRUE(mcgim::readMcgimLevels(out + "/spot.mcz").ok());
  Outcome again = runMcgim("batch " + dir + " --out-dir " + out + kFast + mcz);
  EXPECT_EQ(statuses(again), (std::vector<std::string>{"skipped"}));
  Outcome more_bits = runMcgim("batch " + dir + " --out-dir " + out + kFast + " --format mcz --bits 14 --dry-run");
  ASSERT_EQ(more_bits.lines.size(), 1u);
  EXPECT_EQ(more_bits.lines[0]["reason"], "options changed");
}

// Bad usage and sets that cannot be read are one line on stderr, exit code 2, and nothing on stdout.
TEST(Batch, BadUsageIsOneLineAndExitCode2) {
  const std::string dir = freshFolder("usage");
  copyAssets(dir, {{"spot.obj", "spot.obj"}});
  fs::create_directories(dir + "/empty");
  std::ofstream(dir + "/comments.txt") << "# nothing\n\n";
  const std::string out = " --out-dir " + dir + "/out";
  for (const std::string& args :
       {"batch " + dir + out + " --shard 2/2", "batch " + dir + out + " --shard 1/0",
        "batch " + dir + out + " --shard 1", "batch " + dir + out + " --shard a/b", "batch " + dir + out + " --jobs 0",
        "batch " + dir + out + " --format png", "batch " + dir + out + " --up sideways", "batch " + dir,
        "batch " + dir + "/no-such-folder" + out, "batch " + dir + "/empty" + out,
        "batch " + dir + "/comments.txt" + out}) {
    Outcome r = runMcgim(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}
