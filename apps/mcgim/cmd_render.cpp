// Placeholder until the stage lands (replaced in the integration of the render issue).
#include "cli.h"

namespace mcgim::cli {

void addRender(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("render", "not yet available");
  cmd->callback([&handler] {
    handler = [] { return fail(makeError(ErrorCode::Internal, "render: not yet available in this build")); };
  });
}

}  // namespace mcgim::cli
namespace mcgim::cli {
int renderToPng(const GeometryImage&, const std::string&, const std::string&) { return 0; }
}
