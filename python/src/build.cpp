// mcgim.build: the builder pipeline (§4) with every option of `mcgim build`, the GIL released while it runs.
#include "build.h"

#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <mutex>

#include "bindings.h"
#include "camera.h"
#include "json_report.h"
#include "metrics.h"
#include "reconstruct.h"

namespace mcgim::python {
namespace {

// `x` as the CLI prints a bound: an integer when it is one, else %g.
std::string boundText(double x) {
  char buffer[32];
  if (x == std::floor(x) && std::fabs(x) < 1e15)
    std::snprintf(buffer, sizeof(buffer), "%.0f", x);
  else
    std::snprintf(buffer, sizeof(buffer), "%g", x);
  return buffer;
}

// A number option of `options` (a dict of keyword → value) within [lo, hi]: an integer (int, NumPy integer)
// for an integral T, else any real number; BadUsage "NAME: ..." otherwise.
template <class T>
void readOption(const py::dict& options, const char* name, T& out, double lo, double hi) {
  if (!options.contains(name)) return;
  py::object value = options[name];
  if (py::isinstance<py::bool_>(value))
    raise(ErrorCode::BadUsage, std::string(name) + ": expected a number, not a bool");
  const bool integral = PyIndex_Check(value.ptr()) != 0;
  if (std::is_integral_v<T> && !integral) raise(ErrorCode::BadUsage, std::string(name) + ": expected an integer");
  PyObject* number = integral ? PyNumber_Index(value.ptr()) : PyNumber_Float(value.ptr());
  if (!number) {
    PyErr_Clear();
    raise(ErrorCode::BadUsage, std::string(name) + ": expected a number");
  }
  py::object parsed = py::reinterpret_steal<py::object>(number);
  const double x = parsed.cast<double>();
  if (!(x >= lo && x <= hi))
    raise(ErrorCode::BadUsage, std::string(name) + ": " + std::string(py::str(parsed)) + " is not in [" +
                                   boundText(lo) + ", " + boundText(hi) + "]");
  if constexpr (std::is_integral_v<T>)
    out = parsed.cast<T>();
  else
    out = T(x);
}

// The negative flags of the CLI (no_smooth_boundaries, ...): True turns `out` off.
void readNoFlag(const py::dict& options, const char* name, bool& out) {
  if (options.contains(name)) out = !options[name].cast<bool>();
}

// BuildOptions from the keywords of mcgim.build (the CLI's flags, dashes as underscores, `lambda_` for
// --lambda), with the CLI's ranges; levels defaults to 0 (the whole chain) as in `mcgim build`.
BuildOptions buildOptionsOf(const py::dict& o) {
  BuildOptions b;
  b.levels = 0;
  readOption(o, "budget", b.pack.budget, 16, double(size_t(1) << 30));
  if (o.contains("charts") && py::isinstance<py::str>(o["charts"])) {
    if (o["charts"].cast<std::string>() != "auto") raise(ErrorCode::BadUsage, "charts: a count or \"auto\"");
    b.auto_charts = true;
  } else {
    readOption(o, "charts", b.chartify.charts, 1, 100000);
  }
  readOption(o, "close_holes", b.close_holes.min_samples, 0, 1000);
  readOption(o, "seed", b.chartify.seed, 0, 18446744073709549568.0);
  readOption(o, "seeds", b.seed_tries, 1, 1000);
  readOption(o, "lambda_", b.chartify.lambda, 0, 1e300);
  if (o.contains("lambda_") && !(b.chartify.lambda > 0)) raise(ErrorCode::BadUsage, "lambda_: must be positive");
  readNoFlag(o, "no_smooth_boundaries", b.chartify.smooth_boundaries);
  readNoFlag(o, "no_grow_charts", b.pack.grow_charts);
  readOption(o, "grow_stretch_loss", b.pack.grow_stretch_loss, 0, 1);
  readNoFlag(o, "no_optimize", b.optimize_enabled);
  readOption(o, "optimize_outer", b.optimize.outer_iterations, 0, 10000);
  readOption(o, "optimize_inner", b.optimize.inner_iterations, 1, 10000);
  readOption(o, "smoothness", b.optimize.smoothness, 0, 1e300);
  readOption(o, "regularize", b.optimize.regularize_iterations, 0, 1000);
  readOption(o, "levels", b.levels, 0, double(kMaxLevels));
  readOption(o, "level_tries", b.coarse_budget_tries, 1, 16);
  return b;
}

// Forwards stage names and fractions to a Python callable(stage: str, fraction: float), taking the GIL for each
// call. The first exception it raises stops the calls and is kept for rethrow().
class CallbackProgress : public Progress {
 public:
  explicit CallbackProgress(py::object callback) : callback_(std::move(callback)) {}
  void stage(std::string_view name) override {
    std::lock_guard<std::mutex> lock(mutex_);
    stage_ = std::string(name);
    call(0);
  }
  void update(double fraction) override {
    std::lock_guard<std::mutex> lock(mutex_);
    call(fraction);
  }
  // Raises the callback's exception, if any (GIL held).
  void rethrow() {
    if (error_) throw std::move(*error_);
  }

