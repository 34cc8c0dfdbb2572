// mcgim batch (DIR | LIST | MESH) --out-dir D: buildOne for every mesh of a set, skipping the outputs that are up
// to date, a shard of the set per process and several meshes at once, one JSON line per mesh on stdout.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

#include "batch_plan.h"
#include "build_one.h"
#include "cli.h"
#include "json_report.h"

namespace mcgim::cli {

namespace {

namespace fs = std::filesystem;

// The options of `mcgim batch`.
struct BatchArgs {
  std::string input, out_dir, format = "exr", shard;
  BuildSettings settings;
  int jobs = 1;
  bool force = false, dry_run = false, quiet = false;
};

void addBatchOptions(CLI::App& cmd, BatchArgs& a) {
  cmd.add_option("INPUT", a.input,
                 "a folder (its .obj .ply .off .gltf .glb files, recursively), a list file (one mesh path a line, "
                 "relative to the list's folder; # comments) or one mesh")
      ->required();
  cmd.add_option("--out-dir", a.out_dir,
                 "folder of the outputs (created), mirroring the meshes' paths: DIR/a/b.ply -> D/a/b.exr")
      ->required();
  cmd.add_option("--format", a.format, "output format: exr (OpenEXR) or mcz (compact)")
      ->capture_default_str()
      ->check(CLI::IsMember({"exr", "mcz"}));
  cmd.add_option("--jobs", a.jobs,
                 "meshes built at once, sharing one pool of --threads threads (more jobs fill the stages that run "
                 "on one thread, at one mesh's memory each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd.add_option("--shard", a.shard,
                 "I/N: only the meshes whose index in the set (from 0, in its order) modulo N is I, 0 <= I < N "
                 "(Slurm: --array=0-(N-1) and --shard $SLURM_ARRAY_TASK_ID/N)");
  cmd.add_flag("--force", a.force, "rebuild every mesh, up to date or not");
  cmd.add_flag("--dry-run", a.dry_run,
               "write nothing: a line per mesh saying whether it would be built (and why) or skipped");
  cmd.add_flag("-q,--quiet", a.quiet, "no per-mesh lines on stderr (the JSON lines and the summary stay)");
  addBuildSettings(cmd, a.settings);
}

// Set by SIGINT or SIGTERM (Slurm's at the time limit): no mesh is started after it, and running builds stop
// without writing.
std::atomic<bool> stop_requested{false};

extern "C" void requestStop(int signal_number) {
  stop_requested.store(true);
  std::signal(signal_number, SIG_DFL);  // a second signal ends the process at once
}

class StoppableProgress : public Progress {
 public:
  bool cancelled() const override { return stop_requested.load(); }
};

// One mesh's JSON line (keys: README, `mcgim batch`).
nlohmann::json emptyLine(const BatchItem& item) {
  return {{"index", item.index},   {"input", item.input}, {"output", item.output}, {"status", "failed"},
          {"reason", nullptr},     {"error", nullptr},    {"seconds", 0.0},        {"source_hash", nullptr},
          {"watertight", nullptr}, {"report", nullptr}};
}

// Fills `line` for `item`: failed (a clash, an unreadable source, a build error), skipped (up to date), or built
// (`starting` called with the reason first); dry runs stop at would_skip or would_build.
void processItem(const BatchArgs& a, const std::string& build_options, const BatchItem& item, nlohmann::json& line,
                 const std::function<void(const std::string&)>& starting) {
  auto failed = [&](const std::string& message) {
    line["status"] = "failed";
    line["error"] = oneLine(message);
  };
  if (!item.clashes.empty())
    return failed(item.output + ": also the output of " + item.clashes + " (the same path but for the extension)");
  auto hash = sourceHash(item.input);
  if (!hash) return failed(hash.error().message);
  line["source_hash"] = *hash;
  const std::string reason = a.force ? "forced" : staleness(item.output, *hash, build_options, a.settings.normal_map);
  if (reason.empty()) {
    line["status"] = a.dry_run ? "would_skip" : "skipped";
    return;
  }
  line["reason"] = oneLine(reason);
  if (a.dry_run) {
    line["status"] = "would_build";
    return;
  }
  const fs::path folder = fs::path(item.output).parent_path();
  std::error_code ec;
  if (!folder.empty()) fs::create_directories(folder, ec);
  if (ec) return failed(folder.string() + ": cannot create: " + ec.message());
  starting(reason);
  StoppableProgress progress;
  auto built = buildOne(a.settings, item.input, item.output, *hash, progress, nullptr);
  if (!built) return failed(built.error().message);
  nlohmann::json report = buildJson(a.settings, item.input, item.output, *built);
  line["watertight"] = report["watertight"];
  line["report"] = std::move(report);
  line["status"] = "built";
}

// The meshes of this process's shard and their lines, printed in the shard's order as soon as a line and every
// line before it are done.
struct BatchRun {
  const BatchArgs& args;
  std::string build_options;
  std::vector<BatchItem> items;
  std::vector<std::optional<nlohmann::json>> lines;
  std::mutex mutex;
  size_t printed = 0, started = 0;
  size_t built = 0, skipped = 0, failed = 0, not_watertight = 0;
};

// The per-mesh line on stderr: "mcgim batch: [K/N] STATUS INPUT (DETAIL)".
void logLine(const BatchRun& run, size_t k, const std::string& status, const std::string& detail) {
  if (run.args.quiet) return;
  std::fprintf(stderr, "mcgim batch: [%zu/%zu] %s %s%s\n", k + 1, run.items.size(), status.c_str(),
               run.items[k].input.c_str(), detail.empty() ? "" : (" (" + detail + ")").c_str());
  std::fflush(stderr);
}

// Records item k's line, logs it, prints every line now in order and counts it.
void finish(BatchRun& run, size_t k, nlohmann::json line) {
  std::lock_guard lock(run.mutex);
  const std::string status = line["status"].get<std::string>();
  char seconds[32];
  std::snprintf(seconds, sizeof(seconds), "%.1f s", line["seconds"].get<double>());
  if (status == "failed")
    logLine(run, k, "FAILED", line["error"].get<std::string>());
  else if (status == "built")
    logLine(run, k, "built", std::string(seconds) + (line["watertight"].get<bool>() ? "" : ", NOT watertight"));
  else
    logLine(run, k, status == "would_build" ? "would build" : "up to date",
            line["reason"].is_string() ? line["reason"].get<std::string>() : "");
  run.lines[k] = std::move(line);
  for (; run.printed < run.lines.size() && run.lines[run.printed]; ++run.printed) {
    const nlohmann::json& done = *run.lines[run.printed];
    const std::string s = done["status"].get<std::string>();
    run.failed += s == "failed";
    run.built += s == "built" || s == "would_build";
    run.skipped += s == "skipped" || s == "would_skip";
    run.not_watertight += done["watertight"].is_boolean() && !done["watertight"].get<bool>();
    printJson(done);
    std::fflush(stdout);
  }
}

// Item k's line, whatever is thrown while building it.
nlohmann::json runItem(BatchRun& run, size_t k) {
  const auto start = std::chrono::steady_clock::now();
  const BatchItem& item = run.items[k];
  nlohmann::json line = emptyLine(item);
  auto starting = [&](const std::string& reason) {
    std::lock_guard lock(run.mutex);
    logLine(run, k, "building", reason);
  };
  try {
    processItem(run.args, run.build_options, item, line, starting);
  } catch (const std::bad_alloc&) {
    line["status"] = "failed";
    line["error"] = item.input + ": out of memory";
  } catch (const std::exception& e) {
    line["status"] = "failed";
    line["error"] = oneLine(item.input + ": internal error: " + e.what());
  } catch (...) {
    line["status"] = "failed";
    line["error"] = item.input + ": internal error";
  }
  line["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return line;
}

// Every item, --jobs at a time, taken in order until a stop is requested.
void runJobs(BatchRun& run) {
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t k; !stop_requested.load() && (k = next.fetch_add(1)) < run.items.size();)
      finish(run, k, runItem(run, k));
  };
  std::vector<std::thread> pool;
  const size_t workers = std::min(size_t(run.args.jobs), run.items.size());
  for (size_t t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  run.started = std::min(next.load(), run.items.size());
}

// The summary line on stderr; the exit code (1 when a mesh failed or the run was stopped).
int summarize(const BatchRun& run, size_t total, const Shard& shard, double seconds) {
  const bool dry = run.args.dry_run;
  std::string scope = std::to_string(run.items.size()) + (run.items.size() == 1 ? " mesh" : " meshes");
  if (shard.count > 1)
    scope += " (shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) + " of " +
             std::to_string(total) + ")";
  std::string watertight = run.not_watertight ? " (" + std::to_string(run.not_watertight) + " not watertight)" : "";
  std::fprintf(stderr, "mcgim batch: %zu %s%s, %zu %s, %zu failed of %s in %.1f s", run.built,
               dry ? "would be built" : "built", watertight.c_str(), run.skipped, dry ? "would be skipped" : "skipped",
               run.failed, scope.c_str(), seconds);
  const size_t not_started = run.items.size() - run.started;
  if (stop_requested.load()) std::fprintf(stderr, "; stopped by a signal, %zu not started", not_started);
  std::fprintf(stderr, "\n");
  return run.failed > 0 || stop_requested.load() ? 1 : 0;
}

// `mcgim batch`: the set, this shard of it, the jobs, the summary; an exit code (2 for bad usage or no set).
int runBatch(const BatchArgs& a) {
  Shard shard;
  if (!a.shard.empty()) {
    auto parsed = parseShard(a.shard);
    if (!parsed) return fail(parsed.error());
    shard = *parsed;
  }
  if (auto s = checkBuildSettings(a.settings); !s) return fail(s.error());
  std::error_code ec;
  if (fs::exists(a.out_dir, ec) && !fs::is_directory(a.out_dir, ec))
    return fail(makeError(ErrorCode::BadUsage, "--out-dir " + a.out_dir + ": not a folder"));
  const bool mcz = a.format == "mcz";
  auto all = listBatch(a.input, a.out_dir, mcz ? ".mcz" : ".exr");
  if (!all) return fail(all.error());
  BatchRun run{a, describeBuildSettings(a.settings, mcz)};
  for (const BatchItem& item : *all)
    if (item.index % shard.count == shard.index) run.items.push_back(item);
  run.lines.resize(run.items.size());
  if (!a.dry_run) {
    fs::create_directories(a.out_dir, ec);
    if (ec) return fail(makeError(ErrorCode::Io, a.out_dir + ": cannot create: " + ec.message()));
    if (const size_t removed = removeStaleTemporaries(a.out_dir, run.items); removed > 0 && !a.quiet)
      std::fprintf(stderr, "mcgim batch: removed %zu temporary files that stopped builds left\n", removed);
  }
  const auto start = std::chrono::steady_clock::now();
  std::signal(SIGINT, requestStop);
  std::signal(SIGTERM, requestStop);
  runJobs(run);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summarize(run, all->size(), shard, seconds);
}

}  // namespace

void addBatch(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("batch", "build the MCGIMs of many meshes: resumable, in shards, one JSON line each");
  auto a = std::make_shared<BatchArgs>();
  addBatchOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runBatch(*a); }; });
}

}  // namespace mcgim::cli
