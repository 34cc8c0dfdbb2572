// Texture transfer onto the implicit MCGIM parametrization (Sander et al. 2003, §5 and Figure 10), its
// seamless zippered boundaries (§4.5: "the texture samples are unified just like the geometric ones"),
// guard-ring extrapolation, dilation and coverage-weighted mip levels.
#include "texture.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "bvh.h"
#include "metrics.h"
#include "parallel.h"
#include "reconstruct.h"

namespace mcgim {

Result<TextureSignal> parseTextureSignal(const std::string& name) {
  if (name == "source") return TextureSignal::Source;
  if (name == "checker") return TextureSignal::Checker;
  if (name == "normals") return TextureSignal::Normals;
  return makeError(ErrorCode::BadUsage, "unknown texture signal '" + name + "' (source, checker, normals)");
}

const char* textureSignalName(TextureSignal signal) {
  switch (signal) {
    case TextureSignal::Source:
      return "source";
    case TextureSignal::Checker:
      return "checker";
    case TextureSignal::Normals:
      return "normals";
  }
  return "?";
}

bool sourceUvFlipsV(const Mesh& mesh) {
  std::string ext = std::filesystem::path(mesh.source).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".obj";
}

Result<RgbaImage> loadSourceTexture(const Mesh& mesh) {
  Result<RgbaImage> decoded = makeError(ErrorCode::Internal, "no texture decoded");
  if (!mesh.texture_data.empty()) {
    const std::string name = mesh.source + " (embedded texture)";
    if (mesh.texture_data.size() > size_t(std::numeric_limits<int>::max()))
      return makeError(ErrorCode::BadInput, name + ": embedded image too large");
    decoded = decodeImage(
        std::string_view(reinterpret_cast<const char*>(mesh.texture_data.data()), mesh.texture_data.size()), name);
  } else if (!mesh.texture_path.empty()) {
    decoded = readImage(mesh.texture_path);
  } else {
    return makeError(ErrorCode::BadInput, mesh.source + ": no texture (the material references no image)");
  }
  if (!decoded) return makeError(ErrorCode::BadInput, decoded.error().message);  // the mesh's input, unreadable
  RgbaImage& im = *decoded;
  if (sourceUvFlipsV(mesh))
    for (int y = 0; y < im.height / 2; ++y)
      std::swap_ranges(im.rgba.begin() + ptrdiff_t(y) * im.width * 4, im.rgba.begin() + ptrdiff_t(y + 1) * im.width * 4,
                       im.rgba.begin() + ptrdiff_t(im.height - 1 - y) * im.width * 4);
  return decoded;
}

std::array<double, 3> sampleBilinear(const RgbaImage& t, Vec2 uv) {
  double fx = uv.x * t.width - 0.5, fy = uv.y * t.height - 0.5;
  if (!std::isfinite(fx) || !std::isfinite(fy)) fx = fy = 0;
  double x0 = std::floor(fx), y0 = std::floor(fy);
  double ax = fx - x0, ay = fy - y0;
  auto wrap = [](double i, int n) {
    long long m = (long long)std::fmod(i, double(n));
    return int(m < 0 ? m + n : m);
  };
  int xs[2] = {wrap(x0, t.width), wrap(x0 + 1, t.width)};
  int ys[2] = {wrap(y0, t.height), wrap(y0 + 1, t.height)};
  double wx[2] = {1 - ax, ax}, wy[2] = {1 - ay, ay};
  std::array<double, 3> c{0, 0, 0};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const uint8_t* p = &t.rgba[(size_t(ys[j]) * size_t(t.width) + size_t(xs[i])) * 4];
      for (int k = 0; k < 3; ++k) c[k] += wx[i] * wy[j] * p[k];
    }
  return c;
}

namespace {

constexpr uint32_t kNoTriangle = 0xFFFFFFFFu;

uint8_t toByte(double v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); }

bool lessPosition(const Float3& a, const Float3& b) { return a < b; }

Vec3 toVec3(const Float3& p) { return {double(p[0]), double(p[1]), double(p[2])}; }

// One §3 triangle: its samples and their grid points in texel units (integers, exact).
struct GridTriangle {
  std::array<uint32_t, 3> sample;
  std::array<std::array<int64_t, 2>, 3> texel;
  bool degenerate = false;  // two corners at the same position (zippered, §4.5)
};

// Twice the signed area of (a, b, p) in texel units.
int64_t edgeFunction(const std::array<int64_t, 2>& a, const std::array<int64_t, 2>& b, int64_t px, int64_t py) {
  return (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]);
}

