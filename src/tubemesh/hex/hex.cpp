// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/hex.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "tubemesh/core/alongside.h"
#include "tubemesh/core/error.h"
#include "tubemesh/hex/initial_volume.h"
#include "tubemesh/hex/relax_hexes.h"

namespace tubemesh {

namespace {

constexpr const char* kStage = "hex";

// Hexes under this get their inner corners moved (relax_hexes.h).  Where a junction's crotch or a
// tight bend bends the wall within a few cells, the averaging leaves a cell next to the wall
// sheared flat (gmsh_cerebral 0.01, the coronary phantom -0.01 before).  0.4 rather than 0.3 lifts
// the O-grid's junction cells (the carotid's worst 0.39 -> 0.47, bypass_v2012a's 0.30 -> 0.40).
constexpr double kRelaxBelow = 0.4;
constexpr int kRelaxRounds = 10;

// Sweeps of mend_solver_faces at most (each stops early once no face fails, or none was mended).
constexpr int kMendRounds = 5;

// The automatic levels also want the enclosed volume this close to the input's (one level leaves
// the control net's corners standing out by 1.2 to 1.8 % of the volume on the synthetic tubes).
constexpr double kVolumeTarget = 0.01;

// The cells' face lists are indexed by int, 30 entries per hex: far below 2^31 at this count.
constexpr std::size_t kMostHexes = 50'000'000;

double signed_volume(const Vec3& a, const Vec3& b, const Vec3& c) {
  return a.dot(b.cross(c)) / 6.0;
}

double boundary_volume(const std::vector<Vec3>& p, const std::vector<std::array<int, 4>>& quads) {
  double volume = 0.0;
  for (const auto& [a, b, c, d] : quads) volume += signed_volume(p[a], p[b], p[c]) + signed_volume(p[a], p[c], p[d]);
  return volume;
}

/// The quads of one patch (all of them when `which` < 0) with only their own points.
QuadMesh compacted(const std::vector<Vec3>& points, const std::vector<std::array<int, 4>>& quads,
                   const std::vector<int>& patch, int which) {
  QuadMesh selected;
  std::vector<int> index(points.size(), -1);
  for (std::size_t q = 0; q < quads.size(); ++q) {
    if (which >= 0 && patch[q] != which) continue;
    std::array<int, 4> corners{};
    for (int k = 0; k < 4; ++k) {
      int& at = index[quads[q][k]];
      if (at < 0) {
        at = static_cast<int>(selected.points.size());
        selected.points.push_back(points[quads[q][k]]);
      }
      corners[k] = at;
    }
    selected.quads.push_back(corners);
  }
  return selected;
}

/// The wall's symmetric Hausdorff distance to the trimmed input.
DistanceResult wall_distance(const std::vector<Vec3>& points, const std::vector<std::array<int, 4>>& quads,
                             const std::vector<int>& patch, const TriangleMesh& input, const SurfaceLocator& locator) {
  return symmetric_hausdorff(triangulated(compacted(points, quads, patch, 0)), input, locator);
}

/// HexResult::defects of a finished, measured mesh.
std::vector<std::string> mesh_defects(const HexResult& hex, const HexOptions& options) {
  std::vector<std::string> defects;
  char text[320];
  if (hex.quality.inverted > 0) {
    const auto worst = std::min_element(hex.scaled_jacobian.begin(), hex.scaled_jacobian.end());
    const std::size_t h = static_cast<std::size_t>(worst - hex.scaled_jacobian.begin());
    Vec3 centre = Vec3::Zero();
    for (int v : hex.mesh.hexes[h]) centre += hex.mesh.points[v] / 8.0;
    std::snprintf(text, sizeof text, "%zu of %zu hexes inverted, the worst (scaled Jacobian %.3f) at %s in branch %d",
                  hex.quality.inverted, hex.mesh.hexes.size(), *worst, format_position(centre).c_str(),
                  hex.hex_branch[h]);
    defects.emplace_back(text);
  }
  if (hex.distance.relative > options.max_wall_distance) {
    std::snprintf(text, sizeof text,
                  "the wall is up to %.2f %% of the diagonal from the input (at most %.2f %% allowed), at %s",
                  100.0 * hex.distance.relative, 100.0 * options.max_wall_distance,
                  format_position(hex.distance.farthest).c_str());
    defects.emplace_back(text);
  }
  const FaceChecks& faces = hex.faces;
  if (faces.non_manifold_faces > 0) {
    std::snprintf(text, sizeof text, "%zu face(s) used by more than two hexes or twice in one sense",
                  faces.non_manifold_faces);
    defects.emplace_back(text);
  }
  if (faces.negative_face_tets > 0) {
    std::snprintf(text, sizeof text,
                  "%zu face(s) that cannot be split into tetrahedra of positive volume with their cells' "
                  "centres (a solver's face tets), the first at %s",
                  faces.negative_face_tets, format_position(faces.first_negative_face_tet_at).c_str());
    defects.emplace_back(text);
  }
  if (faces.non_orthogonality_errors > 0) {
    std::snprintf(text, sizeof text, "%zu face(s) at 90 degrees of non-orthogonality or more, the worst (%.1f) at %s",
                  faces.non_orthogonality_errors, faces.max_non_orthogonality,
                  format_position(faces.worst_non_orthogonal_at).c_str());
    defects.emplace_back(text);
  }
  return defects;
}

/// HexResult::warnings: what OpenFOAM's checkMesh -allGeometry fails but solvers run with.
std::vector<std::string> mesh_warnings(const HexResult& hex) {
  std::vector<std::string> warnings;
  char text[320];
  const FaceChecks& faces = hex.faces;
  if (faces.concave_cells > 0) {
    std::snprintf(text, sizeof text,
                  "%zu concave hex(es) (another face's centre not behind a face's plane), the first at %s",
                  faces.concave_cells, format_position(faces.first_concave_at).c_str());
    warnings.emplace_back(text);
  }
  if (faces.small_determinant_cells > 0) {
    std::snprintf(text, sizeof text,
                  "%zu hex(es) whose faces inside the volume span space poorly (cell determinant under %g: thin "
                  "slabs), the first at %s",
                  faces.small_determinant_cells, kSmallDeterminant,
                  format_position(faces.first_small_determinant_at).c_str());
    warnings.emplace_back(text);
  }
  if (faces.skewed_faces > 0) {
    std::snprintf(text, sizeof text, "%zu face(s) with a skewness over %.0f, the worst (%.2f) at %s",
                  faces.skewed_faces, kHighSkewness, faces.max_skewness, format_position(faces.most_skewed_at).c_str());
    warnings.emplace_back(text);
  }
  if (faces.severely_non_orthogonal > 0) {
    std::snprintf(text, sizeof text, "%zu face(s) over %.0f degrees of non-orthogonality, the worst (%.1f) at %s",
                  faces.severely_non_orthogonal, kSevereNonOrthogonality, faces.max_non_orthogonality,
                  format_position(faces.worst_non_orthogonal_at).c_str());
    warnings.emplace_back(text);
  }
  return warnings;
}

/// Moves every wall point (patch 0, off the rims) along its normal by 4 / (3 n) of the sum of its
/// n wall edges' sagittas, (n_w - n_v) . (w - v) / 8, signed by the wall's bend: a flat quad
/// between points on a curved wall lies inside it (outside where it is concave) by 2/3 of its
/// edges' sagitta on average, so the moved wall encloses what the curved one does.  On a tube of
/// N quads around, the points move out by (pi / N)^2 / 3 of the radius, as an equal-area polygon's.
void offset_for_chords(SubdividedMesh& mesh) {
  std::vector<Vec3>& points = mesh.points;
  const std::vector<Vec3> normal = wall_normals(mesh);
  std::vector<std::pair<int, int>> edges;
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q)
    if (mesh.boundary_patch[q] == 0)
      for (int k = 0; k < 4; ++k)
        edges.emplace_back(std::minmax(mesh.boundary.quads[q][k], mesh.boundary.quads[q][(k + 1) % 4]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<double> sagitta_sum(points.size(), 0.0);
  std::vector<int> valence(points.size(), 0);
  for (const auto& [a, b] : edges) {
    const double sagitta = (normal[b] - normal[a]).dot(points[b] - points[a]) / 8.0;
    for (int v : {a, b}) {
      sagitta_sum[v] += sagitta;
      ++valence[v];
    }
  }
  for (std::size_t v = 0; v < points.size(); ++v)
    if (mesh.point_label[v] == 0 && valence[v] > 0) points[v] += 4.0 / (3.0 * valence[v]) * sagitta_sum[v] * normal[v];
}

}  // namespace

QuadMesh compact_boundary(const HexResult& hex) {
  QuadMesh boundary = compacted(hex.mesh.points, hex.boundary.quads, hex.boundary_patch, -1);
  boundary.attributes.cell_data = hex.boundary.attributes.cell_data;
  return boundary;
}

HexResult build_hex_mesh(const RefinedSurface& surface, const DecompositionResult& decomposition,
                         const HexOptions& options, const SurfaceLocator* trimmed_input,
                         const WhileMeasuring& while_measuring) {
  if (options.radial < 0 || options.radial > 64)
    throw InvalidInputError(
        kStage, "the O-grid ring's layers must be between 0 (automatic) and 64, not " + std::to_string(options.radial));
  if (options.levels < 0 || options.levels > 5)
    throw InvalidInputError(
        kStage, "the subdivision levels must be between 0 (automatic) and 5, not " + std::to_string(options.levels));
  if (options.min_levels < 1 || options.min_levels > options.max_levels)
    throw InvalidInputError(kStage, "the fewest automatic levels must be between 1 and the most (" +
                                        std::to_string(options.max_levels) + "), not " +
                                        std::to_string(options.min_levels));
  if (options.max_levels < 1 || options.max_levels > 5)
    throw InvalidInputError(
        kStage, "the most subdivision levels must be between 1 and 5, not " + std::to_string(options.max_levels));
  if (options.max_hexes < 1 || options.max_hexes > kMostHexes)
    throw InvalidInputError(kStage, "the most hexes must be between 1 and " + std::to_string(kMostHexes) + ", not " +
                                        std::to_string(options.max_hexes));
  if (!(options.max_distance > 0.0 && options.max_distance < 0.1))
    throw InvalidInputError(kStage,
                            "the levels' aim for the wall's distance must be in (0, 0.1) of the diagonal, not " +
                                std::to_string(options.max_distance));
  if (!(options.max_wall_distance > 0.0 && options.max_wall_distance < 0.1))
    throw InvalidInputError(kStage, "the wall's largest distance must be in (0, 0.1) of the diagonal, not " +
                                        std::to_string(options.max_wall_distance));
  check_wall_layer_options(options.layers);
  const auto start = std::chrono::steady_clock::now();
  HexResult result;
  result.diagonal = surface.fit.diagonal;
  int radial = options.radial;
  if (radial == 0) {
    // The ring's cells half as thick as the median branch's wall quads are wide: the flow's
    // gradients are steepest at the wall (Hagen-Poiseuille on the tube: -2.3 % with one layer at
    // 12 around, -0.5 % with two).  From the sizes the counts aim at, not from the counts: the
    // median of the integer counts moved between 14 and 16 on gmsh_cerebral remeshed, and with
    // it the ring between 2 and 3 layers.
    const ParameterizationResult& sizes = surface.parameterization;
    radial = std::max(1, static_cast<int>(std::lround(sizes.median_circumference * (1.0 - kCoreScale) /
                                                      (std::numbers::pi * sizes.element_size))));
  }
  InitialVolume volume = initial_volume(surface, decomposition, radial);
  result.core = volume.core_hexes > 0 ? "ogrid" : "fan";
  result.fan_reason = surface.parameterization.fan_reason;
  result.radial_layers = volume.core_hexes > 0 ? radial : 0;
  result.initial_hexes = volume.shell_hexes + volume.core_hexes;
  result.initial_prisms = volume.prisms;
  result.initial_tetrahedra = volume.tetrahedra;

  // Every cell of the initial volume makes one hex per corner.
  std::size_t next_count = 8 * static_cast<std::size_t>(result.initial_hexes) +
                           6 * static_cast<std::size_t>(volume.prisms) +
                           4 * static_cast<std::size_t>(volume.tetrahedra);
  const int wanted = options.levels > 0 ? options.levels : options.max_levels;
  SubdividedMesh mesh;
  CellComplex cells = std::move(volume.cells);
  double measuring_seconds = 0.0;
  SubdividedMesh coarser;  // the level before, kept while the levels are automatic
  int coarser_relaxed = 0;
  const double input_volume = enclosed_volume(decomposition.mesh);
  // The wall's points of poor hexes slide on the trimmed input (relax_hexes.h), which the
  // distance is measured to.
  std::optional<SurfaceLocator> own_locator;
  if (!trimmed_input) trimmed_input = &own_locator.emplace(decomposition.mesh);
  trimmed_input->require_indexes(decomposition.mesh, kStage, "the trimmed input");
  const std::function<Vec3(const Vec3&)> onto_wall = [&](const Vec3& p) {
    return trimmed_input->nearest({p}).front().point;
  };
  for (int level = 1; level <= wanted; ++level) {
    if (next_count > options.max_hexes) {
      if (options.levels == 0 && level > 1) {
        char text[240];
        std::snprintf(text, sizeof text,
                      "level %d would make %zu hexes, more than the most allowed (%zu, --max-hexes); the wall stays "
                      "%.3f %% of the diagonal from the input",
                      level, next_count, options.max_hexes, 100.0 * result.level_distance.back());
        result.levels_stopped = text;
        break;
      }
      throw InvalidInputError(kStage, "subdivision level " + std::to_string(level) + " would make " +
                                          std::to_string(next_count) + " hexes, more than the most allowed (" +
                                          std::to_string(options.max_hexes) + "); " +
                                          (level > 1 ? "ask for fewer levels" : "mesh the surface less densely"));
    }
    if (level > 1) {
      if (options.levels == 0) coarser = mesh;
      cells = as_complex(std::move(mesh));
    }
    mesh = subdivide(cells);
    // Relaxed at every level, so the next one starts from the better cells (gmsh_aorta2's worst
    // 0.05 -> 0.07, the coronary phantom's 0.09 -> 0.11, against relaxing the last level only).
    coarser_relaxed = result.relaxed_points;
    result.relaxed_points +=
        relax_poor_hexes(mesh.points, mesh.hexes, mesh.point_label, kRelaxBelow, kRelaxRounds, onto_wall);
    result.levels = level;
    next_count = 8 * mesh.hexes.size();
    if (options.levels > 0) continue;
    const auto measuring = std::chrono::steady_clock::now();
    result.level_distance.push_back(
        wall_distance(mesh.points, mesh.boundary.quads, mesh.boundary_patch, decomposition.mesh, *trimmed_input)
            .relative);
    measuring_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - measuring).count();
    const double now = result.level_distance.back();
    const double volume_error = std::abs(boundary_volume(mesh.points, mesh.boundary.quads) / input_volume - 1.0);
    result.level_volume_error.push_back(volume_error);
    char text[240];
    if (level < options.min_levels) continue;
    const bool met = now <= options.max_distance && volume_error <= kVolumeTarget;
    // The wall nears the fitted surface, not the input: a level takes 8 x the hexes for a wall a
    // few percent closer.  The level before is kept unless this one meets a limit it missed: when
    // this one brings the wall less than 5 % closer (this comes before the aim, since a level
    // that only just crosses the aim would otherwise take 8 x the hexes for it), and when this
    // one is the last and still misses the aim (gmsh_aorta2: 0.441 -> 0.409 %, aim 0.4 %).
    const bool stalled = level > 1 && now > 0.95 * result.level_distance[level - 2];
    const bool missed_at_last = level == wanted && !met;
    const double before = level > 1 ? result.level_distance[level - 2] : 0.0;
    const double before_volume = level > 1 ? result.level_volume_error[level - 2] : 0.0;
    const bool keep_before = (stalled || missed_at_last) && level - 1 >= options.min_levels &&
                             (before <= options.max_wall_distance || now > options.max_wall_distance) &&
                             (before_volume <= kVolumeTarget || volume_error > kVolumeTarget);
    if (met && !keep_before) {
      std::snprintf(text, sizeof text,
                    "level %d: the wall within %.3f %% of the diagonal (aim %.3f %%) and the volume within %.2f %% "
                    "(aim 1 %%)",
                    level, 100.0 * now, 100.0 * options.max_distance, 100.0 * volume_error);
      result.levels_stopped = text;
      break;
    }
    if (stalled || keep_before) {
      if (stalled)
        std::snprintf(text, sizeof text,
                      "level %d brought the wall less than 5 %% closer (%.3f -> %.3f %% of the diagonal): the fitted "
                      "surface is as close as it gets%s",
                      level, 100.0 * before, 100.0 * now, keep_before ? "; level before kept" : "");
      else
        std::snprintf(text, sizeof text,
                      "level %d, the most, misses the aim too (the wall %.3f -> %.3f %% of the diagonal, aim %.3f %%; "
                      "the volume %.2f -> %.2f %% off): level before kept",
                      level, 100.0 * before, 100.0 * now, 100.0 * options.max_distance, 100.0 * before_volume,
                      100.0 * volume_error);
      result.levels_stopped = text;
      if (keep_before) {
        mesh = std::move(coarser);
        result.levels = level - 1;
        result.relaxed_points = coarser_relaxed;
      }
      break;
    }
    if (level == wanted) {
      std::snprintf(text, sizeof text, "the most levels (%d): the wall %.3f %%, the volume %.2f %% off", wanted,
                    100.0 * now, 100.0 * volume_error);
      result.levels_stopped = text;
    }
  }
  if (options.levels > 0) result.levels_stopped = "the levels asked for";
  cells = {};
  // The boundary onto the limit surface, which the fit made close to the input: the subdivided
  // wall lies off it (outside a convex wall: the tube's radius 0.12 % too large at the defaults,
  // -0.5 % in Hagen-Poiseuille's pressure gradient); then the wall's points out by the chords'
  // sagitta, so that its flat quads enclose the curved wall's volume (on the limit, 48 quads
  // around the tube left it 0.16 % narrower, +0.55 %).  The poor hexes that made relax again.
  std::vector<Vec3> limit = limit_positions(mesh);
  for (std::size_t v = 0; v < limit.size(); ++v)
    result.limit_deviation = std::max(result.limit_deviation, (limit[v] - mesh.points[v]).norm());
  mesh.points = std::move(limit);
  offset_for_chords(mesh);
  result.relaxed_points +=
      relax_poor_hexes(mesh.points, mesh.hexes, mesh.point_label, kRelaxBelow, kRelaxRounds, onto_wall);
  result.mended = mend_solver_faces(mesh.points, mesh.hexes, mesh.point_label, kMendRounds);
  if (options.layers.layers > 0) {
    const auto wall_quads =
        static_cast<std::size_t>(std::count(mesh.boundary_patch.begin(), mesh.boundary_patch.end(), 0));
    const std::size_t count = mesh.hexes.size() + static_cast<std::size_t>(options.layers.layers) * wall_quads;
    if (count > options.max_hexes)
      throw InvalidInputError(kStage, std::to_string(options.layers.layers) + " wall layers would make " +
                                          std::to_string(count) + " hexes, more than the most allowed (" +
                                          std::to_string(options.max_hexes) + ")");
    result.layers = add_wall_layers(mesh, decomposition.centerline.graph, options.layers);
    // Thin layers against a warped wall quad can fail the face tets where the hex did not: the
    // layers' points move there (their thickness measured again after).
    MendedFaces again = mend_solver_faces(mesh.points, mesh.hexes, mesh.point_label, kMendRounds);
    result.layers.mended_before = again.failing_before;
    result.layers.mended_after = again.failing_after;
    measure_wall_layers(mesh.points, mesh.hexes, result.layers);
    result.faces = std::move(again.checks);
  } else {
    result.faces = std::move(result.mended.checks);
  }
  result.mended.checks = {};
  result.volume = boundary_volume(mesh.points, mesh.boundary.quads);
  result.extensions.first_quad = mesh.boundary.quads.size();
  if (options.extensions.any()) {
    result.extensions = add_flow_extensions(mesh, volume.end_patches, options.extensions);
    if (mesh.hexes.size() > options.max_hexes)
      throw InvalidInputError(kStage, "the flow extensions make " + std::to_string(mesh.hexes.size()) +
                                          " hexes, more than the most allowed (" + std::to_string(options.max_hexes) +
                                          ")");
  }
  result.subdivision_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() - measuring_seconds;

