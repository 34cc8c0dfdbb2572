// Frozen stage outputs, for tests of a later stage that must not follow changes upstream: the charts (§4.1) and
// atlas (§4.2) one run made and its layouts (§4.3) at several budgets, written once and read back exactly (every
// double bit for bit). The file: "MCGIMFRZ", then zstd-compressed little-endian: a version, the mesh's vertex and
// face counts, face → chart, each chart's seed face, each chart's map (vertices, faces, uv and figures), the atlas
// figures and the layouts. The charts' boundaries and cut-paths are recomputed from face → chart (regrowCharts, every
// face kept).
#pragma once

#include <string>

#include "chartify.h"
#include "common.h"
#include "mesh.h"
#include "pack.h"
#include "parametrize.h"

namespace mcgim {

struct FrozenStages {
  Charts charts;
  Atlas atlas;
  std::vector<Layout> layouts;
};

// Errors: ErrorCode::Io "PATH: cannot write".
Status writeFrozenStages(const std::string& path, const Mesh& mesh, const FrozenStages& stages);
// Errors: ErrorCode::Io (unreadable), ErrorCode::BadInput "PATH: problem" for another mesh, another version or
// a damaged file.
Result<FrozenStages> readFrozenStages(const std::string& path, const Mesh& mesh, const Topology& topology);

}  // namespace mcgim