// The texel's point on an edge from `from` to `to`, `m` texel steps from `from` of `steps`: computed from the
// lexicographically smaller endpoint position, so both charts sharing a zippered edge get the same bits.
Vec3 edgePoint(const Float3& from, const Float3& to, int64_t m, int64_t steps) {
  if (lessPosition(to, from)) return edgePoint(to, from, steps - m, steps);
  double t = double(m) / double(steps);
  Vec3 a = toVec3(from), b = toVec3(to);
  return a * (1 - t) + b * t;
}

// The texture layout of texture.h: k texels per sample spacing, tw × th texels.
struct TexelGrid {
  int k = 1;
  int64_t tw = 0, th = 0;
  size_t texels() const { return size_t(tw) * size_t(th); }
};

// The texel grid of `image` at options.scale, once the inputs the signal needs are there (the errors of
// transferTexture).
Result<TexelGrid> texelGrid(const GeometryImage& image, const Mesh& source, const RgbaImage& source_texture,
                            const TextureOptions& options) {
  const int k = options.scale;
  if (k < 1) return makeError(ErrorCode::BadUsage, "texture scale " + std::to_string(k) + " must be at least 1");
  if (image.width < 2 || image.height < 2)
    return makeError(ErrorCode::BadInput, "MCGIM " + image.source + " has no quads to texture");
  const int64_t tw = int64_t(image.width - 1) * k + 1, th = int64_t(image.height - 1) * k + 1;
  if (tw > kMaxTextureDimension || th > kMaxTextureDimension)
    return makeError(ErrorCode::BadUsage, "texture " + std::to_string(tw) + "x" + std::to_string(th) + " exceeds " +
                                              std::to_string(kMaxTextureDimension) + " texels a side; lower --scale");
  const bool needs_source = options.signal != TextureSignal::Checker;
  if (needs_source && source.faces.empty())
    return makeError(ErrorCode::BadInput, "texture signal " + std::string(textureSignalName(options.signal)) +
                                              " needs the source mesh (" + image.source + ")");
  if (options.signal == TextureSignal::Source) {
    if (source.corner_uvs.size() != source.faces.size() * 3)
      return makeError(ErrorCode::BadInput, source.source + ": no texture coordinates to transfer the texture through");
    if (source_texture.width < 1 || source_texture.height < 1 ||
        source_texture.rgba.size() != source_texture.size() * 4)
      return makeError(ErrorCode::BadInput, source.source + ": no source texture image");
  }
  return TexelGrid{k, tw, th};
}

// The §3 triangles of the image, quad by quad (their order decides which triangle owns a shared texel).
struct TriangleGrid {
  std::vector<GridTriangle> triangles;
  std::vector<uint32_t> quad_first;  // per quad (row-major) and one past the last: its first triangle
};

// The §3 triangles of `image` with their grid points at scale k.
TriangleGrid gridTriangles(const GeometryImage& image, int k) {
  TriangleGrid g;
  std::vector<GridTriangle>& triangles = g.triangles;
  g.quad_first.assign(size_t(image.width - 1) * size_t(image.height - 1) + 1, 0);
  for (int y = 0; y + 1 < image.height; ++y)
    for (int x = 0; x + 1 < image.width; ++x) {
      g.quad_first[size_t(y) * size_t(image.width - 1) + size_t(x)] = uint32_t(triangles.size());
      std::array<Face, 2> tris;
      int n = quadTriangles(image, x, y, tris);
      for (int t = 0; t < n; ++t) {
        GridTriangle gt;
        for (int c = 0; c < 3; ++c) {
          gt.sample[c] = tris[t][c];
          gt.texel[c] = {int64_t(tris[t][c] % uint32_t(image.width)) * k,
                         int64_t(tris[t][c] / uint32_t(image.width)) * k};
        }
        gt.degenerate = degenerateTriangle(image, tris[t]);
        triangles.push_back(gt);
      }
    }
  g.quad_first.back() = uint32_t(triangles.size());
  return g;
}

// Per texel: the triangle its surface point comes from (kNoTriangle: none), and its coverage (alpha).
struct TexelOwners {
  std::vector<uint32_t> owner;
  std::vector<uint8_t> coverage;
};

