// §3 MCGIM expansion, the GPU mirror of builder/reconstruct.h (same rules, same float arithmetic, same order):
// invocation (x, y) writes vertex y*W + x (position, central-difference normal, chart, flags) and, when
// x < W-1 and y < H-1, the 6 indices of quad (x, y) at 6*(y*(W-1) + x). A quad with fewer than two
// triangles fills the rest with (u, u, u), u one of its undefined samples, which the vertex shader clips.
// Included by expand.comp (RGBA32F positions) and expand_q16.comp (MCGIM_POSITIONS_Q16: RGBA16UI codes,
// dequantized as builder/mcz.h's dequantizeCoordinate: origin + float(code) * step, each rounded once).
#include "shared.h"

layout(local_size_x = MCGIM_EXPAND_GROUP_X, local_size_y = MCGIM_EXPAND_GROUP_Y) in;

#ifdef MCGIM_POSITIONS_Q16
layout(set = 0, binding = 0, rgba16ui) uniform readonly uimage2D u_positions;
#else
layout(set = 0, binding = 0, rgba32f) uniform readonly image2D u_positions;
#endif
layout(set = 0, binding = 1, r32ui) uniform readonly uimage2D u_charts;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage2D u_flags;
layout(std430, set = 0, binding = 3) writeonly buffer Vertices { GpuVertex vertices[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Indices { uint indices[]; };
layout(push_constant) uniform Push { ExpandParams p; };

bool isDefined(ivec2 s) {
  return s.x >= 0 && s.y >= 0 && s.x < int(p.width) && s.y < int(p.height) &&
         imageLoad(u_charts, s).r != kGpuUndefinedChart;
}

#ifdef MCGIM_POSITIONS_Q16
vec3 positionAt(ivec2 s) {
  precise vec3 offset = vec3(imageLoad(u_positions, s).xyz) * p.quantization.w;
  precise vec3 position = p.quantization.xyz + offset;
  return position;
}
#else
vec3 positionAt(ivec2 s) { return imageLoad(u_positions, s).xyz; }
#endif

// |u - v|² as ((dx*dx + dy*dy) + dz*dz) without fused multiply-adds, as the CPU.
float squaredDistance(vec3 u, vec3 v) {
  precise float dx = u.x - v.x;
  precise float dy = u.y - v.y;
  precise float dz = u.z - v.z;
  precise float d = (dx * dx + dy * dy) + dz * dz;
  return d;
}

// §3 normal from the central differences (x+1 − x−1) × (y+1 − y−1), an undefined or out-of-range neighbour
// already replaced by the sample itself; zero where degenerate.
vec3 normalFromDifferences(vec3 xp, vec3 xm, vec3 yp, vec3 ym) {
  precise vec3 du = xp - xm;
  precise vec3 dv = yp - ym;
  precise vec3 n = vec3(du.y * dv.z - du.z * dv.y, du.z * dv.x - du.x * dv.z, du.x * dv.y - du.y * dv.x);
  precise float l2 = (n.x * n.x + n.y * n.y) + n.z * n.z;
  if (!(l2 > 0.0)) return vec3(0.0);
  precise vec3 unit = n / sqrt(l2);
  return unit;
}

void main() {
  ivec2 s = ivec2(gl_GlobalInvocationID.x, gl_GlobalInvocationID.y + p.row_begin);
  if (s.x >= int(p.width) || s.y >= int(p.row_end)) return;
  int w = int(p.width);

  // Each neighbour is loaded once: the normal's (x±1, y), (x, y±1) and the quad's b = (x+1, y),
  // d = (x, y+1), c = (x+1, y+1).
  uint chart = imageLoad(u_charts, s).r;
  vec3 pos = positionAt(s);
  bool da = chart != kGpuUndefinedChart;
  bool d_xp = isDefined(s + ivec2(1, 0)), d_xm = isDefined(s - ivec2(1, 0));
  bool d_yp = isDefined(s + ivec2(0, 1)), d_ym = isDefined(s - ivec2(0, 1));
  vec3 p_xp = d_xp ? positionAt(s + ivec2(1, 0)) : pos;
  vec3 p_yp = d_yp ? positionAt(s + ivec2(0, 1)) : pos;
  GpuVertex v;
#ifdef MCGIM_POSITIONS_Q16
  // Undefined samples hold no code: their position is the quiet NaN of the CPU image, as in RGBA32F.
  if (chart == kGpuUndefinedChart) pos = vec3(uintBitsToFloat(0x7FC00000u));
#endif
  v.position = pos;
  v.chart = chart;
  v.normal = vec3(0.0);
  if (da) {
    vec3 p_xm = d_xm ? positionAt(s - ivec2(1, 0)) : pos;
    vec3 p_ym = d_ym ? positionAt(s - ivec2(0, 1)) : pos;
    v.normal = normalFromDifferences(p_xp, p_xm, p_yp, p_ym);
  }
  v.flags = imageLoad(u_flags, s).r;
  vertices[p.vertex_base + uint((s.y - int(p.row_begin)) * w + s.x)] = v;

  if (s.x >= w - 1 || s.y >= int(p.height) - 1) return;
  uint ia = uint(s.y * w + s.x), ib = ia + 1u, ic = ia + uint(w) + 1u, id = ia + uint(w);
  bool db = d_xp, dd = d_yp;
  bool dc = imageLoad(u_charts, s + ivec2(1, 1)).r != kGpuUndefinedChart;
  int count = int(da) + int(db) + int(dc) + int(dd);
  uint u = !da ? ia : (!db ? ib : (!dc ? ic : id));
  uint t[6] = uint[6](u, u, u, u, u, u);
  if (count == 4) {
    float ac = squaredDistance(pos, positionAt(s + ivec2(1, 1)));
    float bd = squaredDistance(p_xp, p_yp);
    if (ac <= bd) {
      t = uint[6](ia, ib, ic, ia, ic, id);
    } else {
      t = uint[6](ia, ib, id, ib, ic, id);
    }
  } else if (count == 3) {
    if (!da) { t[0] = ib; t[1] = ic; t[2] = id; }
    else if (!db) { t[0] = ia; t[1] = ic; t[2] = id; }
    else if (!dc) { t[0] = ia; t[1] = ib; t[2] = id; }
    else { t[0] = ia; t[1] = ib; t[2] = ic; }
  }
  uint base = p.index_base + uint((s.y - int(p.row_begin)) * (w - 1) + s.x) * kIndicesPerQuad;
  for (int k = 0; k < 6; ++k) indices[base + uint(k)] = t[k];
}
