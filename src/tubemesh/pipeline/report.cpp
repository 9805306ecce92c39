// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/pipeline/report.h"

#include <map>

#include <algorithm>

#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

nlohmann::json vector_json(const Vec3& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

/// A position, in the frame positions are shown in (the input's; see ShownFrame).
nlohmann::json position_json(const Vec3& p) {
  return vector_json(shown_position(p));
}

nlohmann::json min_median_max(double min, double median, double max) {
  return {{"min", min}, {"median", median}, {"max", max}};
}

/// A hex mesh's scaled Jacobian: min, median, max and the fraction above 0.5.
nlohmann::json hex_quality_json(const QualitySummary& quality) {
  nlohmann::json json = min_median_max(quality.min, quality.median, quality.max);
  json["fraction_above_0.5"] = quality.fraction_above_half;
  return json;
}

}  // namespace

nlohmann::json input_report(const std::filesystem::path& input, const RepairResult& repaired) {
  nlohmann::json repairs = nlohmann::json::array();
  for (const RepairRecord& r : repaired.repairs)
    repairs.push_back({{"kind", r.kind}, {"count", r.count}, {"detail", r.detail}});
  nlohmann::json ends = nlohmann::json::array();
  int open = 0;
  int caps = 0;
  for (const VesselEnd& end : repaired.ends) {
    const bool is_open = end.kind == VesselEnd::Kind::open;
    (is_open ? open : caps)++;
    ends.push_back({{"kind", is_open ? "open" : "cap"},
                    {"centre", position_json(end.centre)},
                    {"normal", vector_json(shown_direction(end.normal))},
                    {"radius", end.radius},
                    {"wall_reach", is_open ? nlohmann::json(end.wall_reach) : nlohmann::json()},
                    {"rim_vertices", end.rim.size()},
                    {"cap_triangles", end.cap_triangles.size()}});
  }
  return {{"path", input.string()},
          {"input_points", repaired.input_points},
          {"input_polygons", repaired.input_polygons},
          {"triangles", repaired.mesh.triangles.size()},
          {"vertices", repaired.mesh.points.size()},
          {"open_ends", open},
          {"caps", caps},
          {"genus", repaired.genus},
          {"bbox_diagonal", repaired.bbox_diagonal},
          {"repairs", repairs},
          {"ends", ends}};
}

nlohmann::json centerline_report(const CenterlineResult& centerline) {
  const CenterlineGraph& graph = centerline.graph;
  nlohmann::json valences = nlohmann::json::object();
  for (const auto& [valence, count] : centerline.junction_valences) valences[std::to_string(valence)] = count;
  return {{"branches", centerline.branches.size()},
          {"junctions", node_count(graph, NodeType::junction)},
          {"ends", node_count(graph, NodeType::vessel_end)},
          {"blind_ends", node_count(graph, NodeType::blind_end)},
          {"loops", loop_count(graph)},
          {"junction_valences", valences},
          {"nodes", graph.nodes.size()},
          {"raw_skeleton_ends", centerline.raw_skeleton_ends}};
}

nlohmann::json decomposition_report(const DecompositionResult& decomposition) {
  nlohmann::json branches = nlohmann::json::array();
  double patch_area = 0.0;
  for (const BranchPatch& patch : decomposition.branches) {
    nlohmann::json contours = nlohmann::json::array();
    for (const Contour& c : patch.contours) {
      nlohmann::json segments = nlohmann::json::array();
      for (const ContourSegment& s : c.segments) segments.push_back({{"neighbour", s.neighbour}, {"length", s.length}});
      contours.push_back({{"kind", c.kind == ContourKind::junction     ? "junction"
                                   : c.kind == ContourKind::vessel_end ? "vessel_end"
                                                                       : "blind_cap"},
                          {"length", c.length},
                          {"turning_angle", c.turning_angle},
                          {"segments", segments}});
    }
    branches.push_back({{"triangles", patch.triangles.size()},
                        {"cap_triangles", patch.cap_triangles.size()},
                        {"area", patch.area},
                        {"contours", contours}});
    patch_area += patch.area;
  }
  return {{"branches", decomposition.branches.size()},
          {"triangles", decomposition.mesh.triangles.size()},
          {"trimmed_area", decomposition.trimmed_area},
          {"removed_area", decomposition.removed_area},
          {"end_depths_radius", decomposition.end_depths},
          {"patch_area", patch_area},
          {"merged_junctions", decomposition.merged_junctions},
          {"reattached_branches", decomposition.reattached_branches},
          {"patches", branches}};
}

nlohmann::json parameterization_report(const ParameterizationResult& parameterization) {
  nlohmann::json branches = nlohmann::json::array();
  int clamped = 0;
  for (const BranchParameterization& branch : parameterization.branches) {
    branches.push_back({{"u_intervals", branch.u_intervals()},
                        {"v_intervals", branch.v_intervals},
                        {"circumference", branch.circumference},
                        {"block", {branch.block_side, branch.v_intervals / 2 - branch.block_side}},
                        {"twist", branch.twist}});
    clamped += branch.clamped_weights;
  }
  return {{"element_size", parameterization.element_size},
          {"segments", parameterization.segment_intervals.size()},
          {"clamped_weights", clamped},
          {"core", parameterization.fan_reason.empty() ? "ogrid" : "fan"},
          {"fan_reason", parameterization.fan_reason},
          {"branches", branches}};
}