// Owner triangle of every texel inside or on a non-degenerate triangle: the first in quad order, then triangle
// order. A degenerate triangle covers no surface and is never drawn; texels only it covers get the extrapolated
// signal of a neighbour (guard) or dilation, so filters reaching into them read the continued surface.
TexelOwners rasterizeOwners(const GeometryImage& image, const TexelGrid& grid, const TriangleGrid& tris) {
  const int k = grid.k;
  TexelOwners o{std::vector<uint32_t>(grid.texels(), kNoTriangle), std::vector<uint8_t>(grid.texels(), 0)};
  for (int qy = 0; qy + 1 < image.height; ++qy)
    for (int qx = 0; qx + 1 < image.width; ++qx) {
      size_t q = size_t(qy) * size_t(image.width - 1) + size_t(qx);
      for (uint32_t t = tris.quad_first[q]; t < tris.quad_first[q + 1]; ++t) {
        const GridTriangle& g = tris.triangles[t];
        if (g.degenerate) continue;
        const int64_t area = edgeFunction(g.texel[0], g.texel[1], g.texel[2][0], g.texel[2][1]);
        for (int64_t ty = int64_t(qy) * k; ty <= int64_t(qy + 1) * k; ++ty)
          for (int64_t tx = int64_t(qx) * k; tx <= int64_t(qx + 1) * k; ++tx) {
            size_t i = size_t(ty) * size_t(grid.tw) + size_t(tx);
            if (o.owner[i] != kNoTriangle) continue;
            int64_t e0 = edgeFunction(g.texel[1], g.texel[2], tx, ty);
            int64_t e1 = edgeFunction(g.texel[2], g.texel[0], tx, ty);
            int64_t e2 = edgeFunction(g.texel[0], g.texel[1], tx, ty);
            bool inside = area > 0 ? (e0 >= 0 && e1 >= 0 && e2 >= 0) : (e0 <= 0 && e1 <= 0 && e2 <= 0);
            if (!inside) continue;
            o.owner[i] = t;
            o.coverage[i] = kTexelInside;
          }
      }
    }
  return o;
}

// Guard rings: every texel without an owner within `guard` texels of an inside texel takes the nearest one's
// triangle (the first in row order among equals), extrapolated, and coverage kTexelGuard.
void addGuardRings(const TexelGrid& grid, int guard, TexelOwners& o) {
  if (guard <= 0) return;
  const int64_t tw = grid.tw, th = grid.th;
  std::vector<uint32_t> guard_owner(grid.texels(), kNoTriangle);
  for (int64_t ty = 0; ty < th; ++ty)
    for (int64_t tx = 0; tx < tw; ++tx) {
      size_t i = size_t(ty) * size_t(tw) + size_t(tx);
      if (o.owner[i] != kNoTriangle) continue;
      int64_t best = std::numeric_limits<int64_t>::max();
      uint32_t best_t = kNoTriangle;
      for (int64_t dy = -guard; dy <= guard; ++dy)
        for (int64_t dx = -guard; dx <= guard; ++dx) {
          int64_t x = tx + dx, y = ty + dy;
          if (x < 0 || y < 0 || x >= tw || y >= th) continue;
          uint32_t t = o.owner[size_t(y) * size_t(tw) + size_t(x)];
          if (t == kNoTriangle) continue;
          int64_t d = dx * dx + dy * dy;
          if (d < best) {
            best = d;
            best_t = t;
          }
        }
      if (best_t != kNoTriangle) {
        guard_owner[i] = best_t;
        o.coverage[i] = kTexelGuard;
      }
    }
  for (size_t i = 0; i < grid.texels(); ++i)
    if (o.coverage[i] == kTexelGuard) o.owner[i] = guard_owner[i];
}

// Surface point of texel (tx, ty) from its owner triangle g at scale k: vertices exactly, edges of an inside
// texel in canonical order (on_edge set), the interior (and guard texels, weights possibly negative) by
// barycentric interpolation in the grid.
Vec3 texelPoint(const GeometryImage& image, const GridTriangle& g, int k, bool inside, int64_t tx, int64_t ty,
                bool& on_edge) {
  const int64_t area = edgeFunction(g.texel[0], g.texel[1], g.texel[2][0], g.texel[2][1]);
  int64_t e[3] = {edgeFunction(g.texel[1], g.texel[2], tx, ty), edgeFunction(g.texel[2], g.texel[0], tx, ty),
                  edgeFunction(g.texel[0], g.texel[1], tx, ty)};
  on_edge = false;
  if (inside)
    for (int c = 0; c < 3; ++c)
      if (e[c] == 0) {
        on_edge = true;
        // Edge opposite corner c runs from corner c+1 to c+2; every edge of a unit-quad triangle has k steps.
        int a = (c + 1) % 3, b = (c + 2) % 3;
        int64_t m = std::max(std::abs(tx - g.texel[a][0]), std::abs(ty - g.texel[a][1]));
        return edgePoint(image.position[g.sample[a]], image.position[g.sample[b]], m, k);
      }
  Vec3 p{};
  for (int c = 0; c < 3; ++c) p += toVec3(image.position[g.sample[c]]) * (double(e[c]) / double(area));
  return p;
}

