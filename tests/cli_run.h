// The mcgim executable (MCGIM_EXE) run from tests as a user runs it: its exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mcgim::testing {

struct CliOutcome {
  int code = -1;    // the exit code; -1 when it did not exit (a signal) or could not start
  std::string out;  // stdout (and stderr, when merged)
  std::string err;  // stderr, unless merged into out
};

// `mcgim ARGS` through the shell; with merge_stderr, stderr is read into `out` as a terminal shows it (2>&1).
inline CliOutcome runCli(const std::string& args, bool merge_stderr) {
  namespace fs = std::filesystem;
  fs::create_directories(MCGIM_TEST_OUTPUT_DIR);
  const std::string err_path = std::string(MCGIM_TEST_OUTPUT_DIR) + "/stderr_" + std::to_string(::getpid());
  const std::string cmd = std::string(MCGIM_EXE) + " " + args + (merge_stderr ? " 2>&1" : " 2>" + err_path);
  CliOutcome r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (!merge_stderr) {
    std::ifstream err(err_path, std::ios::binary);
    std::stringstream s;
    s << err.rdbuf();
    r.err = s.str();
    fs::remove(err_path);
  }
  return r;
}

}  // namespace mcgim::testing
