// mcgim bench: builder wall time per stage and peak memory, on the horse at several budgets and on the horse
// subdivided to growing face counts, each configuration in its own child process so its peak memory is its own.
// Prints a table (or, with --json, one JSON object) and writes the rows as CSV and JSON.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "cli.h"
#include "engine_bench.h"
#include "json_report.h"
#include "parallel.h"
#include "procedural.h"
#include "renderer.h"

namespace mcgim::cli {

namespace {

struct BenchRow {
  std::string mesh;
  int subdivisions = 0;  // times the mesh was subdivided
  int threads = 0;       // the child's thread cap (0: none, every core)
  size_t faces = 0, budget = 0;
  std::vector<StageTime> times;
  double total = 0, peak_mib = 0;
  size_t defined = 0;
  bool ok = false;
  std::string error;
  // The mesh as the table and the CSV name it: with " /N" when subdivided N times, " tK" when capped at K threads.
  std::string label() const {
    const std::string name = subdivisions > 0 ? mesh + " /" + std::to_string(subdivisions) : mesh;
    return threads > 0 ? name + " t" + std::to_string(threads) : name;
  }
};

// Runs one build in a child process (capped at `threads` threads, 0: none); the child writes "stage seconds"
// lines, then "peak KiB", then "defined N".
BenchRow runChild(const Mesh& mesh, const std::string& name, size_t budget, const BuildOptions& base, int threads = 0) {
  BenchRow row;
  row.mesh = name;
  row.faces = mesh.faces.size();
  row.budget = budget;
  row.threads = threads;
  int fd[2];
  if (pipe(fd) != 0) {
    row.error = "pipe failed";
    return row;
  }
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    std::optional<ThreadLimit> limit;
    if (threads > 0) limit.emplace(threads);
    BuildOptions o = base;
    o.pack.budget = budget;
    BuildReport report;
    auto image = build(mesh, o, nullProgress(), &report);
    std::ostringstream out;
    if (!image) {
      out << "error " << image.error().message << "\n";
    } else {
      for (const auto& t : report.times) out << "stage " << t.seconds << " " << t.stage << "\n";  // names have spaces
      rusage u{};
      getrusage(RUSAGE_SELF, &u);
      out << "peak " << u.ru_maxrss << "\ndefined " << report.reconstruction.defined_samples << "\n";
    }
    std::string s = out.str();
    if (write(fd[1], s.data(), s.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = read(fd[0], buf, sizeof buf)) > 0) text.append(buf, size_t(n));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  std::istringstream in(text);
  std::string key;
  while (in >> key) {
    if (key == "stage") {
      StageTime t;
      in >> t.seconds >> std::ws;
      std::getline(in, t.stage);
      row.total += t.seconds;
      row.times.push_back(t);
    } else if (key == "peak") {
      double kib;
      in >> kib;
      row.peak_mib = kib / 1024;
      row.ok = true;
    } else if (key == "defined") {
      in >> row.defined;
    } else if (key == "error") {
      std::getline(in, row.error);
    }
  }
  if (!row.ok && row.error.empty()) row.error = "the build process died (status " + std::to_string(status) + ")";
  return row;
}

// The options of `bench builder`.
struct BuilderBenchArgs {
  std::string mesh = "assets/horse.ply", csv = "bench-builder.csv", json_file = "bench-builder.json";
  std::vector<size_t> budgets{16384, 65536, 262144};
  int subdivisions = 2;
  int speedup_threads = 0;  // the speed-up rows: the middle budget on 1 thread and on this many (0: every core)
  BuildOptions options;
  bool json = false;  // one JSON object on stdout instead of the text
};

// The middle budget built on one thread and on `threads`: the builder's parallel speed-up, measured in one run.
struct SpeedupRow {
  int threads = 0;
  double one_thread_seconds = 0, threads_seconds = 0;
  bool identical_defined = false;  // both builds defined the same samples (the output does not depend on threads)
  double speedup() const { return one_thread_seconds / threads_seconds; }
};

// The table's header line.
void printBenchHeader() {
  std::printf("%-22s %9s %8s %10s %12s %8s   stages (s)\n", "mesh", "faces", "budget", "total", "peak", "defined");
}

// One line of the table, flushed.
void printBenchRow(const BenchRow& r) {
  std::printf("%-22s %9zu %8zu ", r.label().c_str(), r.faces, r.budget);
  if (!r.ok) {
    std::printf("FAILED: %s\n", r.error.c_str());
    return;
  }
  std::printf("%8.2f s %8.0f MiB %8zu  ", r.total, r.peak_mib, r.defined);
  for (const auto& t : r.times) std::printf(" %s %.2f", t.stage.c_str(), t.seconds);
  std::printf("\n");
  std::fflush(stdout);
}

// The time growth from one built configuration to the next, more subdivided one.
struct GrowthRow {
  size_t from_faces = 0, to_faces = 0;
  double time_ratio = 0, faces_ratio = 0;
  double exponent = 0;          // log(time_ratio) / log(faces_ratio)
  double n_log_n_exponent = 0;  // the exponent an n log n time would show
};

// The growth between successive subdivision levels: `rows` holds the `budgets` budgets' rows, then the
// subdivided meshes' (the first against the middle budget's); pairs with a failed build are left out.
std::vector<GrowthRow> growthRows(const std::vector<BenchRow>& rows, size_t budgets) {
  std::vector<GrowthRow> out;
  const BenchRow* prev = &rows[budgets / 2];
  for (size_t i = budgets; i < rows.size(); prev = &rows[i++]) {
    const BenchRow& q = rows[i];
    if (!prev->ok || !q.ok) continue;
    GrowthRow g{prev->faces, q.faces, q.total / prev->total, double(q.faces) / double(prev->faces)};
    g.exponent = std::log(g.time_ratio) / std::log(g.faces_ratio);
    g.n_log_n_exponent =
        std::log(g.faces_ratio * std::log(double(q.faces)) / std::log(double(prev->faces))) / std::log(g.faces_ratio);
    out.push_back(g);
  }
  return out;
}

// A line per GrowthRow.
void printGrowth(const std::vector<GrowthRow>& growth) {
  for (const GrowthRow& g : growth)
    std::printf("growth %zu -> %zu faces: time x%.2f for faces x%.2f (exponent %.2f; n log n would be %.2f)\n",
                g.from_faces, g.to_faces, g.time_ratio, g.faces_ratio, g.exponent, g.n_log_n_exponent);
}

// A row as JSON: the figures of a failed build are null, its `error` the reason (null when it succeeded).
nlohmann::json benchRowJson(const BenchRow& r) {
  nlohmann::json stages = nlohmann::json::object();
  for (const StageTime& t : r.times) stages[t.stage] = t.seconds;
  auto measured = [&](const nlohmann::json& x) { return r.ok ? x : nlohmann::json(); };
  return {{"mesh", r.mesh},
          {"subdivisions", r.subdivisions},
          {"threads", r.threads > 0 ? nlohmann::json(r.threads) : nlohmann::json()},
          {"faces", r.faces},
          {"budget", r.budget},
          {"ok", r.ok},
          {"error", r.ok ? nlohmann::json() : nlohmann::json(r.error)},
          {"total_seconds", measured(r.total)},
          {"peak_mib", measured(r.peak_mib)},
          {"defined_samples", measured(r.defined)},
          {"stage_seconds", measured(stages)}};
}

// `mcgim bench builder --json`'s object: the settings, `rows` (benchRowJson each), the growth, the files.
nlohmann::json builderBenchJson(const BuilderBenchArgs& a, const nlohmann::json& rows,
                                const std::vector<GrowthRow>& growth, bool all_ok) {
  nlohmann::json g = nlohmann::json::array();
  for (const GrowthRow& r : growth)
    g.push_back({{"from_faces", r.from_faces},
                 {"to_faces", r.to_faces},
                 {"time_ratio", finiteOrNull(r.time_ratio)},
                 {"faces_ratio", r.faces_ratio},
                 {"exponent", finiteOrNull(r.exponent)},
                 {"n_log_n_exponent", finiteOrNull(r.n_log_n_exponent)}});
  return {{"mesh", a.mesh},
          {"budgets", a.budgets},
          {"subdivisions", a.subdivisions},
          {"subdivision_budget", a.budgets[a.budgets.size() / 2]},
          {"charts", a.options.chartify.charts},
          {"optimize", a.options.optimize_enabled},
          {"rows", rows},
          {"growth", g},
          {"ok", all_ok},
          {"csv_file", a.csv},
          {"json_file", a.json_file}};
}

// Every row to the CSV file `csv_path`, and `rows` (their benchRowJson) to the JSON file `json_path`.
void writeBenchRows(const std::vector<BenchRow>& rows, const nlohmann::json& json_rows, const std::string& csv_path,
                    const std::string& json_path) {
  std::ofstream csv(csv_path);
  csv << "mesh,faces,budget,ok,total_s,peak_mib,defined,stages\n";
  for (const BenchRow& r : rows) {
    std::string stages;
    for (size_t k = 0; k < r.times.size(); ++k)
      stages += (k ? ";" : "") + r.times[k].stage + "=" + std::to_string(r.times[k].seconds);
    csv << r.label() << ',' << r.faces << ',' << r.budget << ',' << r.ok << ',' << r.total << ',' << r.peak_mib << ','
        << r.defined << ',' << stages << '\n';
  }
  std::ofstream(json_path) << json_rows.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

// One child build per budget, then per subdivision at the middle budget; each row printed unless a.json.
std::vector<BenchRow> builderBenchRows(const Mesh& mesh, const BuilderBenchArgs& a) {
  std::vector<BenchRow> rows;
  for (size_t budget : a.budgets) {
    rows.push_back(runChild(mesh, mesh.source, budget, a.options));
    if (!a.json) printBenchRow(rows.back());
  }
  const size_t mid = a.budgets[a.budgets.size() / 2];
  Mesh sub = mesh;
  for (int level = 1; level <= a.subdivisions; ++level) {
    sub = subdivideMidpoint(sub);
    rows.push_back(runChild(sub, mesh.source, mid, a.options));
    rows.back().subdivisions = level;
    if (!a.json) printBenchRow(rows.back());
  }
  return rows;
}

// The speed-up rows (both also in `rows`, printed unless a.json); none when only one thread is available.
std::optional<SpeedupRow> speedupRow(const Mesh& mesh, const BuilderBenchArgs& a, std::vector<BenchRow>& rows) {
  const int threads = a.speedup_threads > 0 ? a.speedup_threads : activeThreads();
  if (threads < 2) return std::nullopt;
  const size_t mid = a.budgets[a.budgets.size() / 2];
  SpeedupRow s;
  s.threads = threads;
  for (int t : {1, threads}) {
    rows.push_back(runChild(mesh, mesh.source, mid, a.options, t));
    if (!a.json) printBenchRow(rows.back());
  }
  const BenchRow &one = rows[rows.size() - 2], &many = rows.back();
  if (!one.ok || !many.ok) return std::nullopt;
  s.one_thread_seconds = one.total;
  s.threads_seconds = many.total;
  s.identical_defined = one.defined == many.defined;
  return s;
}

// `mcgim bench builder`: the rows, the growth exponents, the CSV and JSON files, the text or (a.json) the JSON
// object; 1 when a build failed.
int runBuilderBench(const BuilderBenchArgs& a) {
  auto mesh = loadMesh(a.mesh);
  if (!mesh) return fail(mesh.error());
  if (!a.json) printBenchHeader();
  std::vector<BenchRow> rows = builderBenchRows(*mesh, a);
  const std::vector<GrowthRow> growth = growthRows(rows, a.budgets.size());
  const std::optional<SpeedupRow> speedup = speedupRow(*mesh, a, rows);
  nlohmann::json json_rows = nlohmann::json::array();
  for (const BenchRow& r : rows) json_rows.push_back(benchRowJson(r));
  writeBenchRows(rows, json_rows, a.csv, a.json_file);
  bool all_ok = true;
  for (const auto& r : rows) all_ok = all_ok && r.ok;
  if (a.json) {
    nlohmann::json out = builderBenchJson(a, json_rows, growth, all_ok);
    out["speedup"] = nullptr;
    if (speedup)
      out["speedup"] = {
          {"budget", a.budgets[a.budgets.size() / 2]},         {"threads", speedup->threads},
          {"one_thread_seconds", speedup->one_thread_seconds}, {"threads_seconds", speedup->threads_seconds},
          {"speedup", finiteOrNull(speedup->speedup())},       {"identical_defined", speedup->identical_defined}};
    printJson(out);
  } else {
    printGrowth(growth);
    if (speedup)
      std::printf("speed-up %d threads over 1: x%.2f (%.2f s -> %.2f s), defined samples %s\n", speedup->threads,
                  speedup->speedup(), speedup->one_thread_seconds, speedup->threads_seconds,
                  speedup->identical_defined ? "identical" : "DIFFERENT");
    std::printf("wrote %s and %s\n", a.csv.c_str(), a.json_file.c_str());
  }
  return all_ok ? 0 : 1;
}

// Registers `bench builder` under `bench`.
void addBuilderBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand("builder", "builder benchmark: time per stage and peak memory");
  auto a = std::make_shared<BuilderBenchArgs>();
  a->options.chartify.charts = 25;
  cmd->add_option("--mesh", a->mesh, "mesh to build")->capture_default_str();
  cmd->add_option("--budgets", a->budgets, "sample budgets for the mesh")->capture_default_str()->delimiter(',');
  cmd->add_option("--subdivisions", a->subdivisions,
                  "also build the mesh subdivided 1..N times (1-to-4) at the middle budget")
      ->capture_default_str();
  cmd->add_option("--speedup-threads", a->speedup_threads,
                  "also build the middle budget on 1 thread and on N, the speed-up of N over 1 (0: every core; "
                  "1: skip)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--csv", a->csv, "CSV output")->capture_default_str();
  cmd->add_option("--json-file", a->json_file, "JSON output file (the rows of --json)")->capture_default_str();
  cmd->add_flag("--json", a->json, "print one JSON object instead of the text (keys: README, JSON output)");
  cmd->add_option("--charts", a->options.chartify.charts, "charts")->capture_default_str();
  cmd->add_flag("!--no-optimize", a->options.optimize_enabled, "skip the optimization stage");
  cmd->callback([&handler, a] { handler = [a] { return runBuilderBench(*a); }; });
}

// The options of `bench engine`.
struct EngineBenchArgs {
  EngineBenchOptions options;
  std::string device;
  bool json = false;  // one JSON object on stdout instead of the text, no progress
};

// `mcgim bench engine --json`'s object: the device, the clock, the settings, every row with its ratios (null
// where the table shows none) and the goals.
nlohmann::json engineBenchJson(const EngineBenchReport& report, const EngineBenchOptions& options) {
  auto optional = [](std::optional<double> x) { return x ? finiteOrNull(*x) : nlohmann::json(); };
  nlohmann::json rows = nlohmann::json::array();
  for (const EngineBenchRow& r : report.rows)
    rows.push_back({{"size", r.size},
                    {"triangles", r.triangles},
                    {"fixed_indices", r.fixed_indices},
                    {"compacted", r.compacted},
                    {"expand_ms", r.expand_ms},
                    {"expand_compacted_ms", r.compacted ? nlohmann::json(r.expand_compacted_ms) : nlohmann::json()},
                    {"copy_ms", r.copy_ms},
                    {"expand_per_copy", optional(r.expandPerCopy())},
                    {"draw_compacted_ms", r.compacted ? nlohmann::json(r.draw_compacted_ms) : nlohmann::json()},
                    {"draw_fixed_ms", r.draw_fixed_ms},
                    {"draw_ordinary_ms", r.draw_ordinary_ms},
                    {"compacted_per_ordinary", optional(r.compactedPerOrdinary())},
                    {"fixed_per_ordinary", optional(r.fixedPerOrdinary())}});
  return {{"device", report.device},
          {"clock", report.clock},
          {"sizes", options.sizes},
          {"repetitions", options.repetitions},
          {"frame_size", options.frame_size},
          {"rows", rows},
          {"expand_per_copy_goal", kExpandPerCopyGoal},
          {"draw_per_ordinary_goal", kDrawPerOrdinaryGoal}};
}

// `mcgim bench engine`: the table, or (a.json) its JSON object; an exit code.
int runEngineBench(const EngineBenchArgs& a) {
  DeviceOptions d;
  d.name = a.device;
  auto engine = createEngine(d);
  if (!engine) return fail(engine.error());
  ConsoleProgress progress(a.json);
  auto report = benchmarkEngine(**engine, a.options, progress);
  progress.stage("");
  if (!report) return fail(report.error());
  if (a.json)
    printJson(engineBenchJson(*report, a.options));
  else
    std::printf("%s", formatEngineBench(*report).c_str());
  return 0;
}

}  // namespace

void addEngineBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand("engine", "GPU expansion against a plain copy, MCGIM draw against an indexed mesh");
  auto a = std::make_shared<EngineBenchArgs>();
  cmd->add_option("--sizes", a->options.sizes, "MCGIM sizes N (N×N samples)")->capture_default_str()->delimiter(',');
  cmd->add_option("--repetitions", a->options.repetitions, "runs per figure (the minimum is kept)")
      ->capture_default_str();
  cmd->add_option("--device", a->device, "Vulkan device name substring");
  cmd->add_flag("--json", a->json,
                "print one JSON object instead of the text, no progress (keys: README, JSON output)");
  cmd->callback([&handler, a] { handler = [a] { return runEngineBench(*a); }; });
}

void addBench(CLI::App& app, Handler& handler) {
  auto* bench = app.add_subcommand(
      "bench",
      "benchmarks: `bench builder`, `bench engine`, `bench compress`, `bench lod`, `bench scene` and `bench charts`");
  bench->require_subcommand(1);
  addEngineBench(*bench, handler);
  addCompressBench(*bench, handler);
  addLodBench(*bench, handler);
  addSceneBench(*bench, handler);
  addBuilderBench(*bench, handler);
  addChartsBench(*bench, handler);
}

}  // namespace mcgim::cli
