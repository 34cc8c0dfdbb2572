// Files for people to look at, written by `mcgim chartify` and `mcgim pack`: the §4.1 charts as a coloured PLY,
// a §4.2 atlas as an OBJ with chart-local uv, a §4.3 layout's chart map as a PNG. Each is written atomically (a
// temporary file, then a rename), so a failure leaves no partial file.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "chartify.h"
#include "pack.h"
#include "parametrize.h"

namespace mcgim {

// A distinct, deterministic colour per chart id (8-bit sRGB): hues spaced by the golden ratio, saturation and
// value alternating so that neighbouring ids also differ.
std::array<uint8_t, 3> chartColor(uint32_t chart);

// The mesh as binary little-endian PLY with per-face colours chartColor(face_chart[f]).
// Errors: ErrorCode::BadUsage "PATH: charts do not belong to this mesh"; ErrorCode::Io "PATH: cannot write".
Status writeChartColoredPly(const Mesh& mesh, const Charts& charts, const std::string& path);

// The mesh with per-chart uv (chart-local, charts laid side by side on shelves in [0,1]²) as v/vt/f, a group per
// chart. Errors: ErrorCode::BadUsage "PATH: atlas and charts disagree on the chart count"; ErrorCode::Io.
Status writeAtlasObj(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const std::string& path);

// A W×H PNG, each chart in chartColor, kNoPackedChart black; PNG row y is image row y (so the Tetris floor,
// y = 0, is the top row). Errors: ErrorCode::BadUsage when the map is not W×H; ErrorCode::Io.
Status writeChartMapPng(int width, int height, const std::vector<uint32_t>& chart_map, const std::string& path);
// writeChartMapPng of layoutChartMap(layout, layoutFootprints(...)): the charts' defined samples as packed.
Status writeLayoutPng(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                      const std::string& path);

}  // namespace mcgim
