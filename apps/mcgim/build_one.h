// One mesh built as `mcgim build` builds it, shared by `build` and `batch`: the options beyond the mesh and the
// output, the pipeline (load, chain, .mcz bits, normal maps, atomic writes), the provenance every level's header
// records, and build --json's object.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli.h"

namespace mcgim::cli {

// Every option of `mcgim build` but MESH, -o, --json and -q.
struct BuildSettings {
  BuildOptions options;
  size_t samples = 1000000;  // --metric-samples: per surface for the PSNRs (0: none) and the .mcz bits' search
  int normal_map = 0;        // --normal-map K (0: none)
  std::string up;            // --up, recorded in the header for render and view (empty: none)
  MczArgs mcz;
};

// Declares the options of BuildSettings on `cmd`, bound to `s` (--levels defaults to 0: the whole chain).
void addBuildSettings(CLI::App& cmd, BuildSettings& s);

// Provenance, in every level's header: the source's content (sourceHash) and every option the written files
// depend on (describeBuildSettings). Equal values: a build of `s` would write the same files again.
constexpr const char* kSourceHashAttribute = "source_hash";
constexpr const char* kBuildOptionsAttribute = "build_options";
// describeAllOptions and, as they apply, the up axis, the .mcz encoding (`mcz`: the output is a .mcz: its bits,
// or the loss and samples they are chosen by, seams, zstd level) and the normal maps' scale.
std::string describeBuildSettings(const BuildSettings& s, bool mcz);
// BadUsage for settings no mesh can be built with (an --up that is no axis).
Status checkBuildSettings(const BuildSettings& s);

// A build written to its files: what its figures are measured from.
struct BuiltMesh {
  Mesh mesh;
  std::vector<GeometryImage> levels;
  BuildReport report;
  std::vector<std::string> normal_maps;  // the path of level k's map at k; empty without --normal-map
};

// `input` loaded and built with `s` (reporting to `progress`), its provenance recorded (`source_hash`, from
// sourceHash(input)), written to `output` (.mcz with its bits chosen, else .exr) with the normal maps, each
// atomically: on an error nothing is left. `log` (may be null) gets the .mcz bits tried and the size. A build
// that `progress` cancelled writes nothing (ErrorCode::Internal "INPUT: cancelled").
Result<BuiltMesh> buildOne(const BuildSettings& s, const std::string& input, const std::string& output,
                           const std::string& source_hash, Progress& progress, std::FILE* log);

// build --json's object (keys: README, JSON output): input, output, build, levels (each with watertight and
// seconds), watertight (every level), quality (level 0's PSNRs, null without metric samples), normal_maps,
// mcz_bits.
nlohmann::json buildJson(const BuildSettings& s, const std::string& input, const std::string& output,
                         const BuiltMesh& built);

}  // namespace mcgim::cli
