// Frame time of the viewer: the horse MCGIM (tests/golden/horse_mcgim.exr, 64K-sample
// budget) against its source mesh drawn as an ordinary indexed mesh, in a 1280×720 window with the overlay,
// vsync off. Needs an X display (run under `xvfb-run -a`); on lavapipe set VK_DRIVER_FILES to lvp_icd.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "viewer.h"

namespace {

void runFrames(benchmark::State& state, bool draw_source) {
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) {
    state.SkipWithError("no DISPLAY: run under xvfb-run -a");
    return;
  }
  mcgim::ViewerOptions o;
  o.file = std::string(MCGIM_ASSETS_DIR) + "/../tests/golden/horse_mcgim.exr";
  o.frames = int(state.range(0));
  o.width = 1280;
  o.height = 720;
  o.vsync = false;
  o.psnr_samples = 0;  // no background PSNR competing for the CPU while timing
  o.draw_source = draw_source;
  mcgim::ViewerReport last;
  for (auto _ : state) {
    auto report = mcgim::runViewer(o);
    if (!report) {
      state.SkipWithError(report.error().message.c_str());
      return;
    }
    last = *report;
  }
  state.counters["frame_ms_mean"] = last.mean_frame_ms;
  state.counters["frame_ms_median"] = last.median_frame_ms;
  state.counters["triangles"] = double(last.triangles);
  state.SetLabel(last.device);
}

void BM_ViewerFrameMcgim(benchmark::State& state) { runFrames(state, false); }
void BM_ViewerFrameSourceMesh(benchmark::State& state) { runFrames(state, true); }

BENCHMARK(BM_ViewerFrameMcgim)->Arg(200)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ViewerFrameSourceMesh)->Arg(200)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