// What the signal reads: the source's closest-point tree (signals other than Checker), its vertex normals
// (Normals) and the checkerboard's cell size (Checker).
struct SignalSource {
  const Mesh& source;
  const RgbaImage& texture;
  TextureSignal signal;
  Bvh bvh;
  std::vector<Vec3> normals;
  double cell = 0;
};

// The signal source of `options` for texturing `image`.
SignalSource signalSource(const GeometryImage& image, const Mesh& source, const RgbaImage& source_texture,
                          const TextureOptions& options) {
  SignalSource s{source, source_texture, options.signal, {}, {}, 0};
  if (options.signal != TextureSignal::Checker) s.bvh = buildBvh(source.positions, source.faces);
  if (options.signal == TextureSignal::Normals) s.normals = vertexNormals(source);
  Box3 box;
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i)) box.add(toVec3(image.position[i]));
  s.cell = std::max(box.diagonal(), 1e-300) / std::max(options.checker_cells, 1e-3);
  return s;
}

// The signal at surface point p into c (rgb in [0, 255]); false where the closest-point query finds no face.
// `hint` is the last query's face, updated; a point on an edge is queried unhinted: the same point always gets
// the same face, also at the source's UV seams.
bool signalColour(const SignalSource& s, Vec3 p, bool on_edge, uint32_t& hint, std::array<double, 3>& c) {
  if (s.signal == TextureSignal::Checker) {
    long long parity =
        (long long)std::floor(p.x / s.cell) + (long long)std::floor(p.y / s.cell) + (long long)std::floor(p.z / s.cell);
    c = (parity & 1) ? std::array<double, 3>{235, 225, 205} : std::array<double, 3>{40, 70, 130};
    return true;
  }
  ClosestPoint cp = on_edge ? closestPoint(s.bvh, p) : closestPointHinted(s.bvh, p, hint);
  hint = cp.face;
  if (cp.face == Topology::kNone) return false;
  const double w0 = 1 - cp.u - cp.v;
  if (s.signal == TextureSignal::Source) {
    const Vec2* uv = &s.source.corner_uvs[size_t(cp.face) * 3];
    c = sampleBilinear(s.texture, uv[0] * w0 + uv[1] * cp.u + uv[2] * cp.v);
  } else {
    Vec3 n = interpolateNormal(s.normals, s.source.faces[cp.face], cp.u, cp.v);
    c = {(n.x * 0.5 + 0.5) * 255, (n.y * 0.5 + 0.5) * 255, (n.z * 0.5 + 0.5) * 255};
  }
  return true;
}

// Level 0 before dilation: every owned texel the signal at its surface point (texelPoint), alpha its coverage;
// other texels 0. Rows in parallel chunks; edge_counts receives per row the texels on a
// triangle edge.
RgbaImage shadeTexels(const GeometryImage& image, const SignalSource& signal, const TexelGrid& grid,
                      const TriangleGrid& tris, const TexelOwners& o, std::vector<size_t>& edge_counts) {
  const size_t tw = size_t(grid.tw);
  RgbaImage out;
  out.width = int(grid.tw);
  out.height = int(grid.th);
  out.rgba.assign(grid.texels() * 4, 0);
  edge_counts.assign(size_t(grid.th), 0);
  parallelChunks(size_t(grid.th), 4, [&](size_t row_begin, size_t row_end) {
    for (size_t ty = row_begin; ty < row_end; ++ty) {
      uint32_t hint = Topology::kNone;
      for (size_t tx = 0; tx < tw; ++tx) {
        size_t i = ty * tw + tx;
        if (o.owner[i] == kNoTriangle) continue;
        bool on_edge = false;
        Vec3 p = texelPoint(image, tris.triangles[o.owner[i]], grid.k, o.coverage[i] == kTexelInside, int64_t(tx),
                            int64_t(ty), on_edge);
        edge_counts[ty] += on_edge;
        std::array<double, 3> c{0, 0, 0};
        if (!signalColour(signal, p, on_edge, hint, c)) continue;
        uint8_t* px = &out.rgba[i * 4];
        px[0] = toByte(c[0]);
        px[1] = toByte(c[1]);
        px[2] = toByte(c[2]);
        px[3] = o.coverage[i];
      }
    }
  });
  return out;
}

