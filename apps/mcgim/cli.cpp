#include "cli.h"

#include <unistd.h>

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "mcgim_file.h"
#include "reconstruct.h"

namespace mcgim::cli {
namespace fs = std::filesystem;

ConsoleProgress::ConsoleProgress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
ConsoleProgress::~ConsoleProgress() { finishLine(); }

void ConsoleProgress::finishLine() {
  if (quiet_ || stage_.empty()) return;
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start_).count();
  if (tty_)
    std::fprintf(stderr, "\r%-12s [##############################] done %.2f s\n", stage_.c_str(), s);
  else
    std::fprintf(stderr, "%-12s done %.2f s\n", stage_.c_str(), s);
  stage_.clear();
}

void ConsoleProgress::stage(std::string_view name) {
  if (name == stage_) return;  // the pipeline and the stage itself may both announce it
  finishLine();
  if (name.empty()) return;
  stage_ = std::string(name);
  last_percent_ = -1;
  stage_start_ = std::chrono::steady_clock::now();
  if (!quiet_ && !tty_) std::fprintf(stderr, "%-12s ...\n", stage_.c_str());
}

void ConsoleProgress::update(double fraction) {
  if (quiet_ || !tty_ || stage_.empty()) return;
  int percent = int(std::clamp(fraction, 0.0, 1.0) * 100);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  int bars = percent * 30 / 100;
  std::fprintf(stderr, "\r%-12s [%.*s%*s] %3d%%", stage_.c_str(), bars, "##############################", 30 - bars, "",
               percent);
  std::fflush(stderr);
}

int fail(const Error& error) {
  std::fprintf(stderr, "mcgim: %s\n", oneLine(error.message).c_str());
  return exitCode(error.code);
}

Status checkOutputPath(const std::string& output, const std::vector<std::string>& inputs) {
  std::error_code ec;
  fs::path out(output);
  fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    return makeError(ErrorCode::BadUsage, output + ": the output folder " + dir.string() + " does not exist");
  for (const auto& in : inputs) {
    if (fs::exists(out, ec) && fs::equivalent(out, fs::path(in), ec))
      return makeError(ErrorCode::BadUsage, output + ": the output would overwrite the input");
  }
  return okStatus();
}

Surface mcgimSurface(const GeometryImage& image) {
  Surface s;
  std::vector<uint32_t> vertex_sample;
  s.mesh = reconstructionMesh(image, /*weld=*/false, &vertex_sample);
  s.normals = vertexSampleNormals(image, vertex_sample);
  return s;
}

DistanceReport compareWithMcgim(const Mesh& reference, const GeometryImage& image, size_t samples) {
  Surface approx = mcgimSurface(image);
  CompareOptions options;
  options.samples = samples;
  return compareSurfaces(reference, {}, approx.mesh, approx.normals, options);
}

Result<Surface> loadSurface(const std::string& path) {
  if (isMcgimPath(path)) {
    auto image = readMcgim(path);
    if (!image) return image.error();
    Surface s = mcgimSurface(*image);
    s.mesh.source = path;
    s.image = std::move(*image);
    return s;
  }
  auto mesh = loadMesh(path);
  if (!mesh) return mesh.error();
  Surface s;
  s.mesh = std::move(*mesh);
  s.normals = angleWeightedNormals(s.mesh);
  return s;
}

Result<GeometryImage> loadOrBuild(const std::string& path, const BuildOptions& options, Progress& progress,
                                  BuildReport* report) {
  if (isMcgimPath(path)) return readMcgim(path);
  progress.stage("load");
  auto mesh = loadMesh(path);
  if (!mesh) return mesh.error();
  return build(*mesh, options, progress, report);
}

Result<std::vector<GeometryImage>> loadOrBuildLevels(const std::string& path, const BuildOptions& options,
                                                     Progress& progress) {
  if (isMcgimPath(path)) return readMcgimLevels(path);
  progress.stage("load");
  auto mesh = loadMesh(path);
  if (!mesh) return mesh.error();
  return buildLevels(*mesh, options, progress);
}

