#include "viewer_model.h"

#include <algorithm>
#include <cmath>

namespace mcgim::viewer {

namespace {
constexpr double kPi = 3.14159265358979323846;
double fract(double x) { return x - std::floor(x); }
}  // namespace

std::array<float, 3> chartColor(uint32_t chart) {
  // hsv() of mesh.frag, in float like the shader.
  const float h = float(fract(double(float(chart % 4096u) * 0.6180339887f)));
  const float s = 0.6f, v = 0.95f;
  std::array<float, 3> rgb{};
  const float offsets[3] = {0.0f, 4.0f, 2.0f};
  for (int i = 0; i < 3; ++i) {
    float k = std::fmod(h * 6.0f + offsets[i], 6.0f);
    k = std::clamp(std::abs(k - 3.0f) - 1.0f, 0.0f, 1.0f);
    rgb[i] = v * (1.0f + (k - 1.0f) * s);
  }
  return rgb;
}

ModelStats modelStats(const GeometryImage& image, const Atlas* atlas) {
  ReconstructionStats r = measureReconstruction(image);
  ModelStats s;
  s.width = image.width;
  s.height = image.height;
  s.charts = image.chart_count;
  s.defined_samples = r.defined_samples;
  s.unique_samples = r.unique_vertices;
  s.triangles = r.triangles;
  s.packing_efficiency = r.packing_efficiency;
  if (atlas) s.stretch_efficiency = atlas->stretch_efficiency;
  return s;
}

std::vector<ChartRow> chartTable(const GeometryImage& image, const Reconstruction& reconstruction, const Atlas* atlas) {
  std::vector<ChartRow> rows(image.chart_count);
  for (uint32_t c = 0; c < image.chart_count; ++c) {
    rows[c].id = c;
    if (atlas && c < atlas->charts.size()) rows[c].stretch = atlas->charts[c].l2_stretch;
  }
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i) && image.chart[i] < image.chart_count) ++rows[image.chart[i]].samples;
  auto point = [&](uint32_t i) {
    const Float3& p = image.position[i];
    return Vec3{p[0], p[1], p[2]};
  };
  // Charts are separated by undefined samples (§4.3 gutter), so a §3 triangle lies in its first corner's chart.
  for (const Face& t : reconstruction.triangles) {
    uint32_t c = image.chart[t[0]];
    if (c >= image.chart_count) continue;
    Vec3 a = point(t[0]);
    rows[c].area += 0.5 * length(cross(point(t[1]) - a, point(t[2]) - a));
  }
  return rows;
}

std::vector<uint8_t> geometryImagePicture(const GeometryImage& image, uint32_t selected) {
  std::vector<uint8_t> rgba(image.size() * 4);
  for (size_t i = 0; i < image.size(); ++i) {
    uint8_t* px = &rgba[i * 4];
    px[3] = 255;
    if (!image.defined(i)) {
      px[0] = px[1] = px[2] = 18;
      continue;
    }
    std::array<float, 3> c = chartColor(image.chart[i]);
    float gain = 1.0f;
    if (selected != kNoChart) gain = image.chart[i] == selected ? 1.0f : 0.35f;
    for (int k = 0; k < 3; ++k) {
      float v = c[k] * gain;
      if (selected != kNoChart && image.chart[i] == selected) v = 0.5f * v + 0.5f;
      px[k] = uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
    }
  }
  return rgba;
}

long sampleAt(const GeometryImage& image, double u, double v) {
  if (!(u >= 0 && u < 1 && v >= 0 && v < 1) || image.width <= 0 || image.height <= 0) return -1;
  int x = std::min(image.width - 1, int(u * image.width));
  int y = std::min(image.height - 1, int(v * image.height));
  return long(image.index(x, y));
}

OrbitCamera frameOrbit(const Box3& box, double aspect, const CameraOptions& o) {
  OrbitCamera orbit;
  orbit.target = box.empty() ? Vec3{} : box.center();
  double radius = box.empty() ? 0.0 : 0.5 * box.diagonal();
  if (!(radius > 0)) radius = 1.0;
  orbit.radius = radius;
  radius *= o.margin;
  orbit.fov_deg = std::clamp(o.fov_deg, 1.0, 170.0);
  double fov_y = orbit.fov_deg * kPi / 180.0;
  aspect = aspect > 0 ? aspect : 1.0;
  double fov_x = 2.0 * std::atan(std::tan(0.5 * fov_y) * aspect);
  orbit.distance = radius / std::sin(0.5 * std::min(fov_y, fov_x));
  orbit.yaw_deg = o.yaw_deg;
  orbit.pitch_deg = std::clamp(o.pitch_deg, -89.0, 89.0);
  orbit.up = o.up;
  return orbit;
}

Camera toCamera(const OrbitCamera& o, double aspect) {
  double yaw = o.yaw_deg * kPi / 180.0, pitch = std::clamp(o.pitch_deg, -89.0, 89.0) * kPi / 180.0;
  Vec3 dir = orbitDirection(yaw, pitch, o.up);
  Vec3 eye = o.target + dir * o.distance;
  const Vec3 up = upVector(o.up);
  Camera cam;
  cam.eye = glm::vec3(float(eye.x), float(eye.y), float(eye.z));
  cam.target = glm::vec3(float(o.target.x), float(o.target.y), float(o.target.z));
  cam.view = glm::lookAtRH(cam.eye, cam.target, glm::vec3(float(up.x), float(up.y), float(up.z)));
  // Planes around the model's bounding sphere (margin 1.1), kept positive when the eye is inside it.
  double near_plane = std::max(o.distance - 1.1 * o.radius, o.distance * 1e-3);
  double far_plane = std::max(o.distance + 1.1 * o.radius, near_plane * 2.0);
  cam.proj = glm::perspectiveRH_ZO(float(o.fov_deg * kPi / 180.0), float(aspect > 0 ? aspect : 1.0), float(near_plane),
                                   float(far_plane));
  cam.proj[1][1] *= -1.0f;
  cam.view_proj = cam.proj * cam.view;
  return cam;
}

void orbitBy(OrbitCamera& o, double dx, double dy, double degrees_per_pixel) {
  o.yaw_deg = std::fmod(o.yaw_deg - dx * degrees_per_pixel, 360.0);
  o.pitch_deg = std::clamp(o.pitch_deg + dy * degrees_per_pixel, -89.0, 89.0);
}

void panBy(OrbitCamera& o, double dx, double dy, double height) {
  if (!(height > 0)) return;
  double yaw = o.yaw_deg * kPi / 180.0, pitch = o.pitch_deg * kPi / 180.0;
  Vec3 dir = orbitDirection(yaw, pitch, o.up);
  Vec3 right = normalize(cross(upVector(o.up), dir));
  Vec3 up = cross(dir, right);
  double world_per_pixel = 2.0 * o.distance * std::tan(0.5 * o.fov_deg * kPi / 180.0) / height;
  o.target += (right * (-dx) + up * dy) * world_per_pixel;
}

void zoomBy(OrbitCamera& o, double wheel_steps) {
  o.distance *= std::pow(0.9, wheel_steps);
  o.distance = std::clamp(o.distance, 1e-3 * o.radius, 1e3 * o.radius);
}

}  // namespace mcgim::viewer
