// mcgim compare REFERENCE APPROX: geometry and normal PSNR (metrics.h definitions).
#include <cstdio>

#include "cli.h"
#include "json_report.h"
#include "metrics.h"

namespace mcgim::cli {

void printDistanceReport(const DistanceReport& d) {
  std::printf("samples            %zu per surface\nbbox diagonal      %g\n", d.samples, d.diagonal);
  std::printf("rms distance       ref->approx %.6g, approx->ref %.6g\n", d.rms_ref_to_approx, d.rms_approx_to_ref);
  std::printf("max distance       ref->approx %.6g, approx->ref %.6g\n", d.max_ref_to_approx, d.max_approx_to_ref);
  std::printf("normal rms         ref->approx %.6g, approx->ref %.6g\n", d.normal_rms_ref_to_approx,
              d.normal_rms_approx_to_ref);
  std::printf("shading normal rms ref->approx %.6g, approx->ref %.6g\n", d.shading_normal_rms_ref_to_approx,
              d.shading_normal_rms_approx_to_ref);
  std::printf("orientation        %zu of %zu components of APPROX flipped to agree with REFERENCE\n",
              d.flipped_components, d.components);
  std::printf("geometry PSNR      %.2f dB\nnormal PSNR        %.2f dB (MeshDistance)\n", d.geometry_psnr,
              d.normal_psnr);
  std::printf("shading normal     %.2f dB (renormalized, the worse direction)\n", d.shading_normal_psnr);
}

void addCompare(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("compare", "geometry and normal PSNR of APPROX against REFERENCE");
  struct Args {
    std::string reference, approx;
    CompareOptions options;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("REFERENCE", a->reference, "reference mesh (or MCGIM)")->required();
  cmd->add_option("APPROX", a->approx, "MCGIM (.exr) or mesh")->required();
  cmd->add_option("--samples", a->options.samples, "area-uniform samples on each surface")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1000), size_t(1) << 30));
  cmd->add_option("--seed", a->options.seed, "random seed of the sampling")->capture_default_str();
  cmd->add_flag("--json", a->json, "print one JSON object instead of the text (keys: README, JSON output)");
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      auto ref = loadSurface(a->reference);
      if (!ref) return fail(ref.error());
      auto approx = loadSurface(a->approx);
      if (!approx) return fail(approx.error());
      DistanceReport d = compareSurfaces(ref->mesh, ref->normals, approx->mesh, approx->normals, a->options);
      if (a->json) {
        nlohmann::json out = toJson(d);
        out["reference"] = a->reference;
        out["approx"] = a->approx;
        printJson(out);
      } else {
        printDistanceReport(d);
      }
      return 0;
    };
  });
}

}  // namespace mcgim::cli
