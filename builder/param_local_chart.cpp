// §4.2 chart parametrization, its input: one chart of the mesh as its own small mesh with its boundary loops.
#include <algorithm>
#include <tuple>

#include "param_detail.h"

namespace mcgim::detail {
namespace {

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

}  // namespace

std::vector<std::vector<uint32_t>> boundaryLoops(const std::vector<Face>& faces, size_t vertex_count) {
  struct Half {
    uint32_t a, b, h;
  };
  std::vector<Half> halves;
  halves.reserve(faces.size() * 3);
  for (uint32_t f = 0; f < faces.size(); ++f)
    for (uint32_t k = 0; k < 3; ++k) halves.push_back({faces[f][k], faces[f][(k + 1) % 3], 3 * f + k});
  auto key = [](const Half& e) { return std::make_tuple(std::min(e.a, e.b), std::max(e.a, e.b), e.h); };
  std::vector<Half> sorted = halves;
  std::sort(sorted.begin(), sorted.end(), [&](const Half& x, const Half& y) { return key(x) < key(y); });
  std::vector<uint8_t> matched(halves.size(), 0);
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j < sorted.size() && std::min(sorted[j].a, sorted[j].b) == std::min(sorted[i].a, sorted[i].b) &&
           std::max(sorted[j].a, sorted[j].b) == std::max(sorted[i].a, sorted[i].b))
      ++j;
    if (j - i == 2 && sorted[i].a == sorted[i + 1].b) matched[sorted[i].h] = matched[sorted[i + 1].h] = 1;
    i = j;
  }
  std::vector<uint32_t> out_offsets(vertex_count + 1, 0);
  for (const Half& e : halves)
    if (!matched[e.h]) ++out_offsets[e.a + 1];
  for (size_t v = 0; v < vertex_count; ++v) out_offsets[v + 1] += out_offsets[v];
  std::vector<uint32_t> out(out_offsets.back()), fill(out_offsets.begin(), out_offsets.end() - 1);
  for (const Half& e : halves)
    if (!matched[e.h]) out[fill[e.a]++] = e.h;
  std::vector<uint8_t> used(halves.size(), 0);
  std::vector<std::vector<uint32_t>> loops;
  for (const Half& start : halves) {
    if (matched[start.h] || used[start.h]) continue;
    std::vector<uint32_t> loop;
    uint32_t h = start.h;
    while (h != 0xFFFFFFFFu && !used[h]) {
      used[h] = 1;
      loop.push_back(halves[h].a);
      uint32_t v = halves[h].b, next = 0xFFFFFFFFu;
      for (uint32_t i = out_offsets[v]; i < out_offsets[v + 1]; ++i)
        if (!used[out[i]]) {
          next = out[i];
          break;
        }
      h = next;
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

LocalChart makeLocalChart(const Mesh& mesh, const Chart& chart) {
  LocalChart c;
  const size_t nf = chart.faces.size();
  // Join corners across chart-interior edges (exactly two chart faces of opposite orientation).
  struct EdgeUse {
    uint32_t lo, hi, corner;
  };
  std::vector<EdgeUse> uses;
  uses.reserve(nf * 3);
  for (uint32_t i = 0; i < nf; ++i) {
    const Face& f = mesh.faces[chart.faces[i]];
    for (uint32_t k = 0; k < 3; ++k)
      uses.push_back({std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]), 3 * i + k});
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
    return std::tie(a.lo, a.hi, a.corner) < std::tie(b.lo, b.hi, b.corner);
  });
  std::vector<uint32_t> parent(nf * 3);
  for (uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto corner_vertex = [&](uint32_t corner) { return mesh.faces[chart.faces[corner / 3]][corner % 3]; };
  auto next_corner = [](uint32_t corner) { return corner % 3 == 2 ? corner - 2 : corner + 1; };
  auto unite = [&](uint32_t a, uint32_t b) {
    a = findRoot(parent, a);
    b = findRoot(parent, b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    if (j - i == 2) {
      uint32_t h0 = uses[i].corner, h1 = uses[i + 1].corner;
      if (corner_vertex(h0) == corner_vertex(next_corner(h1))) {
        unite(h0, next_corner(h1));
        unite(next_corner(h0), h1);
      }
    }
    i = j;
  }
  std::vector<uint32_t> local(nf * 3, 0xFFFFFFFFu);
  c.faces.resize(nf);
  for (uint32_t corner = 0; corner < nf * 3; ++corner) {
    uint32_t r = findRoot(parent, corner);
    if (local[r] == 0xFFFFFFFFu) {
      local[r] = static_cast<uint32_t>(c.vertices.size());
      c.vertices.push_back(corner_vertex(corner));
      c.positions.push_back(mesh.positions[corner_vertex(corner)]);
    }
    c.faces[corner / 3][corner % 3] = local[r];
  }
  c.loops = boundaryLoops(c.faces, c.vertices.size());
  c.on_boundary.assign(c.vertices.size(), 0);
  double best = -1;
  for (size_t l = 0; l < c.loops.size(); ++l) {
    double len = 0;
    for (size_t i = 0; i < c.loops[l].size(); ++i) {
      c.on_boundary[c.loops[l][i]] = 1;
      len += length(c.positions[c.loops[l][(i + 1) % c.loops[l].size()]] - c.positions[c.loops[l][i]]);
    }
    if (len > best) {
      best = len;
      c.outer_loop = l;
    }
  }
  return c;
}

}  // namespace mcgim::detail
