#include "build_one.h"

#include <filesystem>
#include <sstream>

#include "camera.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "png.h"
#include "texture.h"

namespace mcgim::cli {

namespace {

using NamedPng = std::pair<std::string, std::string>;  // path, PNG bytes

// The .mcz encoding of the flags (chooseMczOptions for level 0 against `mesh`, --metric-samples samples), every
// level of `levels` quantized at its bits in place: what the file holds is measured.
Result<EncodeOptions> quantizeForMcz(const BuildSettings& s, const Mesh& mesh, std::vector<GeometryImage>& levels,
                                     const std::string& output, std::FILE* log) {
  MczArgs args = s.mcz;
  if (s.samples > 0) args.bits_options.samples = s.samples;
  auto options = chooseMczOptions(args, levels.front(), &mesh, output, log);
  if (!options) return options.error();
  for (GeometryImage& level : levels) level = quantizePositions(level, quantizationFor(level, options->bits));
  return *options;
}

// Each level's normal map of `mesh` at about `scale` times level 0's resolution (bakeNormalMaps), PNG-encoded,
// with its path beside `output`.
Result<std::vector<NamedPng>> encodeNormalMaps(const std::vector<GeometryImage>& levels, const Mesh& mesh, int scale,
                                               const std::string& output) {
  auto baked = bakeNormalMaps(levels, mesh, scale);
  if (!baked) return baked.error();
  std::vector<NamedPng> maps;
  for (size_t k = 0; k < baked->size(); ++k) {
    maps.push_back({normalMapPath(output, k), encodePng((*baked)[k])});
    if (maps.back().second.empty()) return makeError(ErrorCode::Io, maps.back().first + ": cannot encode PNG");
  }
  return maps;
}

// The normal maps, then the MCGIM at `output` (.mcz with `mcz`, else .exr), each atomically; when a write fails
// every map is removed.
Status writeBuildOutputs(const std::vector<NamedPng>& maps, const std::vector<GeometryImage>& levels,
                         const std::string& output, const std::optional<EncodeOptions>& mcz, std::FILE* log) {
  auto removeMaps = [&] {
    std::error_code ec;
    for (const auto& written : maps) std::filesystem::remove(written.first, ec);
  };
  for (const auto& [path, bytes] : maps)
    if (auto s = writeFileAtomically(path, bytes); !s) {
      removeMaps();
      return s;
    }
  if (auto s = mcz ? writeMczReporting(levels, output, *mcz, log) : writeMcgimLevels(levels, output); !s) {
    removeMaps();
    return s;
  }
  return okStatus();
}

// The up axis, the provenance and the options on every level's header.
void recordProvenance(const BuildSettings& s, const std::string& output, const std::string& source_hash,
                      std::vector<GeometryImage>& levels) {
  const std::optional<UpAxis> up = s.up.empty() ? std::nullopt : parseUpAxis(s.up);
  const std::string options = describeBuildSettings(s, isMczPath(output));
  for (GeometryImage& level : levels) {
    if (up) level.attributes[kUpAttribute] = upAxisName(*up);
    level.attributes[kSourceHashAttribute] = source_hash;
    level.attributes[kBuildOptionsAttribute] = options;
  }
}

}  // namespace

void addBuildSettings(CLI::App& cmd, BuildSettings& s) {
  addBuildOptions(cmd, s.options);
  s.options.levels = 0;
  cmd.add_option("--levels", s.options.levels,
                 "levels of detail, each with at most a quarter of the samples of the one above (0: until the "
                 "coarsest has about 1,000 defined samples; 1: one image)")
      ->capture_default_str()
      ->check(CLI::Range(0, int(kMaxLevels)));
  cmd.add_option("--level-tries", s.options.coarse_budget_tries,
                 "budgets tried for each level from 2 on, the one of the lowest error kept (1: faster builds)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd.add_option("--normal-map", s.normal_map,
                 "also bake each level's normal map of the source's normals at about K times level 0's resolution, "
                 "written beside the output as STEM.normals<level>.png (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd.add_option("--up", s.up, "record the mesh's up axis (+x -x +y -y +z -z) for render and view");
  addMczOptions(cmd, s.mcz);
  cmd.add_option("--metric-samples", s.samples, "samples per surface for the PSNR figures (0: skip them)")
      ->capture_default_str();
}

std::string describeBuildSettings(const BuildSettings& s, bool mcz) {
  std::ostringstream out;
  out << describeAllOptions(s.options);
  if (!s.up.empty()) {
    const std::optional<UpAxis> up = parseUpAxis(s.up);
    out << " up=" << (up ? std::string(upAxisName(*up)) : s.up);
  }
  if (mcz) {
    if (s.mcz.bits)
      out << " mcz_bits=" << *s.mcz.bits;
    else
      out << " mcz_max_loss=" << s.mcz.bits_options.max_loss_db
          << " mcz_samples=" << (s.samples > 0 ? s.samples : s.mcz.bits_options.samples);
    const EncodeOptions& e = s.mcz.encode;
    out << " mcz_predictor=" << int(e.predictor) << " mcz_seams=" << int(e.seam_prediction)
        << " mcz_zstd=" << e.zstd_level;
  }
  if (s.normal_map > 0) out << " normal_map=" << s.normal_map;
  return out.str();
}

Status checkBuildSettings(const BuildSettings& s) {
  if (s.up.empty()) return okStatus();
  auto up = parseUpOption(s.up);
  if (!up) return up.error();
  return okStatus();
}

Result<BuiltMesh> buildOne(const BuildSettings& s, const std::string& input, const std::string& output,
                           const std::string& source_hash, Progress& progress, std::FILE* log) {
  if (auto checked = checkBuildSettings(s); !checked) return checked.error();
  const Error cancelled = makeError(ErrorCode::Internal, input + ": cancelled");
  BuiltMesh b;
  progress.stage("load");
  auto mesh = loadMesh(input);
  if (!mesh) return mesh.error();
  b.mesh = std::move(*mesh);
  auto levels = buildLevels(b.mesh, s.options, progress, &b.report);
  if (!levels) return levels.error();
  if (progress.cancelled()) return cancelled;
  b.levels = std::move(*levels);
  recordProvenance(s, output, source_hash, b.levels);
  std::optional<EncodeOptions> mcz;
  if (isMczPath(output)) {
    progress.stage("choose bits");
    auto options = quantizeForMcz(s, b.mesh, b.levels, output, log);
    if (!options) return options.error();
    mcz = *options;
  }
  std::vector<NamedPng> maps;
  if (s.normal_map > 0) {
    progress.stage("normal maps");
    auto encoded = encodeNormalMaps(b.levels, b.mesh, s.normal_map, output);
    if (!encoded) return encoded.error();
    maps = std::move(*encoded);
  }
  if (progress.cancelled()) return cancelled;
  progress.stage("write");
  if (auto written = writeBuildOutputs(maps, b.levels, output, mcz, log); !written) return written.error();
  for (const NamedPng& map : maps) b.normal_maps.push_back(map.first);
  return b;
}

nlohmann::json buildJson(const BuildSettings& s, const std::string& input, const std::string& output,
                         const BuiltMesh& built) {
  const std::vector<GeometryImage>& levels = built.levels;
  nlohmann::json out = {{"input", input}, {"output", output}, {"build", toJson(built.report)}};
  const MeshStats stats = measureMesh(built.mesh);
  nlohmann::json per_level = levelsJson(levels);
  bool watertight = true;
  for (size_t k = 0; k < levels.size(); ++k) {
    const Watertightness w = measureWatertightness(levels[k], stats);
    per_level[k]["watertight"] = w.watertight;
    if (k < built.report.levels.size()) per_level[k]["seconds"] = built.report.levels[k].seconds;
    watertight = watertight && w.watertight;
  }
  out["levels"] = per_level;
  out["watertight"] = watertight;
  out["quality"] = nullptr;
  if (s.samples > 0) out["quality"] = toJson(compareWithMcgim(built.mesh, levels.front(), s.samples));
  nlohmann::json normal_maps = nlohmann::json::array();
  for (size_t k = 0; k < built.normal_maps.size(); ++k)
    normal_maps.push_back(
        {{"level", k}, {"path", built.normal_maps[k]}, {"scale", normalMapScale(levels, k, s.normal_map)}});
  out["normal_maps"] = normal_maps;
  out["mcz_bits"] = levels.front().quantization ? nlohmann::json(levels.front().quantization->bits) : nlohmann::json();
  return out;
}

}  // namespace mcgim::cli
