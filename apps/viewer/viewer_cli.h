// The options of `mcgim view` on a CLI11 command (shared by apps/mcgim/cmd_view.cpp and the tests, so both
// parse the same flags): FILE, --frames N, --screenshot PNG, --orbit DEG, --select-chart K, --pick X,Y,
// --resize WxH, --size WxH, --mode, --no-vsync, --validation, --device, --psnr-samples, --draw-source, --texture.
#pragma once

#include <CLI/CLI.hpp>

#include "viewer.h"

namespace mcgim {

// `options` must outlive parsing. `with_build_options` also adds --charts and --budget (the mcgim CLI adds
// its shared builder options instead). Malformed WxH / X,Y values fail parsing (CLI::ValidationError).
void addViewerOptions(CLI::App& app, ViewerOptions& options, bool with_build_options);

}  // namespace mcgim