void addBuildOptions(CLI::App& app, BuildOptions& o) {
  app.add_option("--budget", o.pack.budget, "upper bound on the number of samples (width*height)")
      ->capture_default_str()
      ->check(CLI::Range(size_t(16), size_t(1) << 30));
  app.add_option_function<std::string>(
         "--charts",
         [&o](const std::string& value) {
           o.auto_charts = value == "auto";
           if (!o.auto_charts) o.chartify.charts = std::stoi(value);
         },
         "requested number of charts (more are made where needed), or auto: the count of 5, 10, 25, 50, 100 of the "
         "best geometry PSNR at the budget, by a hill climb from 25 (the counts tried are listed)")
      ->default_str(std::to_string(o.chartify.charts))
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            if (value == "auto") return "";
            char* end = nullptr;
            const long n = std::strtol(value.c_str(), &end, 10);
            return end != value.c_str() && *end == '\0' && n >= 1 && n <= 100000 ? "" : "--charts: 1 to 100000 or auto";
          },
          "COUNT|auto"));
  app.add_option("--close-holes", o.close_holes.min_samples,
                 "close mesh holes whose boundary is expected to get fewer samples than this at the budget (too "
                 "small to stay open; rims of open parts and slits stay open); 0 keeps every hole")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--seed", o.chartify.seed, "random seed of the chartification")->capture_default_str();
  app.add_option("--seeds", o.seed_tries,
                 "chartification seeds tried, from --seed on; the one whose packing holds the most samples is built")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--lambda", o.chartify.lambda, "normal/distance weight of chart growth (§4.1)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("!--no-smooth-boundaries", o.chartify.smooth_boundaries,
               "keep the chart boundaries as §4.1 grows them (no smoothing of one-face teeth)");
  app.add_flag("!--no-grow-charts", o.pack.grow_charts,
               "keep every chart at the packing's common scale (no growth into the free space around it)");
  app.add_option("--grow-stretch-loss", o.pack.grow_stretch_loss,
                 "stretch efficiency chart growth may give up, as a fraction (0.001 = 0.1 point)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("!--no-optimize", o.optimize_enabled, "skip the geometry image optimization (§4.6)");
  app.add_option("--optimize-outer", o.optimize.outer_iterations,
                 "§4.6 outer iterations (closest-point projections recomputed)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  app.add_option("--optimize-inner", o.optimize.inner_iterations, "§4.6 solver iterations per projection")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--smoothness", o.optimize.smoothness, "§4.6 weight of the L^p dihedral term (relative)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--regularize", o.optimize.regularize_iterations,
                 "§4.6 regularization steps across the zippered chart boundaries before the fit (for texture "
                 "mapping: evener texels at the seams, 0.01-0.2 dB of geometry on the assets; 0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
}

void printLoadReport(const LoadReport& r) {
  std::printf(
      "load: %zu vertices, %zu faces in the file; %zu polygons triangulated, %zu welded, %zu unreferenced,\n"
      "      %zu degenerate and %zu duplicate faces dropped, %zu non-manifold edges and %zu vertices (%zu splits),\n"
      "      %zu inward-wound components flipped\n",
      r.input_vertices, r.input_faces, r.polygons_triangulated, r.welded_vertices, r.unreferenced_vertices,
      r.degenerate_faces, r.duplicate_faces, r.nonmanifold_edges, r.nonmanifold_vertices, r.split_vertices,
      r.flipped_components);
}

void printMeshStats(const MeshStats& s) {
  std::printf(
      "vertices           %zu\nfaces              %zu\nedges              %zu\ncomponents         %zu\n"
      "boundary edges     %zu\nboundary loops     %zu\neuler              %ld\ngenus              %ld\n"
      "bbox               [%g %g %g] .. [%g %g %g]\nbbox diagonal      %g\nsurface area       %g\n",
      s.vertices, s.faces, s.edges, s.components, s.boundary_edges, s.boundary_loops, s.euler, s.genus, s.bbox.lo.x,
      s.bbox.lo.y, s.bbox.lo.z, s.bbox.hi.x, s.bbox.hi.y, s.bbox.hi.z, s.bbox.diagonal(), s.area);
}

void printSeedTries(const std::vector<SeedTry>& tries, uint64_t seed) {
  if (tries.size() < 2) return;
  std::printf("seeds tried        ");
  for (const SeedTry& t : tries)
    std::printf("%s%llu: %zu (%.2f%%)", &t == &tries.front() ? "" : ", ", (unsigned long long)t.seed, t.defined_samples,
                100 * t.packing_efficiency);
  std::printf("; kept seed %llu\n", (unsigned long long)seed);
}

// --charts auto: every count tried with its level 0's geometry PSNR (or why it failed), and the count chosen.
void printChartCountTries(const BuildReport& r) {
  if (r.chart_count_tries.empty()) return;
  std::printf("chart count        tried");
  for (const ChartCountTry& t : r.chart_count_tries) {
    std::printf("%s %d: ", &t == &r.chart_count_tries.front() ? "" : ",", t.charts);
    t.built ? std::printf("%.2f dB", t.geometry_psnr) : std::printf("failed");
  }
  std::printf(" (level 0's geometry PSNR, %.2f s): %d\n", r.chart_count_seconds, r.chart_count);
}

void printBuildReport(const BuildReport& r) {
  const auto& rec = r.reconstruction;
  const char* state =
      r.chartify.converged ? "converged" : (r.chartify.cycled ? "cycle" : (r.chartify.capped ? "capped" : "-"));
  if (r.closed_holes > 0 || r.small_loops_kept > 0)
    std::printf("closed holes       %zu (%zu faces; too small for the budget; %zu small loops kept open)\n",
                r.closed_holes, r.closed_hole_faces, r.small_loops_kept);
  std::printf("charts             %zu (%d iterations, %s; %zu faces smoothed)\n", r.chartify.charts,
              r.chartify.iterations, state, r.chartify.smoothed_faces);
  printChartCountTries(r);
  printSeedTries(r.seed_tries, r.seed);
  std::printf("stretch efficiency %.2f%% (flipped %zu, repairs %zu); %.2f%% as packed\n", 100 * r.stretch_efficiency,
              r.flipped_triangles, r.param_repairs, 100 * r.packed_stretch_efficiency);
  std::printf("dimensions         %dx%d = %d samples\n", r.width, r.height, r.width * r.height);
  if (r.split_charts > 0)
    std::printf("split charts       %zu added (charts whose uv nearly touched itself; %zu unchanged maps reused)\n",
                r.split_charts, r.reused_maps);
  if (r.far_moves_accepted)
    std::printf(
        "warning            zipper moved samples far on charts whose uv nearly touches itself, even after splitting\n");
  if (r.enlarged_charts > 0)
    std::printf(
        "enlarged charts    %zu (largest scale x%.3g: too coarse at the common scale, or around small mesh holes)\n",
        r.enlarged_charts, r.largest_chart_scale);
  std::printf("packing efficiency %.2f%% (%.2f%% before %zu charts grew into free space)\n",
              100 * rec.packing_efficiency, 100 * r.walk_packing_efficiency, r.grown_charts);
  std::printf("defined samples    %zu\nunique vertices    %zu\ntriangles          %zu (%zu degenerate)\n",
              rec.defined_samples, rec.unique_vertices, rec.triangles, rec.degenerate_triangles);
  std::printf("zipper             %zu cut-node samples, %zu unified samples\n", r.cut_node_samples, r.unified_samples);
  if (!r.optimize.energy.empty())
    std::printf("optimize energy    %.6g -> %.6g (%zu outer iterations)\n", r.optimize.energy.front(),
                r.optimize.energy.back(), r.optimize.energy.size() - 1);
  if (r.optimize.regularized)
    std::printf("regularized        %zu of %zu variables near the chart boundaries (§4.6)\n", r.optimize.regularized,
                r.optimize.variables);
  double total = 0;
  for (const auto& t : r.times) total += t.seconds;
  std::printf("time               %.2f s (", total);
  for (size_t i = 0; i < r.times.size(); ++i)
    std::printf("%s%s %.2f", i ? ", " : "", r.times[i].stage.c_str(), r.times[i].seconds);
  std::printf(")\n");
}

void printLevels(const std::vector<GeometryImage>& levels, const BuildReport* report) {
  std::printf("levels             %zu", levels.size());
  if (report && !report->chain_end.empty()) std::printf(" (no coarser level: %s)", report->chain_end.c_str());
  std::printf("\n  level  dimensions   defined  triangles  error RMS  error max (of the bounding-box diagonal)%s\n",
              report ? "  time" : "");
  for (size_t k = 0; k < levels.size(); ++k) {
    const ReconstructionStats r = measureReconstruction(levels[k]);
    char size[32], rms[16] = "-", max[16] = "-";
    std::snprintf(size, sizeof(size), "%dx%d", levels[k].width, levels[k].height);
    if (const auto& e = levels[k].error) {
      std::snprintf(rms, sizeof(rms), "%.3g", e->rms);
      std::snprintf(max, sizeof(max), "%.3g", e->max);
    }
    std::printf("  %-5zu  %-11s %8zu %10zu  %-9s  %-9s", k, size, r.defined_samples, r.triangles, rms, max);
    if (report && k < report->levels.size()) std::printf("%44.2f s", report->levels[k].seconds);
    std::printf("\n");
  }
}

}  // namespace mcgim::cli