// The report's texel counts from the coverage and edge_counts, and the seconds since `start`.
void fillReport(const std::vector<uint8_t>& coverage, const std::vector<size_t>& edge_counts,
                std::chrono::steady_clock::time_point start, TextureReport& report) {
  report = {};
  for (uint8_t c : coverage) {
    report.inside_texels += c == kTexelInside;
    report.guard_texels += c == kTexelGuard;
  }
  report.dilated_texels = coverage.size() - report.inside_texels - report.guard_texels;
  for (size_t n : edge_counts) report.edge_texels += n;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Result<RgbaImage> transferTexture(const GeometryImage& image, const Mesh& source, const RgbaImage& source_texture,
                                  const TextureOptions& options, TextureReport* report) {
  const auto start = std::chrono::steady_clock::now();
  auto grid = texelGrid(image, source, source_texture, options);
  if (!grid) return grid.error();
  const TriangleGrid tris = gridTriangles(image, grid->k);
  if (tris.triangles.empty())
    return makeError(ErrorCode::BadInput, "MCGIM " + image.source + " has no triangles to texture");
  TexelOwners owners = rasterizeOwners(image, *grid, tris);
  addGuardRings(*grid, std::max(0, options.guard), owners);
  const SignalSource signal = signalSource(image, source, source_texture, options);
  std::vector<size_t> edge_counts;
  RgbaImage out = shadeTexels(image, signal, *grid, tris, owners, edge_counts);
  dilateTexture(out);
  if (report) fillReport(owners.coverage, edge_counts, start, *report);
  return out;
}

void dilateTexture(RgbaImage& im) {
  const int w = im.width, h = im.height;
  const size_t n = im.size();
  std::vector<uint8_t> filled(n, 0);
  std::vector<size_t> frontier, next;
  for (size_t i = 0; i < n; ++i) filled[i] = im.rgba[i * 4 + 3] > 0;
  // Ring 1: unfilled texels next to filled ones, in index order.
  auto neighbours = [&](size_t i, auto&& fn) {
    int x = int(i % size_t(w)), y = int(i / size_t(w));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        int nx = x + dx, ny = y + dy;
        if (nx >= 0 && ny >= 0 && nx < w && ny < h) fn(size_t(ny) * size_t(w) + size_t(nx));
      }
  };
  std::vector<uint8_t> queued(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (filled[i]) continue;
    bool touches = false;
    neighbours(i, [&](size_t j) { touches |= filled[j] != 0; });
    if (touches) {
      frontier.push_back(i);
      queued[i] = 1;
    }
  }
  bool any_filled = std::find(filled.begin(), filled.end(), 1) != filled.end();
  if (!any_filled) return;
  while (!frontier.empty()) {
    // Each ring reads only texels filled by earlier rings, so the order within a ring does not matter.
    std::vector<std::array<uint8_t, 3>> colours(frontier.size());
    for (size_t f = 0; f < frontier.size(); ++f) {
      double sum[3] = {0, 0, 0};
      int count = 0;
      neighbours(frontier[f], [&](size_t j) {
        if (!filled[j]) return;
        for (int c = 0; c < 3; ++c) sum[c] += im.rgba[j * 4 + size_t(c)];
        ++count;
      });
      for (int c = 0; c < 3; ++c) colours[f][size_t(c)] = toByte(sum[c] / std::max(count, 1));
    }
    next.clear();
    for (size_t f = 0; f < frontier.size(); ++f) {
      size_t i = frontier[f];
      for (int c = 0; c < 3; ++c) im.rgba[i * 4 + size_t(c)] = colours[f][size_t(c)];
      filled[i] = 1;
    }
    for (size_t i : frontier)
      neighbours(i, [&](size_t j) {
        if (!filled[j] && !queued[j]) {
          queued[j] = 1;
          next.push_back(j);
        }
      });
    std::sort(next.begin(), next.end());
    frontier.swap(next);
  }
}