  result.mesh.points = std::move(mesh.points);
  result.mesh.hexes = std::move(mesh.hexes);
  result.hex_branch = std::move(mesh.hex_branch);
  result.scaled_jacobian = scaled_jacobians(result.mesh);
  result.quality = summarize(result.scaled_jacobian);
  result.mesh.attributes.cell_data.push_back(
      {"BranchId", std::vector<std::int32_t>(result.hex_branch.begin(), result.hex_branch.end())});
  result.mesh.attributes.cell_data.push_back({"ScaledJacobian", result.scaled_jacobian});

  result.boundary = std::move(mesh.boundary);
  result.boundary.points = result.mesh.points;
  result.boundary_patch = std::move(mesh.boundary_patch);
  result.boundary.attributes.cell_data.push_back(
      {"PatchId", std::vector<std::int32_t>(result.boundary_patch.begin(), result.boundary_patch.end())});
  result.ends = end_patches(result.mesh.points, result.boundary.quads, result.boundary_patch, volume.end_patches);
  if (options.extensions.any()) result.faces = check_faces(result.mesh);  // the joints and the new cells
  result.input_volume = input_volume;
  // Measured again: the levels measured the wall before it went onto the limit surface.
  run_alongside(
      [&] {
        if (while_measuring) while_measuring(result);
      },
      [&] {
        const auto fitted = static_cast<std::ptrdiff_t>(result.extensions.first_quad);
        result.distance =
            wall_distance(result.mesh.points, {result.boundary.quads.begin(), result.boundary.quads.begin() + fitted},
                          {result.boundary_patch.begin(), result.boundary_patch.begin() + fitted}, decomposition.mesh,
                          *trimmed_input);
      });
  result.defects = mesh_defects(result, options);
  result.warnings = mesh_warnings(result);
  for (const EndExtension& extension : result.extensions.ends)
    if (!extension.shortened.empty()) result.warnings.push_back(extension.shortened);
  return result;
}

}  // namespace tubemesh