 private:
  void call(double fraction) {
    if (callback_.is_none() || error_) return;
    py::gil_scoped_acquire gil;
    try {
      callback_(text(stage_), fraction);
    } catch (py::error_already_set& e) {
      error_ = std::move(e);
    }
  }
  py::object callback_;
  std::mutex mutex_;
  std::string stage_;
  std::optional<py::error_already_set> error_;
};

// What build() computes without the GIL: the levels, the report, each level's watertightness against `mesh`,
// level 0's surface distances (metric_samples > 0).
struct Built {
  Result<std::vector<GeometryImage>> levels = makeError(ErrorCode::Internal, "not built");
  BuildReport report;
  std::vector<bool> watertight;
  std::optional<DistanceReport> quality;
};

// The reconstruction of `image` against `reference` (the CLI's compareWithMcgim).
DistanceReport compareImage(const Mesh& reference, const GeometryImage& image, size_t samples) {
  std::vector<uint32_t> vertex_sample;
  const Mesh approx = reconstructionMesh(image, /*weld=*/false, &vertex_sample);
  CompareOptions options;
  options.samples = samples;
  return compareSurfaces(reference, {}, approx, vertexSampleNormals(image, vertex_sample), options);
}

Built runBuild(const PyMesh& input, const BuildOptions& options, const std::optional<UpAxis>& up, size_t metric_samples,
               Progress& progress) {
  Built b;
  std::optional<Mesh> cleaned;
  if (!input.clean) cleaned = cleanMesh(input.mesh);
  const Mesh& mesh = cleaned ? *cleaned : input.mesh;
  b.levels = buildLevels(mesh, options, progress, &b.report);
  if (!b.levels) return b;
  progress.stage("measure");
  const MeshStats stats = measureMesh(mesh);
  for (GeometryImage& level : *b.levels) {
    if (up) level.attributes[kUpAttribute] = upAxisName(*up);
    b.watertight.push_back(measureWatertightness(level, stats).watertight);
  }
  if (metric_samples > 0) b.quality = compareImage(mesh, b.levels->front(), metric_samples);
  progress.stage("");
  return b;
}

// The report dict: the keys of `mcgim build --json` that do not name files (build, levels, watertight, quality).
py::dict reportOf(const Built& b, const std::vector<GeometryImage>& levels) {
  nlohmann::json per_level = levelsJson(levels);
  bool all = true;
  for (size_t k = 0; k < levels.size(); ++k) {
    per_level[k]["watertight"] = bool(b.watertight[k]);
    if (k < b.report.levels.size()) per_level[k]["seconds"] = b.report.levels[k].seconds;
    all = all && b.watertight[k];
  }
  nlohmann::json out = {{"build", toJson(b.report)}, {"levels", per_level}, {"watertight", all}};
  out["quality"] = b.quality ? toJson(*b.quality) : nlohmann::json();
  return toPython(out);
}

py::tuple buildMesh(const PyMesh& mesh, const py::dict& options, std::optional<std::string> up, size_t metric_samples,
                    py::object progress) {
  const BuildOptions build_options = buildOptionsOf(options);
  std::optional<UpAxis> up_axis;
  if (up) up_axis = unwrap(parseUpOption(*up));
  CallbackProgress callback(std::move(progress));
  Built built;
  {
    py::gil_scoped_release release;
    built = runBuild(mesh, build_options, up_axis, metric_samples, callback);
  }
  callback.rethrow();
  std::vector<GeometryImage> levels = unwrap(std::move(built.levels));
  py::dict report = reportOf(built, levels);
  return py::make_tuple(imageList(std::move(levels)), report);
}

}  // namespace

void bindBuild(py::module_& m) {
  m.def("_build", &buildMesh, py::arg("mesh"), py::arg("options"), py::arg("up") = py::none(),
        py::arg("metric_samples") = size_t(1000000), py::arg("progress") = py::none());
  m.def("_build_option_defaults", [] {
    const BuildOptions b;
    return py::dict(
        py::arg("budget") = b.pack.budget, py::arg("charts") = b.chartify.charts,
        py::arg("close_holes") = b.close_holes.min_samples, py::arg("seed") = b.chartify.seed,
        py::arg("seeds") = b.seed_tries, py::arg("lambda_") = b.chartify.lambda,
        py::arg("grow_stretch_loss") = b.pack.grow_stretch_loss,
        py::arg("optimize_outer") = b.optimize.outer_iterations,
        py::arg("optimize_inner") = b.optimize.inner_iterations, py::arg("smoothness") = b.optimize.smoothness,
        py::arg("regularize") = b.optimize.regularize_iterations, py::arg("level_tries") = b.coarse_budget_tries);
  });
}

}  // namespace mcgim::python