nlohmann::json quad_report(const QuadResult& quad) {
  const QualitySummary quality = summarize(scaled_jacobians(quad.mesh));
  const QuadTopology topology = quad_topology(quad.mesh);
  const auto cap_quads = std::count(quad.quad_on_cap.begin(), quad.quad_on_cap.end(), true);
  return {{"count", quad.mesh.quads.size()},
          {"points", quad.mesh.points.size()},
          {"cap_quads", cap_quads},
          {"relaxed_points", quad.relaxed_points},
          {"scaled_jacobian", min_median_max(quality.min, quality.median, quality.max)},
          {"inverted", quality.inverted},
          {"boundary_loops", topology.boundary_loops},
          {"non_manifold_edges", topology.non_manifold_edges},
          {"misoriented_edges", topology.misoriented_edges}};
}

nlohmann::json surface_report(const RefinedSurface& surface, const SurfaceOptions& options) {
  const SurfaceResult& fit = surface.fit;
  const QualitySummary quality = summarize(scaled_jacobians(fit.sampled));
  const QuadTopology topology = quad_topology(fit.sampled);
  const double diagonal = fit.diagonal;
  return {{"count", fit.sampled.quads.size()},
          {"control_quads", fit.control.quads.size()},
          {"control_points", fit.control.points.size()},
          {"refinement",
           {{"max_distance_relative", options.max_distance},
            {"rounds", surface.rounds},
            {"inserted_rows", surface.inserted_rows},
            {"densifications", surface.densifications},
            {"densifications_tried", surface.densifications_tried},
            {"branch_density", surface.branch_density},
            {"max_quad_error_relative", surface.max_quad_error_relative}}},
          {"levels", options.levels},
          {"iterations", fit.iterations},
          {"fit_s", fit.fit_seconds},
          {"tolerance_relative", options.tolerance},
          {"max_fit_error_relative", fit.max_fit_error / diagonal},
          {"approximation_rounds", fit.approximation_rounds},
          {"max_sample_distance_relative", fit.max_sample_distance / diagonal},
          {"scaled_jacobian", min_median_max(quality.min, quality.median, quality.max)},
          {"inverted", quality.inverted},
          {"boundary_loops", topology.boundary_loops},
          {"non_manifold_edges", topology.non_manifold_edges},
          {"hausdorff_relative", surface.distance.relative},
          {"hausdorff_forward_relative", surface.distance.forward / diagonal},
          {"hausdorff_backward_relative", surface.distance.backward / diagonal}};
}

namespace {

nlohmann::json layers_report(const WallLayersResult& layers, const WallLayerOptions& options) {
  nlohmann::json branches = nlohmann::json::array();
  for (const BranchLayers& b : layers.branches)
    branches.push_back({{"branch", b.branch},
                        {"wall_quads", b.wall_quads},
                        {"first_layer_within_10_percent", b.within_tenth},
                        {"first_layer", min_median_max(b.first_min, b.first_median, b.first_max)},
                        {"first_layer_over_requested", min_median_max(b.ratio_min, b.ratio_median, b.ratio_max)},
                        {"growth", min_median_max(b.growth_min, b.growth_median, b.growth_max)}});
  const char* requested = options.first_layer > 0.0          ? "absolute"
                          : options.first_layer_radius > 0.0 ? "x local radius"
                                                             : "graded through the wall hex";
  return {{"count", layers.layers},
          {"growth_requested", options.growth},
          {"first_layer_requested", options.first_layer > 0.0 ? options.first_layer : options.first_layer_radius},
          {"first_layer_requested_as", requested},
          {"split_hexes", layers.split_hexes},
          {"wall_quads", layers.wall_quads},
          {"first_layer_within_10_percent", layers.within_tenth},
          {"deepened_points", layers.deepened_points},
          {"squeezed_points", layers.squeezed_points},
          {"thickened_points", layers.thickened_points},
          {"mended_hexes_before", layers.mended_before},
          {"mended_hexes_after", layers.mended_after},
          {"branches", branches}};
}

}  // namespace

