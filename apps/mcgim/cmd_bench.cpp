// mcgim bench: builder wall time per stage and peak memory, on the horse at several budgets and on the horse
// subdivided to growing face counts, each configuration in its own child process so its peak memory is its own.
// Prints a table and writes it as CSV and JSON.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli.h"
#include "engine_bench.h"
#include "procedural.h"
#include "renderer.h"

namespace mcgim::cli {

namespace {

struct BenchRow {
  std::string mesh;
  size_t faces = 0, budget = 0;
  std::vector<StageTime> times;
  double total = 0, peak_mib = 0;
  size_t defined = 0;
  bool ok = false;
  std::string error;
};

// Runs one build in a child process; the child writes "stage seconds" lines, then "peak KiB", then "defined N".
BenchRow runChild(const Mesh& mesh, const std::string& name, size_t budget, const BuildOptions& base) {
  BenchRow row;
  row.mesh = name;
  row.faces = mesh.faces.size();
  row.budget = budget;
  int fd[2];
  if (pipe(fd) != 0) {
    row.error = "pipe failed";
    return row;
  }
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    BuildOptions o = base;
    o.pack.budget = budget;
    BuildReport report;
    auto image = build(mesh, o, nullProgress(), &report);
    std::ostringstream out;
    if (!image) {
      out << "error " << image.error().message << "\n";
    } else {
      for (const auto& t : report.times) out << "stage " << t.stage << " " << t.seconds << "\n";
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
      in >> t.stage >> t.seconds;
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
  std::string mesh = "assets/horse.ply", csv = "bench-builder.csv", json = "bench-builder.json";
  std::vector<size_t> budgets{16384, 65536, 262144};
  int subdivisions = 2;
  BuildOptions options;
};

// One line of the table, flushed.
void printBenchRow(const BenchRow& r) {
  std::printf("%-22s %9zu %8zu ", r.mesh.c_str(), r.faces, r.budget);
  if (!r.ok) {
    std::printf("FAILED: %s\n", r.error.c_str());
    return;
  }
  std::printf("%8.2f s %8.0f MiB %8zu  ", r.total, r.peak_mib, r.defined);
  for (const auto& t : r.times) std::printf(" %s %.2f", t.stage.c_str(), t.seconds);
  std::printf("\n");
  std::fflush(stdout);
}

// The growth exponent between successive subdivision levels, log(t2/t1) / log(n2/n1): `rows` holds the
// `budgets` budgets' rows, then the subdivided meshes' (the first against the middle budget's).
void printGrowth(const std::vector<BenchRow>& rows, size_t budgets) {
  const BenchRow* prev = &rows[budgets / 2];
  for (size_t i = budgets; i < rows.size(); prev = &rows[i++]) {
    const BenchRow& q = rows[i];
    if (!prev->ok || !q.ok) continue;
    double tr = q.total / prev->total, nr = double(q.faces) / double(prev->faces);
    std::printf("growth %zu -> %zu faces: time x%.2f for faces x%.2f (exponent %.2f; n log n would be %.2f)\n",
                prev->faces, q.faces, tr, nr, std::log(tr) / std::log(nr),
                std::log(nr * std::log(double(q.faces)) / std::log(double(prev->faces))) / std::log(nr));
  }
}

// Every row to the CSV file `csv_path` and the JSON file `json_path`.
void writeBenchRows(const std::vector<BenchRow>& rows, const std::string& csv_path, const std::string& json_path) {
  std::ofstream csv(csv_path), json(json_path);
  csv << "mesh,faces,budget,ok,total_s,peak_mib,defined,stages\n";
  json << "[\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    std::string stages;
    json << "  {\"mesh\": \"" << r.mesh << "\", \"faces\": " << r.faces << ", \"budget\": " << r.budget
         << ", \"ok\": " << (r.ok ? "true" : "false") << ", \"total_s\": " << r.total
         << ", \"peak_mib\": " << r.peak_mib << ", \"defined\": " << r.defined << ", \"stages\": {";
    for (size_t k = 0; k < r.times.size(); ++k) {
      stages += (k ? ";" : "") + r.times[k].stage + "=" + std::to_string(r.times[k].seconds);
      json << (k ? ", " : "") << "\"" << r.times[k].stage << "\": " << r.times[k].seconds;
    }
    json << "}}" << (i + 1 < rows.size() ? "," : "") << "\n";
    csv << r.mesh << ',' << r.faces << ',' << r.budget << ',' << r.ok << ',' << r.total << ',' << r.peak_mib << ','
        << r.defined << ',' << stages << '\n';
  }
  json << "]\n";
}

// `mcgim bench builder`: one child build per budget, then per subdivision at the middle budget, the growth
// exponents, the CSV and JSON; 1 when a build failed.
int runBuilderBench(const BuilderBenchArgs& a) {
  auto mesh = loadMesh(a.mesh);
  if (!mesh) return fail(mesh.error());
  std::vector<BenchRow> rows;
  std::printf("%-22s %9s %8s %10s %12s %8s   stages (s)\n", "mesh", "faces", "budget", "total", "peak", "defined");
  std::string name = mesh->source;
  for (size_t budget : a.budgets) {
    rows.push_back(runChild(*mesh, name, budget, a.options));
    printBenchRow(rows.back());
  }
  size_t mid = a.budgets[a.budgets.size() / 2];
  Mesh sub = *mesh;
  for (int level = 1; level <= a.subdivisions; ++level) {
    sub = subdivideMidpoint(sub);
    rows.push_back(runChild(sub, name + " /" + std::to_string(level), mid, a.options));
    printBenchRow(rows.back());
  }
  printGrowth(rows, a.budgets.size());
  writeBenchRows(rows, a.csv, a.json);
  std::printf("wrote %s and %s\n", a.csv.c_str(), a.json.c_str());
  bool all_ok = true;
  for (const auto& r : rows) all_ok = all_ok && r.ok;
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
  cmd->add_option("--csv", a->csv, "CSV output")->capture_default_str();
  cmd->add_option("--json", a->json, "JSON output")->capture_default_str();
  cmd->add_option("--charts", a->options.chartify.charts, "charts")->capture_default_str();
  cmd->add_flag("!--no-optimize", a->options.optimize_enabled, "skip the optimization stage");
  cmd->callback([&handler, a] { handler = [a] { return runBuilderBench(*a); }; });
}

}  // namespace

void addEngineBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand("engine", "GPU expansion against a plain copy, MCGIM draw against an indexed mesh");
  struct Args {
    EngineBenchOptions options;
    std::string device;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--sizes", a->options.sizes, "MCGIM sizes N (N×N samples)")->capture_default_str()->delimiter(',');
  cmd->add_option("--repetitions", a->options.repetitions, "runs per figure (the minimum is kept)")
      ->capture_default_str();
  cmd->add_option("--device", a->device, "Vulkan device name substring");
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      DeviceOptions d;
      d.name = a->device;
      auto engine = createEngine(d);
      if (!engine) return fail(engine.error());
      ConsoleProgress progress;
      auto report = benchmarkEngine(**engine, a->options, progress);
      progress.stage("");
      if (!report) return fail(report.error());
      std::printf("%s", formatEngineBench(*report).c_str());
      return 0;
    };
  });
}

void addBench(CLI::App& app, Handler& handler) {
  auto* bench = app.add_subcommand(
      "bench", "benchmarks: `bench builder`, `bench engine`, `bench compress`, `bench lod` and `bench scene`");
  bench->require_subcommand(1);
  addEngineBench(*bench, handler);
  addCompressBench(*bench, handler);
  addLodBench(*bench, handler);
  addSceneBench(*bench, handler);
  addBuilderBench(*bench, handler);
}

}  // namespace mcgim::cli
