// GPU-free parts of the viewer (testable without a window): the statistics and chart table of the overlay,
// the RGBA picture of the 2D geometry-image view, sample lookup under the cursor, and the orbit camera.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "camera.h"
#include "geometry_image.h"
#include "parametrize.h"
#include "reconstruct.h"

namespace mcgim::viewer {

// The colour of chart `chart` in the engine's charts mode (mirrors chartColor() in shaders/mesh.frag: hue
// fract(chart % 4096 · 0.6180339887), saturation 0.6, value 0.95), rgb in [0, 1].
std::array<float, 3> chartColor(uint32_t chart);

struct ChartRow {
  uint32_t id = 0;
  size_t samples = 0;   // defined samples of the chart
  double area = 0;      // surface area of the chart's §3 triangles (world units²)
  double stretch = -1;  // L2 stretch of its parametrization (Atlas), -1 when not known (an .exr)
};

struct ModelStats {
  int width = 0, height = 0;
  uint32_t charts = 0;
  size_t defined_samples = 0, unique_samples = 0, triangles = 0;
  double packing_efficiency = 0;   // defined / (width·height)
  double stretch_efficiency = -1;  // from the build (Atlas), -1 when not known
};

// Statistics of `image` (measureReconstruction) and one row per chart id < chart_count, in id order.
// `atlas` (optional) gives per-chart stretch and the stretch efficiency; its charts are indexed by chart id.
ModelStats modelStats(const GeometryImage& image, const Atlas* atlas);
std::vector<ChartRow> chartTable(const GeometryImage& image, const Reconstruction& reconstruction, const Atlas* atlas);

// RGBA8 picture of the grid, width×height, texel (x, y) = sample (x, y): chart colours, undefined samples
// dark. With `selected` a chart id, that chart keeps its colour brightened and the others are dimmed.
constexpr uint32_t kNoChart = 0xFFFFFFFFu;
std::vector<uint8_t> geometryImagePicture(const GeometryImage& image, uint32_t selected = kNoChart);

// The sample under normalized coordinates (u, v) in [0, 1)² of the 2D view, or -1 outside.
long sampleAt(const GeometryImage& image, double u, double v);

// Orbit camera driven like MeshLab/Blender: drag to orbit about the target, pan moves the target in the view
// plane, the wheel scales the distance. Angles in degrees; yaw about +Y (0: eye on +Z), pitch clamped ±89.
struct OrbitCamera {
  Vec3 target;
  double yaw_deg = 30, pitch_deg = 20, distance = 1, fov_deg = 40;
  double radius = 0.5;       // of the framed model's bounding sphere (sets near/far planes)
  UpAxis up = UpAxis::PosY;  // yaw turns about it (CameraOptions::up)
};
// Frames `box` like frameBox(box, aspect, options).
OrbitCamera frameOrbit(const Box3& box, double aspect, const CameraOptions& options = {});
Camera toCamera(const OrbitCamera& orbit, double aspect);
// Mouse deltas in pixels; `height` is the viewport height (pan keeps the target's point under the cursor).
void orbitBy(OrbitCamera& orbit, double dx, double dy, double degrees_per_pixel = 0.4);
void panBy(OrbitCamera& orbit, double dx, double dy, double height);
void zoomBy(OrbitCamera& orbit, double wheel_steps);  // one step: ×0.9 (in) or ×1/0.9 (out)

}  // namespace mcgim::viewer
