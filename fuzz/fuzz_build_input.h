// The byte format of fuzz_build, shared with its regression replay in tests/test_robust.cpp: data[0] picks the
// vertex count (3 + data[0] % 62), the chart count (1 + data[0] % 4), whether §4.6 optimization runs
// (data[0] & 1) and whether faces are grown (data[0] & 0x80), at a budget of 1024 samples and a 1 s budget
// search; then 3 bytes per vertex (coordinates mod 16, a coarse lattice so coincidences happen), then 3 bytes
// per face (at most 128 faces): three vertex indices mod the vertex count, or, grown, an edge (b0 % 3) of an
// earlier face (b2 mod the face count) and a new apex (b1 mod the vertex count), so that meshes are mostly
// connected surfaces rather than soups of one-face components. The mesh comes out cleaned (cleanMesh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "build.h"

namespace mcgim::fuzz {

struct BuildInput {
  Mesh mesh;
  BuildOptions options;
};

// nullopt when the bytes are too short or the cleaned mesh has no faces.
inline std::optional<BuildInput> decodeBuildInput(const uint8_t* data, size_t size) {
  if (size < 4) return std::nullopt;
  const size_t nv = 3 + data[0] % 62;
  if (size < 1 + 3 * nv + 3) return std::nullopt;
  BuildInput in;
  in.mesh.source = "fuzz";
  for (size_t i = 0; i < nv; ++i)
    in.mesh.positions.push_back(
        {double(data[1 + 3 * i] % 16), double(data[2 + 3 * i] % 16), double(data[3 + 3 * i] % 16)});
  const bool grown = (data[0] & 0x80) != 0;
  for (size_t o = 1 + 3 * nv; o + 3 <= size && in.mesh.faces.size() < 128; o += 3) {
    auto& faces = in.mesh.faces;
    if (!grown || faces.empty()) {
      faces.push_back({uint32_t(data[o] % nv), uint32_t(data[o + 1] % nv), uint32_t(data[o + 2] % nv)});
      continue;
    }
    // Grown: a new face on an edge of an earlier face, reversed (consistently oriented), to a new apex.
    const Face f = faces[data[o + 2] % faces.size()];
    const int e = data[o] % 3;
    faces.push_back({f[(e + 1) % 3], f[e], uint32_t(data[o + 1] % nv)});
  }
  in.mesh = cleanMesh(std::move(in.mesh));
  if (in.mesh.faces.empty()) return std::nullopt;
  in.options.chartify.charts = 1 + data[0] % 4;
  in.options.pack.budget = 1024;
  in.options.optimize_enabled = (data[0] & 1) != 0;
  in.options.optimize.outer_iterations = 1;
  in.options.budget_search_seconds = 1;  // the search runs, briefly: a fuzzed mesh is no place to spend 20 s
  return in;
}

}  // namespace mcgim::fuzz
