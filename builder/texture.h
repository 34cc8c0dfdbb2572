// Texture mapping with implicit MCGIM texture coordinates (§5, Figure 10): a texture k times the geometry
// image's resolution in which each quad of the grid owns a fixed (k+1)×(k+1) block of texels, so the MCGIM needs
// no texture coordinates. The signal (the source mesh's own texture through its UVs, a 3D checkerboard, or the
// source's normals) is sampled at the closest source point of each texel's surface point.
//
// Layout: an MCGIM of W×H samples and scale k gets a texture of ((W-1)k+1) × ((H-1)k+1) texels; texel (tx, ty)
// sits at grid point (tx/k, ty/k), so sample (x, y) is texel (xk, yk) and texture coordinate
//   uv(x, y) = ((x·k + 0.5) / texture_width, (y·k + 0.5) / texture_height)
// maps grid points to texel centres (mcgimTextureMapping). Texel surface points interpolate the §3 triangles
// of builder/reconstruct.h linearly in the grid, exactly as the rasterizer interpolates uv over them.
//
// Alpha is coverage: kTexelInside for texels inside or on a non-degenerate §3 triangle, kTexelGuard for texels
// within TextureOptions::guard texels of one (their surface point extrapolates the nearest triangle's affine map,
// so filtering across a chart boundary reads the continued signal), 0 for texels filled by dilation. A
// degenerate triangle (two corners at one position, §4.5 cut-nodes) covers no surface and is never drawn: its
// texels are guard or dilated texels of its neighbours.
// Mip levels are built from level 0 weighted by coverage (mcgimMipChain), so no level blends dilated texels
// into chart texels. A PNG written by `mcgim texture` keeps the alpha, so its mip chain can be rebuilt.
#pragma once

#include <string>
#include <vector>

#include "geometry_image.h"
#include "mesh.h"
#include "rgba_image.h"
#include "texture_mapping.h"

namespace mcgim {

enum class TextureSignal {
  Source,   // the source mesh's texture through its per-corner UVs (Mesh::corner_uvs) at the closest point
  Checker,  // a 3D checkerboard of the texel's surface point (needs no source mesh)
  Normals,  // the source's interpolated vertex normal at the closest point, as n·0.5 + 0.5
};
// "source", "checker", "normals"; ErrorCode::BadUsage otherwise.
Result<TextureSignal> parseTextureSignal(const std::string& name);
const char* textureSignalName(TextureSignal signal);

constexpr uint8_t kTexelInside = 255;
constexpr uint8_t kTexelGuard = 128;

struct TextureOptions {
  int scale = 8;  // k: texels per sample spacing (Figure 10: 8, i.e. 9×9/2 texels a triangle)
  TextureSignal signal = TextureSignal::Source;
  double checker_cells = 12;  // checkerboard cells along the bounding-box diagonal of the MCGIM
  int guard = 2;              // rings of extrapolated texels around the triangles (bilinear + first mip)
};

// Upper bound on texels per side (the common maxImageDimension2D of Vulkan devices).
constexpr int kMaxTextureDimension = 16384;

struct TextureReport {
  size_t inside_texels = 0, guard_texels = 0, dilated_texels = 0;
  size_t edge_texels = 0;  // inside texels on a triangle edge (points interpolated in canonical endpoint order)
  double seconds = 0;
};

// The k× texture of `image` (level 0, alpha = coverage). `source` is needed for TextureSignal::Source (with
// corner UVs and `source_texture`) and TextureSignal::Normals; it may be empty for Checker.
// Zippered boundaries (§4.5) are seamless: a texel on a triangle edge takes its point from the edge's two
// endpoint positions in a canonical order and its colour from an unhinted closest-point query, so unified
// samples and the edges between them give bit-identical colours in every chart that shares them.
// Errors: ErrorCode::BadUsage for a scale < 1 or a texture over kMaxTextureDimension; ErrorCode::BadInput for an
// image without triangles, or a source without faces / UVs / texture that the signal needs.
Result<RgbaImage> transferTexture(const GeometryImage& image, const Mesh& source, const RgbaImage& source_texture,
                                  const TextureOptions& options, TextureReport* report = nullptr);

// The texture of the source mesh: Mesh::texture_data (embedded, GLB) or else Mesh::texture_path, decoded to RGBA8
// and flipped so that uv (0, 0) is the first row for every format: OBJ's v points up, glTF's down
// (sourceUvFlipsV). ErrorCode::BadInput "SOURCE: no texture" / "PATH: cannot decode ...".
Result<RgbaImage> loadSourceTexture(const Mesh& mesh);
// Whether the loader of `mesh.source` stores v upwards (OBJ), so loadSourceTexture flips the rows.
bool sourceUvFlipsV(const Mesh& mesh);
// Bilinear sample of `texture` at uv with repeat wrapping (texel centres at (i + 0.5) / width), rgb in [0, 255].
std::array<double, 3> sampleBilinear(const RgbaImage& texture, Vec2 uv);

// Mip levels 0..n−1 (level 0 = `level0`, each next level max(1, floor(size / 2)) per axis down to 1×1). Each
// texel of level l+1 is the box filter of its footprint in level l (fractional weights for odd sizes), weighted
// by coverage (alpha); its alpha is the mean coverage. Texels whose footprint has no coverage are filled by
// dilation (alpha 0), so no level holds an undefined value and no defined texel mixes in dilated ones.
// `max_levels` = 0: the full chain.
std::vector<RgbaImage> mcgimMipChain(const RgbaImage& level0, int max_levels = 0);
// A plain box-filtered chain (every texel counts), for source textures.
std::vector<RgbaImage> plainMipChain(const RgbaImage& level0, int max_levels = 0);

// Normal maps of a chain of levels (a coarse geometry image shaded with fine normals): level l gets the
// TextureSignal::Normals texture of its own grid at normalMapScale(levels, l, scale), so that every level's map
// has about level 0's `scale`× texel density on the surface. The normals are the source's area-weighted vertex
// normals interpolated at the closest point (TextureSignal::Normals). Errors as transferTexture's.
Result<std::vector<RgbaImage>> bakeNormalMaps(const std::vector<GeometryImage>& levels, const Mesh& source, int scale,
                                              std::vector<TextureReport>* reports = nullptr);
// round(scale · sqrt(defined samples of level 0 / of level l)), at least `scale`.
int normalMapScale(const std::vector<GeometryImage>& levels, size_t level, int scale);
// The PNG beside an MCGIM file that holds level l's normal map: DIR/STEM.normals<l>.png.
std::string normalMapPath(const std::string& mcgim_path, size_t level);

// Fills every texel with alpha 0 from its nearest covered texels (breadth-first rings, each texel the mean of
// the already-filled 8-neighbours of the previous rings); covered texels are unchanged, alpha stays 0.
void dilateTexture(RgbaImage& image);

}  // namespace mcgim
