// Drawing expanded MCGIMs: graphics pipelines with depth (dynamic rendering), the render modes, offscreen
// colour + depth targets with readback, and the one-call headless render the CLI's `mcgim render` uses.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "camera.h"
#include "device.h"
#include "expand.h"
#include "lod.h"
#include "mesh.h"
#include "pipeline.h"
#include "png.h"
#include "resources.h"

namespace mcgim {

// Texture / TextureUnlit / NormalMap need DrawInput::texture (engine/gpu_texture.h); without one they draw as Shaded.
// NormalMap: shaded with the texture as the normal (a normal map baked by normalMapsFor, builder/texture.h).
enum class RenderMode { Shaded, Charts, Normals, Wireframe, Seams, Texture, TextureUnlit, NormalMap };
// "shaded", "charts", "normals", "wireframe", "seams", "texture", "texture-unlit", "normal-map"; ErrorCode::BadUsage
// otherwise.
inline bool texturedMode(RenderMode mode) {
  return mode == RenderMode::Texture || mode == RenderMode::TextureUnlit || mode == RenderMode::NormalMap;
}
Result<RenderMode> parseRenderMode(std::string_view name);
const char* renderModeName(RenderMode mode);

enum class TextureFilter {
  // Trilinear taps along the major axis of the pixel's footprint at the LOD of its minor axis, at most
  // kMaxTextureAnisotropy (shaders/mesh_texture.frag): the blur follows the footprint on the surface, not the
  // stretch of the parametrization (a source mesh's UVs and an MCGIM's charts are filtered alike).
  Anisotropic,
  Trilinear,  // linear texels, linear between mip levels, one tap at the LOD of the footprint's major axis
  Nearest,    // nearest texel, nearest level (lookup textures, e.g. sample ids in tests)
};
constexpr uint32_t kMaxTextureAnisotropy = 16;
// "anisotropic", "trilinear", "nearest"; ErrorCode::BadUsage otherwise.
Result<TextureFilter> parseTextureFilter(std::string_view name);

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

struct RenderPipelines {
  VkDevice device = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline fill = VK_NULL_HANDLE;   // triangles, depth test + write, dynamic depth bias
  VkPipeline lines = VK_NULL_HANDLE;  // polygon mode LINE, depth test LESS_OR_EQUAL, no write
  // Texture modes: set 0 binding 0 = combined image sampler (fragment stage), the same push constants.
  VkDescriptorSetLayout texture_set_layout = VK_NULL_HANDLE;
  VkPipelineLayout texture_layout = VK_NULL_HANDLE;
  VkPipeline texture_grid = VK_NULL_HANDLE;  // mesh_texture.vert: implicit MCGIM coordinates from gl_VertexIndex
  VkPipeline texture_mesh = VK_NULL_HANDLE;  // mesh_texture_uv.vert: per-vertex vec2 coordinates, binding 1

