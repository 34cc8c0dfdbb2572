// Placeholder until the stage lands (replaced in the integration of the chartify issue).
#include "cli.h"

namespace mcgim::cli {

void addChartify(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("chartify", "not yet available");
  cmd->callback([&handler] {
    handler = [] { return fail(makeError(ErrorCode::Internal, "chartify: not yet available in this build")); };
  });
}

}  // namespace mcgim::cli
