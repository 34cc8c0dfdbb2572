// Export of the §3 reconstruction of an MCGIM as a triangle mesh file, chosen by extension:
//  - .ply  binary little-endian; vertex x y z nx ny nz (float) and chart (uint); face vertex_indices
//          (list uchar uint);
//  - .obj  v and vn lines, faces "f a//a b//b c//c" (OBJ has no place for the chart id);
//  - .gltf glTF 2.0 JSON with the buffer embedded as a base64 data URI; .glb binary glTF 2.0. One mesh with
//          one indexed triangle primitive: POSITION (with min/max), NORMAL, and the chart id as the float
//          scalar attribute _CHART (application-specific attributes may not be unsigned int).
// Vertices are the defined samples used by at least one triangle, in sample order; triangles are those of
// reconstruct() in its order (degenerate ones included, as §3 allows). Normals are the §3 sample normals;
// where that is zero (a degenerate or lone sample) the area-weighted normal of the sample's triangles is
// used instead, and +z when that is zero too, so every exported normal has unit length.
// Writes PATH.tmp-XXXXXX next to PATH and renames it on success: no partial output on failure.
// Errors: BadUsage for an unknown extension, BadInput for an image with no triangles, Io for write failures.
#pragma once

#include <string>

#include "geometry_image.h"

namespace mcgim {

Status exportReconstruction(const GeometryImage& image, const std::string& path);
// True for the extensions above (case-insensitive).
bool isExportPath(const std::string& path);

}  // namespace mcgim
