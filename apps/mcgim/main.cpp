// mcgim: build, inspect, compare, export and render multi-chart geometry images.
#include <cstdio>
#include <exception>

#include "cli.h"

int main(int argc, char** argv) {
  using namespace mcgim::cli;
  CLI::App app{"mcgim: multi-chart geometry images (Sander, Wood, Gortler, Snyder, Hoppe 2003)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mcgim 0.1");
  // Usage errors are one line, like every other error.
  app.failure_message(
      [](const CLI::App*, const CLI::Error& e) { return "mcgim: " + std::string(e.what()) + " (--help for usage)\n"; });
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
