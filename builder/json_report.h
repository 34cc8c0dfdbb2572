// `--json` output: the figures the text output prints, as one JSON object with the keys documented in the
// README ("JSON output"). Distances are in the reference's units, PSNRs in dB (null for an exact match, ∞ dB).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "build.h"
#include "geometry_image.h"
#include "mesh.h"
#include "metrics.h"
#include "reconstruct.h"

namespace mcgim {

nlohmann::json toJson(const LoadReport& report);
nlohmann::json toJson(const MeshStats& stats);
nlohmann::json toJson(const ReconstructionStats& stats);
nlohmann::json toJson(const DistanceReport& report);
// BuildReport's figures: stages and their times, charts, stretch, packing, remedies, zipper, §4.6 energy.
nlohmann::json toJson(const BuildReport& report);
// Every level: index, dimensions, defined samples, triangles, error against the source (null when unmeasured).
nlohmann::json levelsJson(const std::vector<GeometryImage>& levels);

// `x`, or null where it is not finite (JSON has no infinity: an exact match's PSNR, a ratio to nothing).
nlohmann::json finiteOrNull(double x);

// `value` on stdout, one line (text that is not UTF-8, such as a file name, with U+FFFD for each bad byte).
void printJson(const nlohmann::json& value);

}  // namespace mcgim