namespace {

// Per destination texel of one axis: the source texels of its footprint [i·n/m, (i+1)·n/m) with their overlaps.
struct Tap {
  int src;
  float weight;
};
std::vector<std::vector<Tap>> footprints(int n, int m) {
  std::vector<std::vector<Tap>> taps(static_cast<size_t>(m));
  const double r = double(n) / double(m);
  for (int i = 0; i < m; ++i) {
    double lo = i * r, hi = (i + 1) * r;
    for (int j = int(std::floor(lo)); j < int(std::ceil(hi)) && j < n; ++j) {
      double overlap = std::min(hi, double(j + 1)) - std::max(lo, double(j));
      if (overlap > 1e-9) taps[size_t(i)].push_back({j, float(overlap)});
    }
  }
  return taps;
}

// One coverage-weighted box-filtered level (`weighted` = false: every texel has full weight).
RgbaImage downsample(const RgbaImage& src, bool weighted) {
  const int w = std::max(1, src.width / 2), h = std::max(1, src.height / 2);
  auto tx = footprints(src.width, w), ty = footprints(src.height, h);
  // Per texel: Σ w·a·rgb, Σ w·a, Σ w, Σ w·alpha (a = coverage in [0, 1], or 1 unweighted); horizontal pass first.
  using Sums = std::array<float, 6>;
  std::vector<Sums> row(size_t(w) * size_t(src.height));
  for (int y = 0; y < src.height; ++y)
    for (int x = 0; x < w; ++x) {
      Sums s{};
      for (const Tap& t : tx[size_t(x)]) {
        const uint8_t* p = &src.rgba[(size_t(y) * size_t(src.width) + size_t(t.src)) * 4];
        float a = weighted ? p[3] / 255.0f : 1.0f;
        for (int c = 0; c < 3; ++c) s[size_t(c)] += t.weight * a * p[c];
        s[3] += t.weight * a;
        s[4] += t.weight;
        s[5] += t.weight * p[3];
      }
      row[size_t(y) * size_t(w) + size_t(x)] = s;
    }
  RgbaImage out;
  out.width = w;
  out.height = h;
  out.rgba.assign(size_t(w) * size_t(h) * 4, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      Sums s{};
      for (const Tap& t : ty[size_t(y)]) {
        const Sums& r = row[size_t(t.src) * size_t(w) + size_t(x)];
        for (size_t c = 0; c < s.size(); ++c) s[c] += t.weight * r[c];
      }
      uint8_t* o = &out.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4];
      if (s[3] <= 0) continue;  // no coverage: dilated below
      for (int c = 0; c < 3; ++c) o[c] = toByte(s[size_t(c)] / s[3]);
      // The mean coverage; a texel with any coverage stays covered.
      o[3] = weighted ? std::max<uint8_t>(1, toByte(s[5] / s[4])) : toByte(s[5] / s[4]);
    }
  if (weighted) dilateTexture(out);
  return out;
}

std::vector<RgbaImage> chain(const RgbaImage& level0, int max_levels, bool weighted) {
  std::vector<RgbaImage> levels{level0};
  while ((levels.back().width > 1 || levels.back().height > 1) && (max_levels <= 0 || int(levels.size()) < max_levels))
    levels.push_back(downsample(levels.back(), weighted));
  return levels;
}

}  // namespace

std::vector<RgbaImage> mcgimMipChain(const RgbaImage& level0, int max_levels) {
  return chain(level0, max_levels, true);
}
std::vector<RgbaImage> plainMipChain(const RgbaImage& level0, int max_levels) {
  return chain(level0, max_levels, false);
}

int normalMapScale(const std::vector<GeometryImage>& levels, size_t level, int scale) {
  if (level == 0 || level >= levels.size()) return scale;
  const double ratio = double(countDefined(levels[0])) / double(std::max<size_t>(1, countDefined(levels[level])));
  return std::max(scale, int(std::lround(double(scale) * std::sqrt(ratio))));
}

Result<std::vector<RgbaImage>> bakeNormalMaps(const std::vector<GeometryImage>& levels, const Mesh& source, int scale,
                                              std::vector<TextureReport>* reports) {
  std::vector<RgbaImage> maps;
  for (size_t l = 0; l < levels.size(); ++l) {
    TextureOptions options;
    options.signal = TextureSignal::Normals;
    options.scale = normalMapScale(levels, l, scale);
    TextureReport report;
    auto map = transferTexture(levels[l], source, {}, options, &report);
    if (!map) return map.error();
    maps.push_back(std::move(*map));
    if (reports) reports->push_back(report);
  }
  return maps;
}

std::string normalMapPath(const std::string& mcgim_path, size_t level) {
  const std::filesystem::path p(mcgim_path);
  return (p.parent_path() / (p.stem().string() + ".normals" + std::to_string(level) + ".png")).string();
}

}  // namespace mcgim
