// mcgim bench compress: bytes against geometry PSNR to the source mesh for .mcz files (several budgets and bit
// depths) beside Draco (draco_encoder -cl 10 -qp Q --skip NORMAL on the source, decoded by draco_decoder,
// measured by the same metrics), and single-thread decode speed of both (Draco's through libdraco in
// mcgim-draco-decode, the program beside this one). Prints the table and, per mesh and target PSNR, the bytes each
// needs; writes CSV, JSON and a gnuplot PNG.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.h"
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

void writePlot(const std::string& csv, const std::string& png, const std::vector<std::string>& meshes) {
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
  if (std::system(("gnuplot '" + path + "' 2>/dev/null").c_str()) == 0)
    std::printf("wrote %s\n", png.c_str());
  else
    std::printf("gnuplot failed or is missing: no %s (script %s)\n", png.c_str(), path.c_str());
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

// The .mcz rows of `mesh` (named `name`, `normals` its vertex normals), printed and appended to `rows`: one build
// per --budgets (a failed build is printed and skipped), encoded at each of --bits, decoded (timed), measured.
Status benchMcz(const Mesh& mesh, const std::string& name, const std::vector<Vec3>& normals, const CompressArgs& a,
                std::vector<CompressRow>& rows) {
  const MeshStats stats = measureMesh(mesh);
  for (size_t budget : a.budgets) {
    BuildOptions options;
    options.pack.budget = budget;
    auto image = build(mesh, options);
    if (!image) {
      std::printf("%-18s mcz    %7zu: %s\n", name.c_str(), budget, image.error().message.c_str());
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
      rows.push_back(r);
      printCompressRow(r);
    }
  }
  return okStatus();
}

// The Draco rows of `mesh` (read from `path`), printed and appended to `rows`: draco_encoder and draco_decoder at
// each --qp (files in --out-dir), the decode timed by mcgim-draco-decode, the decoded mesh measured.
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
    printCompressRow(r);
  }
  return okStatus();
}

// The summary: per mesh of `names` and PSNR of `targets`, the bytes Draco needs (interpolated) against the
// smallest .mcz at or above it, and the .mcz's decode speed against Draco's fastest.
void printEqualPsnrSummary(const std::vector<CompressRow>& rows, const std::vector<std::string>& names,
                           const std::vector<double>& targets) {
  std::printf(
      "\nbytes at equal geometry PSNR (Draco interpolated log-linearly between -qp settings; .mcz the "
      "smallest file at or above the target)\n");
  std::printf("%-18s %7s %9s %12s %9s %7s %11s %14s\n", "mesh", "PSNR", "Draco B", ".mcz B", "ratio", "budget", "bits",
              "decode speedup");
  for (const std::string& name : names) {
    std::vector<CompressRow> mcz, draco;
    for (const CompressRow& r : rows) (r.codec == "mcz" ? mcz : draco).push_back(r);
    auto keep = [&](std::vector<CompressRow>& v) {
      v.erase(std::remove_if(v.begin(), v.end(), [&](const CompressRow& r) { return r.mesh != name; }), v.end());
    };
    keep(mcz);
    keep(draco);
    double draco_mbs = 0;
    for (const CompressRow& r : draco) draco_mbs = std::max(draco_mbs, r.decodeMBs());
    for (double target : targets) {
      const double d = dracoBytesAt(draco, target);
      const CompressRow* m = smallestMczAt(mcz, target);
      if (d <= 0 || !m) {
        std::printf("%-18s %7.1f %9s %12s\n", name.c_str(), target, d > 0 ? std::to_string(size_t(d)).c_str() : "-",
                    m ? std::to_string(m->bytes).c_str() : "-");
        continue;
      }
      std::printf("%-18s %7.1f %9.0f %12zu %9.2f %7zu %11d %13.1fx\n", name.c_str(), target, d, m->bytes,
                  double(m->bytes) / d, m->budget, m->bits, draco_mbs > 0 ? m->decodeMBs() / draco_mbs : 0.0);
    }
  }
}

// Every row to the CSV file `csv` and the JSON file `json`.
void writeCompressRows(const std::vector<CompressRow>& rows, const std::string& csv, const std::string& json) {
  std::ofstream c(csv), j(json);
  c << "mesh,codec,budget,bits,bytes,psnr,decode_ms,decode_mbs,watertight\n";
  j << "[\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const CompressRow& r = rows[i];
    c << r.mesh << ',' << r.codec << ',' << r.budget << ',' << r.bits << ',' << r.bytes << ',' << r.psnr << ','
      << r.decode_ms << ',' << r.decodeMBs() << ',' << r.watertight << '\n';
    j << "  {\"mesh\": \"" << r.mesh << "\", \"codec\": \"" << r.codec << "\", \"budget\": " << r.budget
      << ", \"bits\": " << r.bits << ", \"bytes\": " << r.bytes << ", \"psnr\": " << r.psnr
      << ", \"decode_ms\": " << r.decode_ms << ", \"decode_mbs\": " << r.decodeMBs()
      << ", \"watertight\": " << (r.watertight ? "true" : "false") << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  j << "]\n";
}

// `mcgim bench compress`: the table of every mesh, the summary, the CSV, JSON and plot; an exit code.
int runCompressBench(const CompressArgs& a) {
  // As in mcgim-draco-decode: freed memory stays in the process, for both decoders alike.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec) return fail(makeError(ErrorCode::Io, a.out_dir + ": " + ec.message()));
  std::vector<CompressRow> rows;
  std::vector<std::string> names;
  printCompressHeader();
  for (const std::string& path : a.meshes) {
    auto mesh = loadMesh(path);
    if (!mesh) return fail(mesh.error());
    const std::string name = fs::path(path).stem().string();
    names.push_back(name);
    const std::vector<Vec3> normals = vertexNormals(*mesh);
    if (Status s = benchMcz(*mesh, name, normals, a, rows); !s) return fail(s.error());
    if (Status s = benchDraco(*mesh, path, name, normals, a, rows); !s) return fail(s.error());
  }
  printEqualPsnrSummary(rows, names, a.targets);
  const std::string csv = a.out_dir + "/compress.csv", json = a.out_dir + "/compress.json";
  writeCompressRows(rows, csv, json);
  std::printf("wrote %s and %s\n", csv.c_str(), json.c_str());
  writePlot(csv, a.out_dir + "/compress.png", names);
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