  RenderPipelines() = default;
  RenderPipelines(const RenderPipelines&) = delete;
  RenderPipelines& operator=(const RenderPipelines&) = delete;
  ~RenderPipelines();
};
// For dynamic rendering with these formats, or, when `render_pass` is given, for its subpass 0 (Dear ImGui
// 1.86 needs a VkRenderPass; the formats and `samples` must then match its attachments).
Result<std::unique_ptr<RenderPipelines>> createRenderPipelines(Device& device, VkFormat color = kColorFormat,
                                                               VkFormat depth = kDepthFormat,
                                                               VkRenderPass render_pass = VK_NULL_HANDLE,
                                                               VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT);

// Geometry to draw: gpu::GpuVertex vertices and uint32 indices (an expanded MCGIM or any indexed mesh).
struct DrawInput {
  VkBuffer vertices = VK_NULL_HANDLE;
  VkBuffer indices = VK_NULL_HANDLE;
  uint32_t index_count = 0;
  uint32_t chart_count = 0;
  VkBuffer indirect = VK_NULL_HANDLE;  // when set: vkCmdDrawIndexedIndirect with its one command
  // Texture modes (engine/gpu_texture.h texturedDrawInput): the texture's descriptor set, and either per-vertex
  // coordinates `uvs` (vec2, an ordinary mesh) or the implicit ones of an expanded MCGIM: vertex i is grid point
  // (i % grid_width, i / grid_width) and uv = grid · uv_scale + uv_offset.
  VkDescriptorSet texture = VK_NULL_HANDLE;
  uint32_t max_anisotropy = 1;  // GpuTexture::max_anisotropy
  VkBuffer uvs = VK_NULL_HANDLE;
  uint32_t grid_width = 0;
  float uv_scale[2] = {1, 1}, uv_offset[2] = {0, 0};
};
// The compacted triangles when available (`fixed_layout` = false), else the fixed 6-per-quad layout.
inline DrawInput drawInput(const GpuMcgim& m, bool fixed_layout = false) {
  if (m.compacted && !fixed_layout)
    return {m.vertices.buffer, m.compact_indices.buffer, m.index_count, m.chart_count, m.indirect.buffer};
  return {m.vertices.buffer, m.indices.buffer, m.index_count, m.chart_count, VK_NULL_HANDLE};
}

// The fill state of the mesh pipelines: triangles of gpu::GpuVertex, depth test + write, depth bias set per draw.
GraphicsPipelineDesc meshFillDesc();
// The wireframe's lines: the fill state in polygon mode LINE, without depth bias or depth write.
GraphicsPipelineDesc meshLinesDesc();
// The push constants of a draw of `mode` from `camera`.
gpu::DrawParams drawParams(const Camera& camera, uint32_t chart_count, RenderMode mode);

// Pipelines drawing mesh.frag's modes: fill and wireframe lines, their layout, and a set 0 bound with them
// (none when null).
struct MeshPasses {
  VkPipeline fill = VK_NULL_HANDLE, lines = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
};
// The passes of `mode` (a mode that is not textured) inside an active rendering of width×height: each binds
// its pipeline, viewport, scissor, set and `params`, then calls `draw(false)` to bind the geometry and draw it
// (it may bind another fill pipeline of the same layout and dynamic state); the wireframe draws again as lines,
// `draw(true)`.
void recordMeshPasses(VkCommandBuffer cmd, const MeshPasses& passes, gpu::DrawParams params, RenderMode mode,
                      uint32_t width, uint32_t height, const std::function<void(bool lines)>& draw);

// Binds `input`'s vertices (binding 0) and indices and draws them: its indirect command, else index_count.
void recordGeometryDraw(VkCommandBuffer cmd, const DrawInput& input);

// Records the draw(s) of `mode` inside an active dynamic rendering of extent width×height (sets viewport,
// scissor, depth bias and push constants).
void recordDraw(VkCommandBuffer cmd, const RenderPipelines& pipelines, const DrawInput& input, RenderMode mode,
                const Camera& camera, uint32_t width, uint32_t height);

// Supersampling antialiases geometry and texture alike: the attachments hold supersample² samples a pixel, each
// drawn (and texture-filtered) at its own position, and renderToImage returns their box mean. Lines keep one
// attachment pixel's width, so they come out 1/supersample of a pixel wide.
constexpr int kMaxSupersample = 8;
struct RenderTarget {
  uint32_t width = 0, height = 0;  // the attachments: the output size × supersample
  uint32_t supersample = 1;
  Image color, depth;  // depth: also SAMPLED (DepthPyramid) and TRANSFER_SRC, stored
  Buffer readback;     // width*height*4 bytes
};
// An output of width×height pixels with supersample (1..kMaxSupersample) samples per axis a pixel.
Result<std::unique_ptr<RenderTarget>> createRenderTarget(Device& device, uint32_t width, uint32_t height,
                                                         uint32_t supersample = 1);
// Begins dynamic rendering into `color` and `depth` (width×height), both moved from an undefined layout to
// their attachment layouts and cleared (colour to `clear`, depth to 1); `depth_store` says whether depth is kept.
void recordBeginColorDepthRendering(VkCommandBuffer cmd, const Image& color, const Image& depth, uint32_t width,
                                    uint32_t height, VkClearColorValue clear, VkAttachmentStoreOp depth_store);
// Copies the region (offset, extent) of colour image `image`, in TRANSFER_SRC layout, into `readback` (tightly
// packed from byte 0) and makes the copy visible to the host.
void recordCopyToReadback(VkCommandBuffer cmd, const Image& image, VkOffset3D offset, VkExtent3D extent,
                          const Buffer& readback);
// Begin: transitions both attachments and clears them (recordBeginColorDepthRendering, depth stored); end:
// copies colour into `readback`.
void recordBeginRendering(VkCommandBuffer cmd, const RenderTarget& target);
void recordEndRendering(VkCommandBuffer cmd, const RenderTarget& target);
// The output image of a completed frame: readback's pixels box-filtered by downsampleImage.
Result<RenderedImage> readRenderTarget(Device& device, const RenderTarget& target);
// The output image: target.width/supersample × target.height/supersample, downsampleImage of the attachment.
Result<RenderedImage> renderToImage(Device& device, const RenderPipelines& pipelines, RenderTarget& target,
                                    const DrawInput& input, RenderMode mode, const Camera& camera);

// Everything a headless render needs, created once.
struct Engine {
  std::unique_ptr<Device> device;
  std::unique_ptr<ExpandPipeline> expand;
  std::unique_ptr<RenderPipelines> render;
};
Result<std::unique_ptr<Engine>> createEngine(const DeviceOptions& options);

struct RgbaImage;  // builder/rgba_image.h

struct RenderOptions {
  int width = 1024, height = 768;
  RenderMode mode = RenderMode::Shaded;
  // Texture modes: the MCGIM's k× texture with its mip chain (mcgimMipChain), level 0 first; k is derived from
  // its size (textureScaleFor). Required by renderMcgim for the texture modes.
  const std::vector<RgbaImage>* texture = nullptr;
  // renderMcgimLevels: per level, its own k× texture with its mip chain (e.g. each level's normal map); the
  // level drawn takes its own instead of `texture`.
  const std::vector<std::vector<RgbaImage>>* level_textures = nullptr;
  TextureFilter texture_filter = TextureFilter::Anisotropic;
  int supersample = 1;   // samples per axis a pixel (RenderTarget), 1..kMaxSupersample
  CameraOptions camera;  // frames the bounding box of the defined samples (of level 0)
  // The level of a chain to draw (renderMcgimLevels), or kAutoLevel: the coarsest whose error projects to at
  // most pixel_error pixels (chooseLevel at the eye's distance to level 0's bounds).
  int level = 0;
  double pixel_error = 1;
  std::string device;  // substring of the device name (else MCGIM_DEVICE, else the default ranking)
  bool validation = false;
};

// Uploads, expands (§3) and renders `image` with `engine`. ErrorCode::BadUsage for an empty size, a size ×
// supersample over maxFramebufferWidth/Height, a supersample outside [1, kMaxSupersample], or a texture mode
// without options.texture; ErrorCode::BadInput for an MCGIM with no triangles or a texture that is not a k×
// texture of it.
Result<RenderedImage> renderMcgim(Engine& engine, const GeometryImage& image, const RenderOptions& options);
// The one-call version for `mcgim render`: creates an Engine from options.device / options.validation.
Result<RenderedImage> renderOffscreen(const GeometryImage& image, const RenderOptions& options);

// An ordinary mesh drawn with its area-weighted vertex normals, framed as an MCGIM whose defined samples have the
// bounding box `framed` (compare a source mesh with its MCGIM from the same camera); options.mode must not be a
// texture mode. ErrorCode::BadInput for a mesh without faces.
Result<RenderedImage> renderMesh(Engine& engine, const Mesh& mesh, const Box3& framed, const RenderOptions& options);

constexpr int kAutoLevel = -1;
// renderMcgim for a chain (finest first): every level uploaded and expanded once, options.level drawn,
// framed by level 0; `drawn` receives the level drawn. ErrorCode::BadUsage for a level the chain lacks, or a
// texture mode at a level other than 0 without options.level_textures (a k× texture follows its level's grid).
Result<RenderedImage> renderMcgimLevels(Engine& engine, const std::vector<GeometryImage>& levels,
                                        const RenderOptions& options, size_t* drawn = nullptr);
Result<RenderedImage> renderOffscreenLevels(const std::vector<GeometryImage>& levels, const RenderOptions& options,
                                            size_t* drawn = nullptr);

}  // namespace mcgim
