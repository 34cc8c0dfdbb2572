// An X server for the window tests (test_viewer, test_texture): the one in DISPLAY, else a private Xvfb started
// here and killed at the end. The private server runs with -noreset: by default Xvfb regenerates when its last
// client disconnects, and a window opened during the reset (the next scripted run of the same test) fails to
// connect (glfwInit / glfwCreateWindow: ErrorCode::Io).
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

extern char** environ;

namespace mcgim::test {

class XDisplay {
 public:
  // Sets DISPLAY to a private Xvfb of the given screen ("1600x1200x24") unless DISPLAY is already set.
  // Returns false when no display could be had.
  static bool start(const char* screen) {
    const char* display = std::getenv("DISPLAY");
    if (display && *display) return true;
    int fds[2];
    if (pipe(fds) != 0) return false;
    std::string fd = std::to_string(fds[1]);
    const char* argv[] = {"Xvfb", "-displayfd", fd.c_str(), "-screen",  "0",
                          screen, "-nolisten",  "tcp",      "-noreset", nullptr};
    if (posix_spawnp(&pid(), "Xvfb", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
      pid() = 0;
      close(fds[0]);
      close(fds[1]);
      return false;
    }
    close(fds[1]);
    std::string number;
    char c = 0;
    while (read(fds[0], &c, 1) == 1 && c != '\n') number.push_back(c);
    close(fds[0]);
    if (number.empty()) {
      stop();
      return false;
    }
    setenv("DISPLAY", (":" + number).c_str(), 1);
    return true;
  }

  // Kills the private Xvfb, if one was started, and unsets the DISPLAY it set.
  static void stop() {
    if (pid() <= 0) return;
    kill(pid(), SIGTERM);
    waitpid(pid(), nullptr, 0);
    pid() = 0;
    unsetenv("DISPLAY");
  }

  static bool available() {
    const char* display = std::getenv("DISPLAY");
    return display && *display;
  }

 private:
  static pid_t& pid() {
    static pid_t p = 0;
    return p;
  }
};

}  // namespace mcgim::test