nlohmann::json hex_report(const HexResult& hex, const HexOptions& options,
                          const std::vector<std::string>& patch_names) {
  const QualitySummary& quality = hex.quality;
  const double diagonal = hex.diagonal;
  nlohmann::json ends = nlohmann::json::array();
  for (const EndPatch& end : hex.ends) {
    nlohmann::json extension = nullptr;
    for (const EndExtension& e : hex.extensions.ends)
      if (e.patch == end.patch)
        extension = {
            {"requested", e.requested}, {"length", e.length}, {"layers", e.layers}, {"shortened", e.shortened}};
    ends.push_back({{"patch", end.patch},
                    {"name", patch_names.at(end.patch)},
                    {"vessel_end", end.vessel_end},
                    {"quads", end.quads},
                    {"area", end.area},
                    {"centre", position_json(end.centre)},
                    {"normal", vector_json(shown_direction(end.normal))},
                    {"extension", extension}});
  }
  return {{"count", hex.mesh.hexes.size()},
          {"points", hex.mesh.points.size()},
          {"inverted", quality.inverted},
          {"scaled_jacobian", hex_quality_json(quality)},
          {"levels", hex.levels},
          {"levels_requested", options.levels},
          {"levels_stopped", hex.levels_stopped},
          {"core", hex.core},
          {"fan_reason", hex.fan_reason},
          {"radial_layers", hex.radial_layers},
          {"initial_hexes", hex.initial_hexes},
          {"initial_prisms", hex.initial_prisms},
          {"initial_tetrahedra", hex.initial_tetrahedra},
          {"boundary_quads", hex.boundary.quads.size()},
          {"relaxed_points", hex.relaxed_points},
          {"mended_faces",
           {{"failing_hexes_before", hex.mended.failing_before},
            {"failing_hexes_after", hex.mended.failing_after},
            {"moved_points", hex.mended.moved_points}}},
          {"max_distance_relative", options.max_distance},
          {"level_hausdorff_relative", hex.level_distance},
          {"level_volume_error", hex.level_volume_error},
          {"max_hexes", options.max_hexes},
          {"limit_deviation_relative", hex.limit_deviation / diagonal},
          {"hausdorff_relative", hex.distance.relative},
          {"hausdorff_forward_relative", hex.distance.forward / diagonal},
          {"hausdorff_backward_relative", hex.distance.backward / diagonal},
          {"volume", hex.volume},
          {"input_volume", hex.input_volume},
          {"volume_relative_error", hex.input_volume != 0.0 ? hex.volume / hex.input_volume - 1.0 : 0.0},
          {"ends", ends},
          {"faces",
           {{"internal", hex.faces.internal_faces},
            {"boundary", hex.faces.boundary_faces},
            {"non_manifold", hex.faces.non_manifold_faces},
            {"non_orthogonality_max_deg", hex.faces.max_non_orthogonality},
            {"non_orthogonality_mean_deg", hex.faces.mean_non_orthogonality},
            {"severely_non_orthogonal", hex.faces.severely_non_orthogonal},
            {"non_orthogonality_errors", hex.faces.non_orthogonality_errors},
            {"skewness_max", hex.faces.max_skewness},
            {"skewed_faces", hex.faces.skewed_faces},
            {"negative_face_tets", hex.faces.negative_face_tets},
            {"concave_cells", hex.faces.concave_cells},
            {"small_determinant_cells", hex.faces.small_determinant_cells}}},
          {"layers", layers_report(hex.layers, options.layers)},
          {"extension_hexes", hex.extensions.hexes},
          {"max_wall_distance_relative", options.max_wall_distance},
          {"defects", hex.defects},
          {"warnings", hex.warnings},
          {"subdivision_s", hex.subdivision_seconds}};
}

nlohmann::json wall_report(const VesselWallResult& wall, const VesselWallOptions& options,
                           const std::vector<std::string>& patch_names) {
  std::map<int, int> faces;
  for (int patch : wall.boundary_patch) ++faces[patch];
  nlohmann::json patches = nlohmann::json::array();
  for (const auto& [patch, count] : faces)
    patches.push_back({{"patch", patch}, {"name", patch_names.at(patch)}, {"quads", count}});
  const QualitySummary& quality = wall.quality;
  return {
      {"count", wall.mesh.hexes.size()},
      {"points", wall.mesh.points.size()},
      {"layers", wall.layers},
      {"shared_points", wall.shared_points},
      {"thickness_requested", options.thickness > 0.0 ? nlohmann::json(options.thickness) : nlohmann::json(nullptr)},
      {"thickness_radius_requested",
       options.thickness_radius > 0.0 ? nlohmann::json(options.thickness_radius) : nlohmann::json(nullptr)},
      {"thickness_min", wall.requested_min},
      {"thickness_max", wall.requested_max},
      {"thickness_ratio_min", wall.ratio_min},
      {"thickness_ratio_max", wall.ratio_max},
      {"thickness_worst_at", position_json(wall.worst_ratio_at)},
      {"thickness_inner_ratio_min", wall.inner_ratio_min},
      {"thickness_inner_ratio_max", wall.inner_ratio_max},
      {"inverted", quality.inverted},
      {"scaled_jacobian", hex_quality_json(quality)},
      {"thinned_points", wall.thinned_points},
      {"overlapping_points", wall.overlapping_points},
      {"patches", patches},
      {"defects", wall.defects},
      {"warnings", wall.warnings}};
}

nlohmann::json timings_report(const Timings& timings) {
  nlohmann::json timing = nlohmann::json::object();
  // A stage run twice (a second core) counts both runs.
  for (const auto& [stage, seconds] : timings) timing[stage] = timing.value(stage, 0.0) + seconds;
  return timing;
}

}  // namespace tubemesh
