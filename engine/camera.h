// Orbit camera that frames a bounding box (GPU-free, testable): the eye looks at the box centre from
// direction (yaw, pitch) about the up axis, far enough that the box's bounding sphere fits the narrower field of
// view.
// Vulkan conventions: right-handed world, clip depth in [0, 1], clip y pointing down.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "common.h"
#include "geometry_image.h"

namespace mcgim {

// The world axis that points up on the screen. +Y is glTF's and most OBJ files'; scans often have +Z.
enum class UpAxis { PosX, NegX, PosY, NegY, PosZ, NegZ };
constexpr std::array<const char*, 6> kUpAxisNames = {"+x", "-x", "+y", "-y", "+z", "-z"};

inline const char* upAxisName(UpAxis up) { return kUpAxisNames[size_t(up)]; }

// "+x", "-x", "+y", ... (and "x", "y", "z" for the positive axes, either case); nullopt otherwise.
inline std::optional<UpAxis> parseUpAxis(std::string_view text) {
  std::string t(text);
  for (char& c : t) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (t.size() == 1) t = "+" + t;
  for (size_t k = 0; k < kUpAxisNames.size(); ++k)
    if (t == kUpAxisNames[k]) return UpAxis(k);
  return std::nullopt;
}

// parseUpAxis of a command-line value; BadUsage "--up VALUE: ..." otherwise.
inline Result<UpAxis> parseUpOption(const std::string& text) {
  if (auto up = parseUpAxis(text)) return *up;
  return makeError(ErrorCode::BadUsage, "--up " + text + ": expected +x, -x, +y, -y, +z or -z");
}

// The attribute of an MCGIM's header that records its up axis (mcgim build --up).
constexpr const char* kUpAttribute = "up";

// The up axis `image` records, +Y when it records none.
inline UpAxis recordedUp(const GeometryImage& image) {
  auto it = image.attributes.find(kUpAttribute);
  if (it == image.attributes.end()) return UpAxis::PosY;
  return parseUpAxis(it->second).value_or(UpAxis::PosY);
}

// The Y-up frame's vector `v` in the world whose up axis is `up`: a rotation taking +Y to `up` (about X for
// ±Z, about Z for ±X; the identity for +Y).
inline Vec3 fromYUp(UpAxis up, Vec3 v) {
  switch (up) {
    case UpAxis::PosY:
      return v;
    case UpAxis::NegY:
      return {v.x, -v.y, -v.z};
    case UpAxis::PosZ:
      return {v.x, -v.z, v.y};
    case UpAxis::NegZ:
      return {v.x, v.z, -v.y};
    case UpAxis::PosX:
      return {v.y, -v.x, v.z};
    case UpAxis::NegX:
      return {-v.y, v.x, v.z};
  }
  return v;
}

inline Vec3 upVector(UpAxis up) { return fromYUp(up, Vec3{0, 1, 0}); }

// The unit direction from the target to the eye at `yaw` and `pitch` (radians) about `up`: with +Y up, yaw 0
// puts the eye on +Z, yaw 90° on +X, pitch 90° above.
inline Vec3 orbitDirection(double yaw, double pitch, UpAxis up) {
  return fromYUp(up, Vec3{std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw)});
}

struct CameraOptions {
  double yaw_deg = 30;       // about the up axis; with +Y up, 0 looks along −Z (eye on +Z)
  double pitch_deg = 20;     // elevation of the eye, clamped to ±89
  double fov_deg = 40;       // vertical field of view, clamped to [1, 170]
  double margin = 1.05;      // bounding-sphere radius multiplier for the framing (< 1 zooms into the centre)
  UpAxis up = UpAxis::PosY;  // yaw turns about it; it points up on the screen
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
  Vec3 dir = orbitDirection(yaw, pitch, o.up);
  Vec3 eye = c + dir * distance;
  const Vec3 up = upVector(o.up);
  Camera cam;
  cam.eye = glm::vec3(float(eye.x), float(eye.y), float(eye.z));
  cam.target = glm::vec3(float(c.x), float(c.y), float(c.z));
  cam.view = glm::lookAtRH(cam.eye, cam.target, glm::vec3(float(up.x), float(up.y), float(up.z)));
  // The whole bounding sphere stays between the planes, also when zoomed in.
  double near_plane = std::max(distance - 1.01 * radius, distance * 1e-3);
  double far_plane = distance + 1.01 * radius;
  cam.proj = glm::perspectiveRH_ZO(float(fov_y), float(aspect), float(near_plane), float(far_plane));
  cam.proj[1][1] *= -1.0f;
  cam.view_proj = cam.proj * cam.view;
  return cam;
}

}  // namespace mcgim
