#include "viewer_scene.h"

#include <imgui.h>

#include <algorithm>

namespace mcgim::viewer {

Result<std::unique_ptr<SceneView>> SceneView::create(Device& device, const ExpandPipeline& expand,
                                                     VkRenderPass render_pass, VkFormat format,
                                                     VkSampleCountFlagBits samples, SceneInput input) {
  auto view = std::unique_ptr<SceneView>(new SceneView());
  view->device_ = &device;
  auto cull = createCullPipeline(device);
  if (!cull) return cull.error();
  view->cull_ = std::move(*cull);
  auto pipelines = createScenePipelines(device, format, kDepthFormat, render_pass, samples);
  if (!pipelines) return pipelines.error();
  view->pipelines_ = std::move(*pipelines);
  auto scene = uploadScene(device, expand, *view->cull_, input.sources, input.instances);
  if (!scene) return scene.error();
  view->scene_ = std::move(*scene);
  if (Status st = bindScenePipelines(device, *view->pipelines_, *view->scene_); !st) return st.error();
  for (const auto& chain : input.sources) view->max_levels_ = std::max(view->max_levels_, chain.size());
  view->input_ = std::move(input);
  return view;
}

Status SceneView::prepare(VkCommandBuffer cmd, const Camera& camera, int viewport_height, double fov_y,
                          const Image& depth) {
  if (planned_) stats_ = sceneStats(*scene_, plan_);
  const bool occluding = cull && occlusion;
  const DepthPyramid* before = scene_->pyramid.get();
  if (occluding)
    if (Status st = attachDepthPyramid(*device_, *cull_, *scene_, depth); !st) return st;
  // A new pyramid (a resized window) holds nothing yet.
  if (!occluding || scene_->pyramid.get() != before) pyramid_view_.reset();
  setPyramidView(*scene_->pyramid, pyramid_view_ ? &*pyramid_view_ : nullptr);
  SceneViewOptions options;
  options.cull = cull;
  options.cull_flags = (frustum ? gpu::kCullFrustum : 0u) | (cone ? gpu::kCullCone : 0u) |
                       (faces ? gpu::kCullFaces : 0u) | (occluding ? gpu::kCullOcclusion : 0u);
  options.level = level;
  options.fov_y = fov_y;
  options.viewport_height = viewport_height;
  plan_ = planSceneFrame(*scene_, camera, options);
  planned_ = true;
  writeScenePlan(*scene_, plan_);
  recordSceneCull(cmd, *cull_, *scene_, plan_, camera);
  return okStatus();
}

void SceneView::draw(VkCommandBuffer cmd, RenderMode mode, const Camera& camera, uint32_t width,
                     uint32_t height) const {
  recordSceneDraw(cmd, *pipelines_, *device_, *scene_, plan_, texturedMode(mode) ? RenderMode::Shaded : mode, camera,
                  width, height);
}

void SceneView::finish(VkCommandBuffer cmd, const Camera& camera, const Image& depth) {
  recordSceneCountsCopy(cmd, *scene_, plan_);
  if (!(cull && occlusion)) return;
  recordDepthPyramid(cmd, *cull_, *scene_->pyramid, depth, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
  pyramid_view_ = camera.view_proj;
}

void SceneView::drawUi() {
  if (!ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const SceneStats& s = stats_;
  ImGui::Text("%zu instances of %zu sources", s.instances, input_.sources.size());
  const double tiles = s.tiles ? 100.0 * double(s.tiles_drawn) / double(s.tiles) : 0.0;
  ImGui::Text("tiles drawn %zu of %zu (%.1f%%), culled %zu", s.tiles_drawn, s.tiles, tiles, s.tiles - s.tiles_drawn);
  ImGui::Text("triangles drawn %zu of %zu, %zu draws", s.triangles_drawn, s.triangles, s.draws);
  ImGui::Checkbox("GPU culling (C)", &cull);
  ImGui::BeginDisabled(!cull);
  ImGui::SameLine();
  ImGui::Checkbox("frustum", &frustum);
  ImGui::SameLine();
  ImGui::Checkbox("facing away", &cone);
  ImGui::SameLine();
  ImGui::Checkbox("back faces", &faces);
  ImGui::Checkbox("occlusion (the frame before's depth)", &occlusion);
  ImGui::EndDisabled();
  bool automatic = level == kAutoLevel;
  if (ImGui::Checkbox("level of detail by projected error", &automatic)) level = automatic ? kAutoLevel : 0;
  if (!automatic && max_levels_ > 1) ImGui::SliderInt("level", &level, 0, int(max_levels_) - 1);
}

}  // namespace mcgim::viewer
