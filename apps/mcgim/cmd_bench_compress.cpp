// mcgim bench compress: bytes against geometry PSNR to the source mesh for .mcz files (several budgets and bit
// depths) beside Draco (draco_encoder -cl 10 -qp Q --skip NORMAL on the source, decoded by draco_decoder,
// measured by the same metrics), and single-thread decode speed of both (Draco's through libdraco in
// mcgim-draco-decode, the program beside this one). Prints the table and, per mesh and target PSNR, the bytes each
// needs (or, with --json, one JSON object); writes CSV, JSON and a gnuplot PNG.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "reconstruct.h"

namespace mcgim::cli {

namespace {

namespace fs = std::filesystem;

struct CompressRow {
  std::string mesh, codec;  // codec: "mcz" or "draco"
  size_t budget = 0;        // mcz: the build's sample budget
  int bits = 0;             // mcz: bits per coordinate; draco: -qp
  size_t bytes = 0;
  double psnr = 0;           // geometry PSNR against the source
  double decode_ms = 0;      // best of the repetitions, one thread
  size_t decoded_bytes = 0;  // of decoded floats: W×H×3 (mcz) or points×3 (draco), 4 bytes each
  // mcz: the decoded MCGIM is watertight and keeps the unquantized topology (else `mcgim encode` refuses these
  // bits); draco: not measured.
  bool watertight = false;
  double decodeMBs() const { return decode_ms > 0 ? double(decoded_bytes) / 1e6 / (decode_ms / 1e3) : 0; }
};

// An .mcz budget whose build failed (its rows are skipped).
struct FailedBuild {
  std::string mesh;
  size_t budget = 0;
  std::string error;
};

// Every row of the table, and the builds that failed.
struct CompressRun {
  std::vector<CompressRow> rows;
  std::vector<FailedBuild> failed_builds;
};

template <class F>
double bestMilliseconds(int repetitions, F f) {
  double best = 1e300;
  for (int r = 0; r < repetitions; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// mcgim-draco-decode's (points, fastest milliseconds) for a .drc file; nothing when it fails.
std::optional<std::pair<size_t, double>> dracoDecodeTime(const std::string& drc, int repetitions) {
  std::error_code ec;
  const fs::path helper = fs::read_symlink("/proc/self/exe", ec).parent_path() / "mcgim-draco-decode";
  if (ec || !fs::exists(helper)) return std::nullopt;
  FILE* p = popen(("'" + helper.string() + "' '" + drc + "' " + std::to_string(repetitions)).c_str(), "r");
  if (!p) return std::nullopt;
  size_t points = 0;
  double ms = 0;
  const int read = std::fscanf(p, "%zu %lf", &points, &ms);
  if (pclose(p) != 0 || read != 2) return std::nullopt;
  return std::make_pair(points, ms);
}

double psnrOf(const Mesh& source, const std::vector<Vec3>& normals, const Mesh& approx, size_t samples) {
  CompareOptions o;
  o.samples = samples;
  return compareSurfaces(source, normals, approx, {}, o).geometry_psnr;
}

// Bytes Draco needs for `target` dB: log-linear between the two -qp settings that bracket it; 0 outside.
double dracoBytesAt(const std::vector<CompressRow>& draco, double target) {
  for (size_t k = 1; k < draco.size(); ++k) {
    const CompressRow &a = draco[k - 1], &b = draco[k];
    if ((a.psnr - target) * (b.psnr - target) > 0 || a.psnr == b.psnr) continue;
    const double t = (target - a.psnr) / (b.psnr - a.psnr);
    return std::exp(std::log(double(a.bytes)) + t * (std::log(double(b.bytes)) - std::log(double(a.bytes))));
  }
  return 0;
}

// The smallest .mcz of this mesh at `target` dB or more that keeps the topology (what `mcgim encode` writes);
// nullptr when none reaches it.
const CompressRow* smallestMczAt(const std::vector<CompressRow>& mcz, double target) {
  const CompressRow* best = nullptr;
  for (const CompressRow& r : mcz)
    if (r.watertight && r.psnr >= target && (!best || r.bytes < best->bytes)) best = &r;
  return best;
}

// Writes the gnuplot script `png`.gp plotting `csv` and runs gnuplot on it; whether `png` was written.
bool writePlot(const std::string& csv, const std::string& png, const std::vector<std::string>& meshes) {
  std::string script = "set terminal pngcairo size 1400,1000 font ',10'\nset output '" + png + "'\n";
  script += "set datafile separator ','\nset key bottom right\nset logscale x\nset grid\n";
  script += "set multiplot layout 2," + std::to_string((meshes.size() + 1) / 2) + "\n";
  for (const std::string& m : meshes) {
    script += "set title '" + m + "'\nset xlabel 'bytes'\nset ylabel 'geometry PSNR (dB)'\nset yrange [60:100]\n";
    script += "plot '" + csv + "' using (strcol(1) eq '" + m +
              "' && strcol(2) eq 'mcz' ? $5 : 1/0):6 with points pt 7 ps 0.6 title '.mcz (budgets x bits)', ";
    script += "'" + csv + "' using (strcol(1) eq '" + m +
              "' && strcol(2) eq 'draco' ? $5 : 1/0):6 with linespoints lw 2 pt 5 title 'Draco -qp 8..16'\n";
  }
  script += "unset multiplot\n";
  const std::string path = png + ".gp";
  std::ofstream(path) << script;
  return std::system(("gnuplot '" + path + "' >/dev/null 2>&1").c_str()) == 0;
}

// The options of `bench compress` (defaults: the four meshes, budgets, bits and -qp settings of the table).
struct CompressArgs {
  std::vector<std::string> meshes{"assets/horse.ply", "assets/stanford-bunny.obj", "assets/fandisk.obj",
                                  "assets/spot.obj"};
  std::vector<size_t> budgets{4096, 8192, 12288, 16384, 24576, 32768, 49152, 65536};
  std::vector<int> bits{8, 9, 10, 11, 12, 13, 14, 16};
  std::vector<int> qps{8, 9, 10, 11, 12, 13, 14, 16};
  std::vector<double> targets{70, 72.5, 75, 77.5, 80, 82.5, 85};
  size_t samples = 1000000;
  int repetitions = 15;
  bool seams = false;
  std::string out_dir = "bench-compress";
  bool json = false;  // one JSON object on stdout instead of the text
};

// Declares the options of `bench compress` on `cmd`, bound to `a`.
void addCompressOptions(CLI::App& cmd, CompressArgs& a) {
  cmd.add_option("--meshes", a.meshes, "source meshes")->capture_default_str()->delimiter(',');
  cmd.add_option("--budgets", a.budgets, "MCGIM sample budgets")->capture_default_str()->delimiter(',');
  cmd.add_option("--bits", a.bits, ".mcz bits per coordinate")->capture_default_str()->delimiter(',');
  cmd.add_option("--qp", a.qps, "Draco position quantization bits")->capture_default_str()->delimiter(',');
  cmd.add_option("--targets", a.targets, "geometry PSNRs (dB) of the summary")->capture_default_str()->delimiter(',');
  cmd.add_option("--metric-samples", a.samples, "samples per surface of each PSNR")->capture_default_str();
  cmd.add_option("--repetitions", a.repetitions, "decodes timed per file (the fastest is kept)")->capture_default_str();
  cmd.add_flag("--seams", a.seams, ".mcz files with seam prediction (encode --seams)");
  cmd.add_option("--out-dir", a.out_dir, "folder for the CSV, JSON, PNG and the Draco files")->capture_default_str();
  cmd.add_flag("--json", a.json, "print one JSON object instead of the text (keys: README, JSON output)");
}

// The table's header line.
void printCompressHeader() {
  std::printf("%-18s %-6s %7s %5s %9s %9s %10s %11s %s\n", "mesh", "codec", "budget", "bits", "bytes", "PSNR",
              "decode ms", "decode MB/s", "watertight");
}

// One line of the table, flushed.
void printCompressRow(const CompressRow& r) {
  std::printf("%-18s %-6s %7zu %5d %9zu %9.2f %10.3f %11.1f %s\n", r.mesh.c_str(), r.codec.c_str(), r.budget, r.bits,
              r.bytes, r.psnr, r.decode_ms, r.decodeMBs(), r.codec == "mcz" ? (r.watertight ? "yes" : "NO") : "-");
  std::fflush(stdout);
}

// The .mcz rows of `mesh` (named `name`, `normals` its vertex normals), appended to `run` and printed (unless
// --json): one build per --budgets (a failed build is recorded and skipped), encoded at each of --bits, decoded
// (timed), measured.
Status benchMcz(const Mesh& mesh, const std::string& name, const std::vector<Vec3>& normals, const CompressArgs& a,
                CompressRun& run) {
  const MeshStats stats = measureMesh(mesh);
  for (size_t budget : a.budgets) {
    BuildOptions options;
    options.pack.budget = budget;
    auto image = build(mesh, options);
    if (!image) {
      run.failed_builds.push_back({name, budget, image.error().message});
      if (!a.json) std::printf("%-18s mcz    %7zu: %s\n", name.c_str(), budget, image.error().message.c_str());
      continue;
    }
    for (int bits : a.bits) {
      EncodeOptions e;
      e.bits = bits;
      e.seam_prediction = a.seams;
      auto bytes = encodeMcz({*image}, e);
      if (!bytes) return bytes.error();
      Result<std::vector<GeometryImage>> decoded = decodeMcz(*bytes, name);
      CompressRow r{name, "mcz", budget, bits, bytes->size()};
      r.decode_ms = bestMilliseconds(a.repetitions, [&] { decoded = decodeMcz(*bytes, name); });
      if (!decoded) return decoded.error();
      const GeometryImage& out = decoded->front();
      r.decoded_bytes = out.size() * 12;
      r.watertight = measureWatertightness(out, stats).watertight && topologyChange(*image, out).empty();
      std::vector<uint32_t> vs;
      const Mesh approx = reconstructionMesh(out, /*weld=*/false, &vs);
      r.psnr = psnrOf(mesh, normals, approx, a.samples);
      run.rows.push_back(r);
      if (!a.json) printCompressRow(r);
    }
  }
  return okStatus();
}

// The Draco rows of `mesh` (read from `path`), appended to `rows` and printed (unless --json): draco_encoder and
// draco_decoder at each --qp (files in --out-dir), the decode timed by mcgim-draco-decode, the decoded mesh
// measured.
Status benchDraco(const Mesh& mesh, const std::string& path, const std::string& name, const std::vector<Vec3>& normals,
                  const CompressArgs& a, std::vector<CompressRow>& rows) {
  for (int qp : a.qps) {
    const std::string drc = a.out_dir + "/" + name + "-qp" + std::to_string(qp) + ".drc";
    const std::string ply = a.out_dir + "/" + name + "-qp" + std::to_string(qp) + ".ply";
    const std::string encode = "draco_encoder -i '" + path + "' -o '" + drc + "' -cl 10 -qp " + std::to_string(qp) +
                               " --skip NORMAL >/dev/null 2>&1";
    const std::string decode = "draco_decoder -i '" + drc + "' -o '" + ply + "' >/dev/null 2>&1";
    if (std::system(encode.c_str()) != 0 || std::system(decode.c_str()) != 0)
      return makeError(ErrorCode::Io, "draco_encoder/draco_decoder failed on " + path + " (install draco)");
    auto decoded = loadMesh(ply);
    if (!decoded) return decoded.error();
    auto timed = dracoDecodeTime(drc, a.repetitions);
    if (!timed) return makeError(ErrorCode::Io, drc + ": mcgim-draco-decode (beside mcgim) failed or is missing");
    CompressRow r{name, "draco", 0, qp, size_t(fs::file_size(drc))};
    r.decode_ms = timed->second;
    r.decoded_bytes = timed->first * 12;
    r.psnr = psnrOf(mesh, normals, *decoded, a.samples);
    rows.push_back(r);
    if (!a.json) printCompressRow(r);
  }
  return okStatus();
}

// One line of the summary: the bytes Draco and the smallest .mcz need for a mesh's target PSNR.
struct EqualPsnrRow {
  std::string mesh;
  double target = 0;
  double draco_bytes = 0;          // interpolated; 0 when no two -qp settings bracket the target
  std::optional<CompressRow> mcz;  // the smallest .mcz at or above the target (smallestMczAt)
  double decode_speedup = 0;       // the .mcz's decode MB/s over Draco's fastest; 0 when unmeasured
};

// Per mesh of `names` and PSNR of `targets`, the bytes Draco needs (interpolated) against the smallest .mcz at
// or above it, and the .mcz's decode speed against Draco's fastest.
std::vector<EqualPsnrRow> equalPsnrRows(const std::vector<CompressRow>& rows, const std::vector<std::string>& names,
                                        const std::vector<double>& targets) {
  std::vector<EqualPsnrRow> out;
  for (const std::string& name : names) {
    std::vector<CompressRow> mcz, draco;
    for (const CompressRow& r : rows)
      if (r.mesh == name) (r.codec == "mcz" ? mcz : draco).push_back(r);
    double draco_mbs = 0;
    for (const CompressRow& r : draco) draco_mbs = std::max(draco_mbs, r.decodeMBs());
    for (double target : targets) {
      EqualPsnrRow e{name, target, dracoBytesAt(draco, target)};
      if (const CompressRow* m = smallestMczAt(mcz, target)) {
        e.mcz = *m;
        e.decode_speedup = draco_mbs > 0 ? m->decodeMBs() / draco_mbs : 0.0;
      }
      out.push_back(std::move(e));
    }
  }
  return out;
}

// The summary's text: a line per EqualPsnrRow, "-" for a figure it lacks.
void printEqualPsnrSummary(const std::vector<EqualPsnrRow>& summary) {
  std::printf(
      "\nbytes at equal geometry PSNR (Draco interpolated log-linearly between -qp settings; .mcz the "
      "smallest file at or above the target)\n");
  std::printf("%-18s %7s %9s %12s %9s %7s %11s %14s\n", "mesh", "PSNR", "Draco B", ".mcz B", "ratio", "budget", "bits",
              "decode speedup");
  for (const EqualPsnrRow& e : summary) {
    const double d = e.draco_bytes;
    if (d <= 0 || !e.mcz) {
      std::printf("%-18s %7.1f %9s %12s\n", e.mesh.c_str(), e.target, d > 0 ? std::to_string(size_t(d)).c_str() : "-",
                  e.mcz ? std::to_string(e.mcz->bytes).c_str() : "-");
      continue;
    }
    const CompressRow& m = *e.mcz;
    std::printf("%-18s %7.1f %9.0f %12zu %9.2f %7zu %11d %13.1fx\n", e.mesh.c_str(), e.target, d, m.bytes,
                double(m.bytes) / d, m.budget, m.bits, e.decode_speedup);
  }
}

// A row of the table as JSON (the JSON file's and --json's `rows`).
nlohmann::json compressRowJson(const CompressRow& r) {
  const bool mcz = r.codec == "mcz";
  return {{"mesh", r.mesh},
          {"codec", r.codec},
          {"budget", mcz ? nlohmann::json(r.budget) : nlohmann::json()},
          {"bits", r.bits},
          {"bytes", r.bytes},
          {"geometry_psnr_db", finiteOrNull(r.psnr)},
          {"decode_ms", r.decode_ms},
          {"decode_mb_per_s", r.decodeMBs()},
          {"decoded_bytes", r.decoded_bytes},
          {"watertight", mcz ? nlohmann::json(r.watertight) : nlohmann::json()}};
}

// A summary line as JSON: null for what it lacks.
nlohmann::json equalPsnrJson(const EqualPsnrRow& e) {
  nlohmann::json j = {{"mesh", e.mesh},       {"target_psnr_db", e.target}, {"draco_bytes", nullptr},
                      {"mcz_bytes", nullptr}, {"mcz_per_draco", nullptr},   {"mcz_budget", nullptr},
                      {"mcz_bits", nullptr},  {"decode_speedup", nullptr}};
  if (e.draco_bytes > 0) j["draco_bytes"] = e.draco_bytes;
  if (e.mcz) {
    j["mcz_bytes"] = e.mcz->bytes;
    j["mcz_budget"] = e.mcz->budget;
    j["mcz_bits"] = e.mcz->bits;
    if (e.decode_speedup > 0) j["decode_speedup"] = e.decode_speedup;
    if (e.draco_bytes > 0) j["mcz_per_draco"] = double(e.mcz->bytes) / e.draco_bytes;
  }
  return j;
}

// Every row to the CSV file `csv`, and `json_rows` (their compressRowJson) to the JSON file `json`.
void writeCompressRows(const std::vector<CompressRow>& rows, const nlohmann::json& json_rows, const std::string& csv,
                       const std::string& json) {
  std::ofstream c(csv);
  c << "mesh,codec,budget,bits,bytes,psnr,decode_ms,decode_mbs,watertight\n";
  for (const CompressRow& r : rows)
    c << r.mesh << ',' << r.codec << ',' << r.budget << ',' << r.bits << ',' << r.bytes << ',' << r.psnr << ','
      << r.decode_ms << ',' << r.decodeMBs() << ',' << r.watertight << '\n';
  std::ofstream(json) << json_rows.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

// `mcgim bench compress --json`'s object: the settings, `rows`, `failed_builds`, `equal_psnr`, and the keys of
// `files` (the files written).
nlohmann::json compressBenchJson(const CompressArgs& a, const CompressRun& run, const nlohmann::json& rows,
                                 const std::vector<EqualPsnrRow>& summary, const nlohmann::json& files) {
  nlohmann::json failed = nlohmann::json::array(), equal = nlohmann::json::array();
  for (const FailedBuild& f : run.failed_builds)
    failed.push_back({{"mesh", f.mesh}, {"budget", f.budget}, {"error", f.error}});
  for (const EqualPsnrRow& e : summary) equal.push_back(equalPsnrJson(e));
  nlohmann::json out = {{"meshes", a.meshes},
                        {"budgets", a.budgets},
                        {"bits", a.bits},
                        {"qp", a.qps},
                        {"targets_psnr_db", a.targets},
                        {"metric_samples", a.samples},
                        {"repetitions", a.repetitions},
                        {"seams", a.seams},
                        {"rows", rows},
                        {"failed_builds", failed},
                        {"equal_psnr", equal},
                        {"out_dir", a.out_dir}};
  out.update(files);
  return out;
}

// `mcgim bench compress`: the table of every mesh, the summary, the CSV, JSON and plot, the text or (--json) the
// JSON object; an exit code.
int runCompressBench(const CompressArgs& a) {
  // As in mcgim-draco-decode: freed memory stays in the process, for both decoders alike.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec) return fail(makeError(ErrorCode::Io, a.out_dir + ": " + ec.message()));
  CompressRun run;
  std::vector<std::string> names;
  if (!a.json) printCompressHeader();
  for (const std::string& path : a.meshes) {
    auto mesh = loadMesh(path);
    if (!mesh) return fail(mesh.error());
    const std::string name = fs::path(path).stem().string();
    names.push_back(name);
    const std::vector<Vec3> normals = vertexNormals(*mesh);
    if (Status s = benchMcz(*mesh, name, normals, a, run); !s) return fail(s.error());
    if (Status s = benchDraco(*mesh, path, name, normals, a, run.rows); !s) return fail(s.error());
  }
  const std::vector<EqualPsnrRow> summary = equalPsnrRows(run.rows, names, a.targets);
  nlohmann::json rows = nlohmann::json::array();
  for (const CompressRow& r : run.rows) rows.push_back(compressRowJson(r));
  const std::string csv = a.out_dir + "/compress.csv", json_path = a.out_dir + "/compress.json";
  const std::string png = a.out_dir + "/compress.png";
  writeCompressRows(run.rows, rows, csv, json_path);
  const bool plotted = writePlot(csv, png, names);
  if (a.json) {
    const nlohmann::json files = {{"csv_file", csv},
                                  {"json_file", json_path},
                                  {"png_file", plotted ? nlohmann::json(png) : nlohmann::json()},
                                  {"plot_script", png + ".gp"}};
    printJson(compressBenchJson(a, run, rows, summary, files));
    return 0;
  }
  printEqualPsnrSummary(summary);
  std::printf("wrote %s and %s\n", csv.c_str(), json_path.c_str());
  if (plotted)
    std::printf("wrote %s\n", png.c_str());
  else
    std::printf("gnuplot failed or is missing: no %s (script %s.gp)\n", png.c_str(), png.c_str());
  return 0;
}

}  // namespace

void addCompressBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand("compress", ".mcz bytes and decode speed against geometry PSNR, beside Draco");
  auto a = std::make_shared<CompressArgs>();
  addCompressOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runCompressBench(*a); }; });
}

}  // namespace mcgim::cli
