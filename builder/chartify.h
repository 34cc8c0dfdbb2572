// §4.1 Mesh chartification by Lloyd-Max clustering: charts grown by Dijkstra on the dual graph with cost
// (λ − N_C·N_F')·|P_F' − P_F|, seeds moved to the most interior face, repeated to convergence, every chart
// a topological disk.
#pragma once

#include <string>
#include <vector>

#include "mesh.h"

namespace mcgim {

struct ChartifyOptions {
  int charts = 25;           // requested chart count; more are made when topology or components require
  double lambda = 1.0;       // λ: weight of the normal term against distance (the paper: 1)
  uint64_t seed = 1;         // picks the first seed face
  int max_iterations = 200;  // cap on phase 1 + phase 2 rounds after bootstrapping
  // After the last phase 1, faces that share two edges with another chart move to it while both charts stay
  // disks (beyond the paper; see chartify.cpp). Phase 2's seeds are those of the unsmoothed partition.
  bool smooth_boundaries = true;
};

struct Chart {
  std::vector<uint32_t> faces;     // ascending face ids
  std::vector<uint32_t> boundary;  // the single boundary loop: mesh vertex ids, counter-clockwise (chart on the left)
  uint32_t seed_face = 0;
  double area = 0;
  Vec3 normal;             // area-weighted average unit normal N_C
  double planarity = 0;    // area-weighted mean of 1 − N_C·N_F
  double compactness = 0;  // boundary length² / (4π·area)
};

// A maximal chain of mesh edges with the same chart on each side, between two cut-nodes.
// vertices[i] -> vertices[i+1] is a halfedge of a face of `left` (so it runs counter-clockwise around
// `left`); its twin lies in `right`, or right == kNoChart on a mesh boundary.
struct CutPath {
  static constexpr uint32_t kNoChart = 0xFFFFFFFFu;
  std::vector<uint32_t> vertices;  // at least 2; front and back are cut-nodes (equal for a closed loop)
  uint32_t left = 0, right = kNoChart;
  uint32_t start_node = 0, end_node = 0;  // indices into Charts::cut_nodes
};

struct Charts {
  std::vector<uint32_t> face_chart;  // per face
  std::vector<Chart> charts;
  // Mesh vertices where more than two charts meet, where a chart boundary meets a mesh boundary, plus one
  // vertex (the smallest id) on each boundary loop that would otherwise have none, so every cut-path has
  // two end nodes.
  std::vector<uint32_t> cut_nodes;
  std::vector<CutPath> cut_paths;  // every chart-boundary edge lies in exactly one cut-path
  int iterations = 0;
  int bootstrap_iterations = 0;  // rounds that added a seed (§4.1 bootstrapping), not counted in `iterations`
  bool converged = false;        // seeds repeated exactly
  bool cycled = false;           // seeds repeated an earlier set; a chartification of the cycle was taken
  bool capped = false;           // stopped at max_iterations
  bool cancelled = false;        // stopped because Progress::cancelled(); the charts of the last round, valid disks
  size_t smoothed_faces = 0;     // faces ChartifyOptions::smooth_boundaries moved to another chart
};

Charts chartify(const Mesh& mesh, const Topology& topology, const ChartifyOptions& options = {},
                Progress& progress = nullProgress());

// §4.1 phase 1 alone: the charts grown from the given seed faces (distinct face ids), plus the seeds the
// topology constraint or seedless components add. Charts::iterations is 0; the rest as chartify's output.
Charts growChartsFromSeeds(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& seeds,
                           const ChartifyOptions& options = {});
// Phase 1 over part of the mesh: faces with fixed_chart[f] != CutPath::kNoChart stay in that chart (an index
// into seeds, whose seed face is one of them); the other faces are grown over from the remaining seeds.
// Chart c is grown from (or kept with) seeds[c], so kept charts keep their ids; charts the topology constraint
// adds come last. With fixed_chart empty (or malformed) it is growChartsFromSeeds.
Charts regrowCharts(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& seeds,
                    const std::vector<uint32_t>& fixed_chart, const ChartifyOptions& options = {});

struct ChartifyMetrics {
  size_t charts = 0;
  int iterations = 0;
  bool converged = false, cycled = false, capped = false;
  double mean_planarity = 0, max_compactness = 0;
  int bootstrap_iterations = 0;
  size_t min_faces = 0, max_faces = 0;  // faces of the smallest and largest chart
  double mean_compactness = 0;          // unweighted mean over charts
  size_t cut_nodes = 0, cut_paths = 0;
  size_t smoothed_faces = 0;  // Charts::smoothed_faces
};
ChartifyMetrics measureCharts(const Charts& charts);

// Invariant check for tests: every chart is a disk (one boundary loop, χ = 1), cut-paths cover every chart
// boundary edge exactly once and separate the charts they name.
bool validateCharts(const Mesh& mesh, const Topology& topology, const Charts& charts, std::string* why = nullptr);

// §4.1 chart topology constraint, the local rule chart growth applies. `face` (not in `chart`) may join the
// disk-shaped chart iff the union stays a disk: it shares exactly one edge with the chart and its opposite
// vertex touches no face of the chart, or it shares exactly two edges. Three shared edges would close the
// chart; one edge plus a touching opposite vertex would make an annulus or a pinched vertex.
// face_chart: per face, its chart or anything else (e.g. CutPath::kNoChart) when unassigned.
bool canJoinChart(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& face_chart, uint32_t face,
                  uint32_t chart);

}  // namespace mcgim
