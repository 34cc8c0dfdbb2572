// The `mcgim` command line behaves like a good Unix tool: --help everywhere, exit codes 0/1/2, one-line
// errors that name the file, no output left behind on failure, inputs never modified.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Outcome {
  int code = -1;
  std::string out;  // stdout + stderr
};

Outcome run(const std::string& args) {
  std::string cmd = std::string(MCGIM_EXE) + " " + args + " 2>&1";
  Outcome r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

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
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"", "build", "info", "compare", "export", "chartify", "pack", "render", "demo"}) {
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

TEST(Cli, CompareMeshWithItselfIsInfinitePsnr) {
  Outcome r = run("compare " + asset("woody.obj") + " " + asset("woody.obj") + " --samples 20000");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("geometry PSNR      inf"), std::string::npos) << r.out;
}

TEST(Cli, BuildWritesWatertightMcgimThatRoundTripsThroughInfoAndExport) {
  std::string exr = output("woody.exr");
  std::string ply = output("woody.ply");
  fs::remove(exr);
  fs::remove(ply);
  Outcome b = run("build " + asset("woody.obj") + " -o " + exr + " --budget 16384 --charts 10 -q --metric-samples 20000");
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

// Issue 12's corpus: every malformed file is refused with exit code 2 and one line naming the file, by the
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
    if (entry.path().extension() != ".exr") {
      std::string out = output("bad_build.exr");
      fs::remove(out);
      Outcome b = run("build '" + path + "' -o " + out + " -q --metric-samples 0");
      EXPECT_EQ(b.code, 2) << path << ": " << b.out;
      EXPECT_FALSE(fs::exists(out)) << path;
    }
  }
  EXPECT_GE(files, 30u);
}
