// mcgim table1: the paper's Table 1 reproduced on the horse (and any other meshes), our figures beside the
// paper's. Equal memory cost: 25 charts within the 257×257 GIM's 66,049 samples. Equal rendering cost: the
// largest budget whose MCGIM has at most the GIM's 66,049 defined samples.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli.h"
#include "metrics.h"
#include "reconstruct.h"

namespace mcgim::cli {

namespace {

constexpr size_t kGimSamples = 257 * 257;

struct Row {
  std::string mesh, setting;
  size_t charts = 0;
  double stretch = 0, packing = 0;
  int width = 0, height = 0;
  size_t defined = 0, unique = 0;
  double geometry_psnr = 0, normal_psnr = 0, seconds = 0;
  bool watertight = false;
};

Result<Row> measure(const Mesh& mesh, const std::string& name, const std::string& setting, const BuildOptions& o,
                    size_t samples) {
  BuildReport report;
  auto t0 = std::chrono::steady_clock::now();
  auto image = build(mesh, o, nullProgress(), &report);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!image) return image.error();
  Row r;
  r.mesh = name;
  r.setting = setting;
  r.charts = report.chartify.charts;
  r.stretch = report.stretch_efficiency;
  r.packing = report.reconstruction.packing_efficiency;
  r.width = image->width;
  r.height = image->height;
  r.defined = report.reconstruction.defined_samples;
  r.unique = report.reconstruction.unique_vertices;
  r.seconds = seconds;
  r.watertight = measureWatertightness(*image, measureMesh(mesh)).watertight;
  DistanceReport d = compareWithMcgim(mesh, *image, samples);
  r.geometry_psnr = d.geometry_psnr;
  r.normal_psnr = d.normal_psnr;
  return r;
}

void printRow(const Row& r, const char* paper) {
  std::printf("%-10s %-16s %6zu %8.1f%% %8.1f%% %5dx%-5d %8d %8zu %8zu %7.1f %7.1f %4s %7.1f   %s\n", r.mesh.c_str(),
              r.setting.c_str(), r.charts, 100 * r.stretch, 100 * r.packing, r.width, r.height, r.width * r.height,
              r.defined, r.unique, r.geometry_psnr, r.normal_psnr, r.watertight ? "yes" : "NO", r.seconds, paper);
}

// 49203 → "49,203".
std::string thousands(size_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

// "86.8 dB"; "∞" for an exact match.
std::string decibels(double db) {
  if (std::isinf(db)) return "∞";
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f dB", db);
  return text;
}

std::string csvTable(const std::vector<Row>& rows) {
  std::ostringstream f;
  f << "mesh,setting,charts,stretch_efficiency,packing_efficiency,width,height,area,defined,unique,geometry_psnr,"
       "normal_psnr,watertight,seconds\n";
  for (const auto& r : rows)
    f << r.mesh << ',' << r.setting << ',' << r.charts << ',' << r.stretch << ',' << r.packing << ',' << r.width << ','
      << r.height << ',' << r.width * r.height << ',' << r.defined << ',' << r.unique << ',' << r.geometry_psnr << ','
      << r.normal_psnr << ',' << r.watertight << ',' << r.seconds << '\n';
  return f.str();
}

// The rows as a Markdown table; a horse's rows are followed by the paper's MCGIM row (its Table 1).
std::string markdownTable(const std::vector<Row>& rows) {
  std::string t =
      "| mesh | setting | charts | stretch | packing | dimensions | defined | unique | geometry PSNR | normal PSNR | "
      "watertight | time |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char line[512];
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    std::snprintf(line, sizeof(line), "| %s | %s | %zu | %.1f%% | %.1f%% | %d×%d | %s | %s | %s | %s | %s | %.1f s |\n",
                  r.mesh.c_str(), r.setting.c_str(), r.charts, 100 * r.stretch, 100 * r.packing, r.width, r.height,
                  thousands(r.defined).c_str(), thousands(r.unique).c_str(), decibels(r.geometry_psnr).c_str(),
                  decibels(r.normal_psnr).c_str(), r.watertight ? "yes" : "**no**", r.seconds);
    t += line;
    if (r.mesh == "horse" && (i + 1 == rows.size() || rows[i + 1].mesh != "horse"))
      t += "| horse | the paper's MCGIM | 25 | 99.2% | 75.6% | 281×228 | 48,389 | 41,857 | 84.6 dB | 30.8 dB | yes | "
           "1–2 hours |\n";
  }
  return t;
}

}  // namespace

void addTable1(CLI::App& app, Handler& handler) {
  auto* cmd =
      app.add_subcommand("table1", "reproduce the paper's Table 1 (horse) and the same figures for other meshes");
  struct Args {
    std::vector<std::string> meshes;
    std::string csv, markdown;
    size_t samples = 1000000;
    BuildOptions options;
  };
  auto a = std::make_shared<Args>();
  a->options.chartify.charts = 25;
  cmd->add_option("MESHES", a->meshes, "meshes (default: assets/horse.ply)");
  cmd->add_option("--csv", a->csv, "also write the table as CSV");
  cmd->add_option("--markdown", a->markdown, "also write the table as Markdown (with the paper's row for the horse)");
  cmd->add_option("--metric-samples", a->samples, "samples per surface for PSNR")->capture_default_str();
  addBuildOptions(*cmd, a->options);
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (a->meshes.empty()) a->meshes.push_back("assets/horse.ply");
      for (const std::string& out : {a->csv, a->markdown})
        if (!out.empty())
          if (Status st = checkOutputPath(out, a->meshes); !st) return fail(st.error());
      std::printf("%-10s %-16s %6s %9s %9s %11s %8s %8s %8s %7s %7s %4s %7s   %s\n", "mesh", "setting", "charts",
                  "stretch", "packing", "dimensions", "area", "defined", "unique", "geomdB", "normdB", "wt", "sec",
                  "paper (horse)");
      std::vector<Row> rows;
      for (const auto& path : a->meshes) {
        auto mesh = loadMesh(path);
        if (!mesh) return fail(mesh.error());
        std::string name = std::filesystem::path(path).stem().string();
        bool horse = name == "horse";
        BuildOptions o = a->options;
        o.pack.budget = kGimSamples;
        auto mem = measure(*mesh, name, "equal memory", o, a->samples);
        if (!mem) return fail(mem.error());
        printRow(*mem, horse ? "25 charts 99.2% 75.6% 281x228 64,068 48,389 41,857 84.6 30.8" : "");
        rows.push_back(*mem);
        // Equal rendering cost: scale the budget so the defined samples approach the GIM's, from below.
        Row best = *mem;
        double budget = double(kGimSamples) * double(kGimSamples) / double(std::max<size_t>(mem->defined, 1));
        for (int attempt = 0; attempt < 4; ++attempt) {
          o.pack.budget = size_t(budget);
          auto r = measure(*mesh, name, "equal rendering", o, a->samples);
          if (!r) return fail(r.error());
          if (r->defined <= kGimSamples && r->defined > best.defined) best = *r;
          budget *=
              double(kGimSamples) / double(std::max<size_t>(r->defined, 1)) * (r->defined > kGimSamples ? 0.995 : 1.0);
        }
        best.setting = "equal rendering";
        printRow(best, horse ? "unique 55,329, 85.3, 30.6" : "");
        rows.push_back(best);
      }
      if (!a->csv.empty())
        if (Status st = writeFileAtomically(a->csv, csvTable(rows)); !st) return fail(st.error());
      if (!a->markdown.empty())
        if (Status st = writeFileAtomically(a->markdown, markdownTable(rows)); !st) return fail(st.error());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
