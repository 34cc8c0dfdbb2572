// Textures on the GPU for the texture render modes (builder/texture.h, Figure 10): RGBA8 images with their mip
// chain, a trilinear sampler and the descriptor set of the renderer's texture pipelines; and ordinary meshes
// with their own per-vertex texture coordinates (a source mesh drawn through the same engine as its MCGIM).
#pragma once

#include <memory>
#include <vector>

#include "expand.h"
#include "renderer.h"
#include "rgba_image.h"
#include "texture_mapping.h"

namespace mcgim {

enum class TextureAddress {
  Clamp,   // CLAMP_TO_EDGE: MCGIM textures (their borders are dilated texels)
  Repeat,  // REPEAT: source textures, whose UVs may leave [0, 1]
};

// TextureFilter (renderer.h): Anisotropic by default; Nearest for lookup textures.
struct GpuTexture {
  VkDevice device = VK_NULL_HANDLE;
  Image image;  // R8G8B8A8_UNORM, `levels` mip levels, SHADER_READ_ONLY_OPTIMAL once uploaded
  uint32_t levels = 0;
  VkSampler sampler = VK_NULL_HANDLE;  // linear for Anisotropic and Trilinear, nearest for Nearest
  uint32_t max_anisotropy = 1;         // taps a pixel: kMaxTextureAnisotropy for Anisotropic, else 1
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;  // RenderPipelines::texture_set_layout

  GpuTexture() = default;
  GpuTexture(const GpuTexture&) = delete;
  GpuTexture& operator=(const GpuTexture&) = delete;
  ~GpuTexture();
};

// Uploads `levels` (level 0 first, each next level max(1, size/2) of the previous: mcgimMipChain /
// plainMipChain). ErrorCode::BadInput for an empty chain, a wrong level size or a side over
// maxImageDimension2D; ErrorCode::Vulkan otherwise.
Result<std::unique_ptr<GpuTexture>> uploadTexture(Device& device, const RenderPipelines& pipelines,
                                                  const std::vector<RgbaImage>& levels, TextureAddress address,
                                                  TextureFilter filter = TextureFilter::Anisotropic);

// An ordinary indexed mesh with texture coordinates: one gpu::GpuVertex per distinct (vertex, uv) corner
// (position, area-weighted normal of the welded vertex, chart 0, no flags), a vec2 per vertex, and indices.
struct GpuTexturedMesh {
  Buffer vertices, uvs, indices;
  uint32_t vertex_count = 0, index_count = 0;
  Box3 bounds;
};
// ErrorCode::BadInput for a mesh without faces or without a uv per corner.
Result<std::unique_ptr<GpuTexturedMesh>> uploadTexturedMesh(Device& device, const Mesh& mesh);

// Draw inputs of the texture modes: an expanded MCGIM with the implicit coordinates of a k× texture (texture
// level 0 must be ((W-1)k+1)×((H-1)k+1)), or a mesh with its own coordinates.
DrawInput texturedDrawInput(const GpuMcgim& mcgim, const GpuTexture& texture, int scale, bool fixed_layout = false);
DrawInput texturedDrawInput(const GpuTexturedMesh& mesh, const GpuTexture& texture);

}  // namespace mcgim
