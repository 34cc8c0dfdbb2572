#include "json_report.h"

#include <cmath>
#include <cstdio>

namespace mcgim {
namespace {

// A finite number, or null (JSON has no infinity: an exact match's PSNR).
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

nlohmann::json toJson(const Vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

nlohmann::json toJson(const LoadReport& r) {
  return {{"input_vertices", r.input_vertices},
          {"input_faces", r.input_faces},
          {"polygons_triangulated", r.polygons_triangulated},
          {"welded_vertices", r.welded_vertices},
          {"unreferenced_vertices", r.unreferenced_vertices},
          {"degenerate_faces", r.degenerate_faces},
          {"duplicate_faces", r.duplicate_faces},
          {"nonmanifold_edges", r.nonmanifold_edges},
          {"nonmanifold_vertices", r.nonmanifold_vertices},
          {"split_vertices", r.split_vertices},
          {"flipped_components", r.flipped_components}};
}

nlohmann::json toJson(const MeshStats& s) {
  return {{"vertices", s.vertices},
          {"faces", s.faces},
          {"edges", s.edges},
          {"components", s.components},
          {"boundary_edges", s.boundary_edges},
          {"boundary_loops", s.boundary_loops},
          {"euler", s.euler},
          {"genus", s.genus},
          {"bbox_min", toJson(s.bbox.lo)},
          {"bbox_max", toJson(s.bbox.hi)},
          {"bbox_diagonal", s.bbox.diagonal()},
          {"surface_area", s.area}};
}

nlohmann::json toJson(const ReconstructionStats& r) {
  return {{"samples", r.samples},
          {"defined_samples", r.defined_samples},
          {"unique_vertices", r.unique_vertices},
          {"triangles", r.triangles},
          {"degenerate_triangles", r.degenerate_triangles},
          {"packing_efficiency", r.packing_efficiency}};
}

nlohmann::json toJson(const DistanceReport& d) {
  return {{"samples", d.samples},
          {"bbox_diagonal", d.diagonal},
          {"rms_ref_to_approx", d.rms_ref_to_approx},
          {"rms_approx_to_ref", d.rms_approx_to_ref},
          {"max_ref_to_approx", d.max_ref_to_approx},
          {"max_approx_to_ref", d.max_approx_to_ref},
          {"normal_rms_ref_to_approx", d.normal_rms_ref_to_approx},
          {"normal_rms_approx_to_ref", d.normal_rms_approx_to_ref},
          {"shading_normal_rms_ref_to_approx", d.shading_normal_rms_ref_to_approx},
          {"shading_normal_rms_approx_to_ref", d.shading_normal_rms_approx_to_ref},
          {"components", d.components},
          {"flipped_components", d.flipped_components},
          {"geometry_psnr_db", number(d.geometry_psnr)},
          {"normal_psnr_db", number(d.normal_psnr)},
          {"shading_normal_psnr_db", number(d.shading_normal_psnr)}};
}

nlohmann::json toJson(const BuildReport& r) {
  nlohmann::json times = nlohmann::json::object();
  double total = 0;
  for (const StageTime& t : r.times) {
    times[t.stage] = t.seconds;
    total += t.seconds;
  }
  nlohmann::json seeds = nlohmann::json::array();
  for (const SeedTry& t : r.seed_tries)
    seeds.push_back(
        {{"seed", t.seed}, {"defined_samples", t.defined_samples}, {"packing_efficiency", t.packing_efficiency}});
  nlohmann::json counts = nlohmann::json::array();
  for (const ChartCountTry& t : r.chart_count_tries)
    counts.push_back({{"charts", t.charts},
                      {"built", t.built},
                      {"geometry_psnr_db", t.built ? finiteOrNull(t.geometry_psnr) : nlohmann::json()},
                      {"seconds", t.seconds},
                      {"error", t.built ? nlohmann::json() : nlohmann::json(t.error)}});
  const ChartifyMetrics& c = r.chartify;
  return {{"seed", r.seed},
          {"chart_count_tries", counts},
          {"chart_count", r.chart_count_tries.empty() ? nlohmann::json() : nlohmann::json(r.chart_count)},
          {"seed_tries", seeds},
          {"closed_holes", r.closed_holes},
          {"closed_hole_faces", r.closed_hole_faces},
          {"small_loops_kept", r.small_loops_kept},
          {"charts", c.charts},
          {"chartify_iterations", c.iterations},
          {"chartify_converged", c.converged},
          {"smoothed_faces", c.smoothed_faces},
          {"stretch_efficiency", r.stretch_efficiency},
          {"packed_stretch_efficiency", r.packed_stretch_efficiency},
          {"flipped_triangles", r.flipped_triangles},
          {"param_repairs", r.param_repairs},
          {"width", r.width},
          {"height", r.height},
          {"packing_efficiency", r.reconstruction.packing_efficiency},
          {"walk_packing_efficiency", r.walk_packing_efficiency},
          {"grown_charts", r.grown_charts},
          {"split_charts", r.split_charts},
          {"reused_maps", r.reused_maps},
          {"far_moves_accepted", r.far_moves_accepted},
          {"enlarged_charts", r.enlarged_charts},
          {"largest_chart_scale", r.largest_chart_scale},
          {"reconstruction", toJson(r.reconstruction)},
          {"cut_node_samples", r.cut_node_samples},
          {"unified_samples", r.unified_samples},
          {"optimize_energy", r.optimize.energy},
          {"regularized_variables", r.optimize.regularized},
          {"seconds", total},
          {"stage_seconds", times},
          {"chain_end", r.chain_end}};
}

nlohmann::json levelsJson(const std::vector<GeometryImage>& levels) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t k = 0; k < levels.size(); ++k) {
    const ReconstructionStats r = measureReconstruction(levels[k]);
    nlohmann::json level = {{"level", k},
                            {"width", levels[k].width},
                            {"height", levels[k].height},
                            {"defined_samples", r.defined_samples},
                            {"triangles", r.triangles},
                            {"error_rms", nullptr},
                            {"error_max", nullptr}};
    if (const auto& e = levels[k].error) {
      level["error_rms"] = e->rms;
      level["error_max"] = e->max;
    }
    out.push_back(std::move(level));
  }
  return out;
}

nlohmann::json finiteOrNull(double x) { return number(x); }

void printJson(const nlohmann::json& value) {
  std::printf("%s\n", value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
}

}  // namespace mcgim
