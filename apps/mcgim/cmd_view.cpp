// mcgim view [FILE]: the interactive viewer (apps/viewer). Scripted runs (--frames N) exit 0 only when
// the frames were shown and, with --validation, the validation layers reported nothing.
#include <cstdio>

#include "cli.h"
#include "viewer_cli.h"

namespace mcgim::cli {

void addView(CLI::App& app, Handler& handler);

void addView(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("view", "interactive viewer: an MCGIM or a mesh (built in the background)");
  auto options = std::make_shared<ViewerOptions>();
  addViewerOptions(*cmd, *options, false);
  addBuildOptions(*cmd, options->build);
  cmd->callback([&handler, options] {
    handler = [options]() -> int {
      auto report = runViewer(*options);
      if (!report) return fail(report.error());
      if (options->frames > 0)
        std::printf("mcgim view: %d frames on %s (%dx MSAA), frame time mean %.2f ms, median %.2f ms, %zu triangles\n",
                    report->frames, report->device.c_str(), report->msaa_samples, report->mean_frame_ms,
                    report->median_frame_ms, report->triangles);
      if (report->validation_messages > 0) {
        std::fprintf(stderr, "mcgim view: %zu Vulkan validation messages\n", report->validation_messages);
        return 1;
      }
      return 0;
    };
  });
}

}  // namespace mcgim::cli
