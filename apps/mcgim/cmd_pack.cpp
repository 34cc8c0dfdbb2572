// Placeholder until the stage lands (replaced in the integration of the pack issue).
#include "cli.h"

namespace mcgim::cli {

void addPack(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("pack", "not yet available");
  cmd->callback([&handler] {
    handler = [] { return fail(makeError(ErrorCode::Internal, "pack: not yet available in this build")); };
  });
}

}  // namespace mcgim::cli
