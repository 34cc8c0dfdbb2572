// mcgim encode MCGIM -o OUT.mcz and mcgim decode IN.mcz -o OUT.exr: the compact file format (mcz.h).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "mcgim_file.h"
#include "mcz.h"
#include "mcz_bits.h"

namespace mcgim::cli {

void addMczOptions(CLI::App& app, MczArgs& a) {
  app.add_option("--bits", a.bits,
                 "code bits per coordinate of a .mcz output (default: the fewest within --max-loss of the "
                 "unquantized geometry PSNR)")
      ->check(CLI::Range(1, kMaxQuantizationBits));
  app.add_option("--max-loss", a.bits_options.max_loss_db, "geometry PSNR (dB) the quantization may cost")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--seams", a.encode.seam_prediction,
               "predict chart boundary samples by their zippered twins (smaller files, slower decoding)");
  app.add_option("--zstd-level", a.encode.zstd_level, "zstd compression level of the streams (1-22)")
      ->capture_default_str()
      ->check(CLI::Range(1, 22));
}

Result<EncodeOptions> chooseMczOptions(const MczArgs& a, const GeometryImage& image, const Mesh* reference,
                                       const std::string& name, std::FILE* log) {
  EncodeOptions options = a.encode;
  bool topology_checked = false;
  if (a.bits) {
    options.bits = *a.bits;
  } else if (image.quantization) {
    options.bits = image.quantization->bits;  // its own codes, losslessly
  } else {
    if (!reference)
      return makeError(ErrorCode::BadUsage,
                       name + ": no source mesh to choose the bits against (give --bits or --reference)");
    BitsReport r = chooseBits(*reference, image, a.bits_options);
    if (log) {
      std::fprintf(log, "unquantized PSNR   %.2f dB\nbits tried        ", r.unquantized_psnr);
      for (const BitsTry& t : r.tried)
        std::fprintf(log, " %d: %.2f dB%s", t.bits, t.geometry_psnr, t.topology_kept ? "" : " (topology changed)");
      std::fprintf(log, "\nbits               %d (the fewest within %.2f dB that keep the topology)\n", r.bits,
                   a.bits_options.max_loss_db);
    }
    options.bits = r.bits;
    topology_checked = std::any_of(r.tried.begin(), r.tried.end(),
                                   [&](const BitsTry& t) { return t.bits == r.bits && t.topology_kept; });
  }
  if (!topology_checked && (!image.quantization || image.quantization->bits != options.bits)) {
    const PositionQuantization q = quantizationFor(image, options.bits);
    if (std::string change = topologyChange(image, quantizePositions(image, q)); !change.empty())
      return makeError(ErrorCode::BadInput, name + ": " + std::to_string(options.bits) +
                                                " bits change the reconstruction's topology (" + change +
                                                "): distinct samples closer than a step share a code; use more bits");
  }
  return options;
}

Status writeMczReporting(const std::vector<GeometryImage>& levels, const std::string& output,
                         const EncodeOptions& options, std::FILE* log) {
  std::vector<GeometryImage> quantized;
  for (const GeometryImage& level : levels)
    quantized.push_back(level.quantization && level.quantization->bits == options.bits
                            ? level
                            : quantizePositions(level, quantizationFor(level, options.bits)));
  auto bytes = encodeMcz(quantized, options);
  if (!bytes) return makeError(bytes.error().code, output + ": " + bytes.error().message);
  if (auto s = writeFileAtomically(output, *bytes); !s) return s;
  if (!log) return okStatus();
  size_t defined = 0;
  for (const GeometryImage& level : levels) defined += countDefined(level);
  std::fprintf(log, "encoded            %zu bytes, %zu level%s, %d bits per coordinate, %.2f bits per defined sample\n",
               bytes->size(), levels.size(), levels.size() == 1 ? "" : "s", options.bits,
               defined ? 8.0 * double(bytes->size()) / double(defined) : 0.0);
  return okStatus();
}

void addEncode(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("encode", "write an MCGIM as a compact .mcz file (quantized, predicted, zstd)");
  struct Args {
    std::string input, output, reference;
    MczArgs mcz;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MCGIM", a->input, "MCGIM file (.exr or .mcz)")->required();
  cmd->add_option("-o,--output", a->output, "output (.mcz)")->required();
  cmd->add_option("--reference", a->reference,
                  "source mesh the default bits are measured against (default: the MCGIM's recorded source)");
  cmd->add_option("--metric-samples", a->mcz.bits_options.samples, "samples per surface of each PSNR measurement")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1000), size_t(1) << 30));
  addMczOptions(*cmd, a->mcz);
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (!isMczPath(a->output))
        return fail(makeError(ErrorCode::BadUsage, a->output + ": the output must be a .mcz file"));
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      auto levels = readMcgimLevels(a->input);
      if (!levels) return fail(levels.error());
      const GeometryImage* image = &levels->front();
      std::optional<Mesh> reference;
      const bool measure = !a->mcz.bits && !image->quantization;
      if (measure) {
        std::string path = a->reference;
        if (path.empty() && !image->source.empty() && std::filesystem::exists(image->source)) path = image->source;
        if (!path.empty()) {
          auto mesh = loadMesh(path);
          if (!mesh) return fail(mesh.error());
          reference = std::move(*mesh);
        }
      }
      auto options = chooseMczOptions(a->mcz, *image, reference ? &*reference : nullptr, a->input);
      if (!options) return fail(options.error());
      if (auto s = writeMczReporting(*levels, a->output, *options); !s) return fail(s.error());
      std::printf("wrote %s\n", a->output.c_str());
      return 0;
    };
  });
}

void addDecode(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("decode", "write a .mcz file as an OpenEXR MCGIM (its dequantized positions)");
  struct Args {
    std::string input, output;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MCZ", a->input, "compact MCGIM (.mcz)")->required();
  cmd->add_option("-o,--output", a->output, "output MCGIM (.exr)")->required();
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (!isMcgimPath(a->output) || isMczPath(a->output))
        return fail(makeError(ErrorCode::BadUsage, a->output + ": the output must be an .exr file"));
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      auto levels = readMcgimLevels(a->input);
      if (!levels) return fail(levels.error());
      if (auto s = writeMcgimLevels(*levels, a->output); !s) return fail(s.error());
      std::printf("wrote %s\n", a->output.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
