// Shared plumbing of the `mcgim` subcommands: progress display, error reporting, input and output checks.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>

#include "build.h"
#include "camera.h"
#include "geometry_image.h"
#include "mcz.h"
#include "mcz_bits.h"
#include "mesh.h"
#include "metrics.h"

namespace mcgim::cli {

// Prints stage names and a progress bar on stderr (a bar only when stderr is a terminal); an empty stage name
// ends the current one.
class ConsoleProgress : public Progress {
 public:
  explicit ConsoleProgress(bool quiet = false);
  ~ConsoleProgress() override;
  void stage(std::string_view name) override;
  void update(double fraction) override;

 private:
  void finishLine();
  bool quiet_, tty_;
  std::string stage_;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point stage_start_;
};

// Prints "mcgim: MESSAGE" on stderr and returns the exit code of the error (2 bad input/usage, 1 failure).
int fail(const Error& error);

// Refuses an output that equals an input, or whose folder does not exist (ErrorCode::BadUsage).
Status checkOutputPath(const std::string& output, const std::vector<std::string>& inputs);

// A surface to measure or draw: a mesh file, or an MCGIM (its reconstruction, with its §3 normals).
struct Surface {
  Mesh mesh;
  std::vector<Vec3> normals;
  std::optional<GeometryImage> image;  // when the file was an MCGIM
};
Result<Surface> loadSurface(const std::string& path);
// The reconstruction of an MCGIM as a Surface: one vertex per defined sample, its §3 normal.
Surface mcgimSurface(const GeometryImage& image);
// PSNR figures of an MCGIM against the mesh it approximates (reference normals: angleWeightedNormals).
DistanceReport compareWithMcgim(const Mesh& reference, const GeometryImage& image, size_t samples);

// A mesh file or an MCGIM, as a GeometryImage (a mesh is built first with `options`).
Result<GeometryImage> loadOrBuild(const std::string& path, const BuildOptions& options, Progress& progress,
                                  BuildReport* report = nullptr);

// Every level of an MCGIM file, or of a mesh's chain (buildLevels with `options`).
Result<std::vector<GeometryImage>> loadOrBuildLevels(const std::string& path, const BuildOptions& options,
                                                     Progress& progress);

// Options of `mcgim build` shared by the subcommands that may build (build, render, demo, view).
void addBuildOptions(CLI::App& app, BuildOptions& options);

void printLoadReport(const LoadReport& report);
void printMeshStats(const MeshStats& stats);
void printBuildReport(const BuildReport& report);
// The levels of a chain: dimensions, defined samples, triangles, GeometryImage::error; with a report, each
// level's time and why the chain ends.
void printLevels(const std::vector<GeometryImage>& levels, const BuildReport* report);
// "seeds tried        1: 48255 (74.38%), 2: ...; kept seed 6" for BuildOptions::seed_tries (nothing for one try).
void printSeedTries(const std::vector<SeedTry>& tries, uint64_t seed);
void printDistanceReport(const DistanceReport& report);
// Watertightness and (with samples > 0) PSNR of an MCGIM against the mesh it was built from; false when not
// watertight.
bool printQuality(const Mesh& mesh, const GeometryImage& image, size_t samples);
// Renders `image` offscreen in `mode` from `camera` (engine defaults otherwise) and writes the PNG; returns an
// exit code.
int renderToPng(const GeometryImage& image, const std::string& output, const std::string& mode,
                const CameraOptions& camera);
// "YAW,PITCH" in degrees (--view); BadUsage otherwise.
Result<std::pair<double, double>> parseView(const std::string& s);

// Options of a .mcz output (encode, build -o OUT.mcz).
struct MczArgs {
  std::optional<int> bits;
  BitsOptions bits_options;
  EncodeOptions encode;
};
void addMczOptions(CLI::App& app, MczArgs& args);
// The encoding options: --bits, else an already quantized image's own bits, else the fewest bits within
// --max-loss measured against `reference` (printing the tries to `log`, unless null); BadUsage "NAME: ..." when that is
// needed and there is no reference, BadInput when the bits would change the reconstruction's topology.
Result<EncodeOptions> chooseMczOptions(const MczArgs& args, const GeometryImage& image, const Mesh* reference,
                                       const std::string& name, std::FILE* log = stdout);
// Every level quantized at options.bits (each on its own grid, quantizationFor, unless already on a grid of
// those bits) and encoded to `output` (atomically); prints the size to `log` (unless null).
Status writeMczReporting(const std::vector<GeometryImage>& levels, const std::string& output,
                         const EncodeOptions& options, std::FILE* log = stdout);

// Subcommands: each registers its options and sets `handler` to run when selected.
using Handler = std::function<int()>;
void addInfo(CLI::App& app, Handler& handler);
void addCompare(CLI::App& app, Handler& handler);
void addExport(CLI::App& app, Handler& handler);
void addBuild(CLI::App& app, Handler& handler);
void addBatch(CLI::App& app, Handler& handler);
void addChartify(CLI::App& app, Handler& handler);
void addPack(CLI::App& app, Handler& handler);
void addRender(CLI::App& app, Handler& handler);
void addDemo(CLI::App& app, Handler& handler);
void addTable1(CLI::App& app, Handler& handler);
void addBench(CLI::App& app, Handler& handler);
void addCompressBench(CLI::App& bench, Handler& handler);
void addLodBench(CLI::App& bench, Handler& handler);
void addSceneBench(CLI::App& bench, Handler& handler);
void addChartsBench(CLI::App& bench, Handler& handler);
void addView(CLI::App& app, Handler& handler);
void addTexture(CLI::App& app, Handler& handler);
void addEncode(CLI::App& app, Handler& handler);
void addDecode(CLI::App& app, Handler& handler);

}  // namespace mcgim::cli
