// Orbit camera that frames a bounding box (GPU-free, testable): the eye looks at the box centre from
// direction (yaw, pitch), far enough that the box's bounding sphere fits the narrower field of view.
// Vulkan conventions: right-handed world, clip depth in [0, 1], clip y pointing down.
#pragma once

#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common.h"

namespace mcgim {

struct CameraOptions {
  double yaw_deg = 30;    // about +Y, 0 looks along −Z (eye on +Z)
  double pitch_deg = 20;  // elevation of the eye, clamped to ±89
  double fov_deg = 40;    // vertical field of view, clamped to [1, 170]
  double margin = 1.05;   // bounding-sphere radius multiplier for the framing (< 1 zooms into the centre)
};

struct Camera {
  glm::mat4 view{1.0f}, proj{1.0f}, view_proj{1.0f};
  glm::vec3 eye{0.0f}, target{0.0f};
};

inline Camera frameBox(const Box3& box, double aspect, const CameraOptions& o = {}) {
  const double kPi = 3.14159265358979323846;
  Vec3 c = box.empty() ? Vec3{} : box.center();
  double radius = box.empty() ? 0.0 : 0.5 * box.diagonal();
  if (!(radius > 0)) radius = 1.0;
  const double framed = radius * std::clamp(o.margin, 1e-3, 1e3);
  double fov_y = std::clamp(o.fov_deg, 1.0, 170.0) * kPi / 180.0;
  aspect = aspect > 0 ? aspect : 1.0;
  double fov_x = 2.0 * std::atan(std::tan(0.5 * fov_y) * aspect);
  double half = 0.5 * std::min(fov_y, fov_x);
  double distance = framed / std::sin(half);
  double yaw = o.yaw_deg * kPi / 180.0;
  double pitch = std::clamp(o.pitch_deg, -89.0, 89.0) * kPi / 180.0;
  Vec3 dir{std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw)};
  Vec3 eye = c + dir * distance;
  Camera cam;
  cam.eye = glm::vec3(float(eye.x), float(eye.y), float(eye.z));
  cam.target = glm::vec3(float(c.x), float(c.y), float(c.z));
  cam.view = glm::lookAtRH(cam.eye, cam.target, glm::vec3(0, 1, 0));
  // The whole bounding sphere stays between the planes, also when zoomed in.
  double near_plane = std::max(distance - 1.01 * radius, distance * 1e-3);
  double far_plane = distance + 1.01 * radius;
  cam.proj = glm::perspectiveRH_ZO(float(fov_y), float(aspect), float(near_plane), float(far_plane));
  cam.proj[1][1] *= -1.0f;
  cam.view_proj = cam.proj * cam.view;
  return cam;
}

}  // namespace mcgim
