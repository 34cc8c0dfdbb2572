// mcgim: build, inspect, compare, export and render multi-chart geometry images.
#include <cstdio>
#include <exception>
#include <optional>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "cli.h"
#include "parallel.h"

int main(int argc, char** argv) {
  using namespace mcgim::cli;
#ifdef __GLIBC__
  // §4.6 frees and allocates buffers of hundreds of MB each iteration (residuals, projections, gradients).
  // glibc would map each anew and give it back, and the kernel zeroes every page of every mapping again; kept
  // in the heap they are reused. The price: freed blocks stay mapped, so the peak can exceed the most memory
  // live at once (fragmentation).
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT32_MAX);
#endif
  CLI::App app{"mcgim: multi-chart geometry images (Sander, Wood, Gortler, Snyder, Hoppe 2003)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mcgim 0.1");
  // Usage errors are one line, like every other error.
  app.failure_message(
      [](const CLI::App*, const CLI::Error& e) { return "mcgim: " + std::string(e.what()) + " (--help for usage)\n"; });
  // --threads before or after the subcommand (fallthrough: subcommands made below pass it up to the app).
  int threads = 0;
  app.add_option("--threads", threads, "threads of every parallel stage (default: every core); no output depends on it")
      ->check(CLI::PositiveNumber);
  app.fallthrough();
  Handler handler;
  addBuild(app, handler);
  addBatch(app, handler);
  addInfo(app, handler);
  addCompare(app, handler);
  addExport(app, handler);
  addChartify(app, handler);
  addPack(app, handler);
  addRender(app, handler);
  addDemo(app, handler);
  addTable1(app, handler);
  addBench(app, handler);
  addView(app, handler);
  addTexture(app, handler);
  addEncode(app, handler);
  addDecode(app, handler);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::optional<mcgim::ThreadLimit> thread_limit;
  if (threads > 0) thread_limit.emplace(threads);
  try {
    return handler ? handler() : 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "mcgim: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcgim: internal error: %s\n", e.what());
    return 1;
  }
}
