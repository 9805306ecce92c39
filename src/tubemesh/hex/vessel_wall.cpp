// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/vessel_wall.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>

#include "tubemesh/core/error.h"
#include "tubemesh/quality/distance.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "wall";
constexpr int kMostLayers = 64;
// Passes of neighbour averaging of the local radius: the distance to the centerline kinks where
// the nearest centerline edge changes (at junctions most).
constexpr int kRadiusSmoothing = 5;
// Passes of neighbour averaging of the offset directions.
constexpr int kDirectionSmoothing = 2;
// The wall's hexes keep a scaled Jacobian of this; the offsets of the points of those that do
// not shrink by kThinning a round, spread over their neighbours, at most kThinningRounds rounds.
constexpr double kLeastQuality = 0.3;
constexpr double kThinning = 0.8;
constexpr int kThinningRounds = 20;
// Rounds of correcting the offsets by the thickness measured.
constexpr int kThicknessRounds = 3;
// The thickness the issue holds the wall to, over the one asked for.
constexpr double kThicknessTolerance = 0.02;

/// Each point's local radius: the centerline's radius (its nodes', linearly along an edge; a
/// junction's node takes the other's) at the nearest point of the nearest edge; that point's
/// distance where neither node has one.
std::vector<double> local_radii(const std::vector<Vec3>& points, const CenterlineGraph& centerline) {
  if (centerline.edges.empty())
    throw NotMeshableError(kStage,
                           "the wall's thickness is a fraction of the local radius, but the centerline has "
                           "no edge to measure it from");
  // A junction node's radius is its inscribed sphere's, wider than any of its branches.
  const auto radius_of = [](const CenterlineNode& node) { return node.type == NodeType::junction ? 0.0 : node.radius; };
  std::vector<double> radius(points.size());
  tbb::parallel_for(std::size_t{0}, points.size(), [&](std::size_t i) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : centerline.edges) {
      const Vec3 &pa = centerline.nodes[a].position, &pb = centerline.nodes[b].position;
      const Vec3 ab = pb - pa;
      const double length2 = ab.squaredNorm();
      const double t = length2 > 0.0 ? std::clamp((points[i] - pa).dot(ab) / length2, 0.0, 1.0) : 0.0;
      const double distance = (points[i] - (pa + t * ab)).norm();
      if (distance >= best) continue;
      best = distance;
      const double ra = radius_of(centerline.nodes[a]), rb = radius_of(centerline.nodes[b]);
      radius[i] = ra > 0.0 && rb > 0.0 ? (1.0 - t) * ra + t * rb : ra > 0.0 ? ra : rb > 0.0 ? rb : distance;
    }
  });
  return radius;
}

/// Half of each value and half of its neighbours' mean, `passes` times.
template <class T>
void smooth(std::vector<T>& values, const std::vector<std::vector<int>>& neighbours, int passes) {
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<T> next(values);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (neighbours[i].empty()) continue;
      T sum = values[neighbours[i][0]];
      for (std::size_t k = 1; k < neighbours[i].size(); ++k) sum += values[neighbours[i][k]];
      next[i] = 0.5 * values[i] + (0.5 / static_cast<double>(neighbours[i].size())) * sum;
    }
    values = std::move(next);
  }
}

std::string percent(double ratio) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f %%", 100.0 * ratio);
  return text;
}

/// The lumen's wall as the sheet the wall grows from: its points (each once, in the lumen's
/// order), its quads over them, and what the sweep needs of them.
struct WallSheet {
  std::vector<int> lumen_point;                 // per sheet point, the lumen's
  std::vector<Vec3> points;                     // their positions
  std::vector<std::array<int, 4>> quads;        // over the sheet's points
  std::vector<std::array<int, 4>> lumen_quads;  // the same over the lumen's
  std::vector<std::vector<int>> neighbours;     // per point, along the quads' edges
  std::vector<Vec3> area_sum;                   // per point, its quads' area vectors summed
  std::vector<std::vector<Vec3>> quad_areas;    // and each of them
  std::vector<Vec3> end_plane;                  // per point on a rim, its end's normal; else zero
  std::map<std::pair<int, int>, int> end_edge;  // the ends' edges (sheet points) -> PatchId
};

WallSheet wall_sheet(const HexResult& lumen) {
  const std::vector<Vec3>& p = lumen.mesh.points;
  const auto& quads = lumen.boundary.quads;
  WallSheet sheet;
  std::vector<int> slot(p.size(), -1);
  for (std::size_t q = 0; q < quads.size(); ++q)
    if (lumen.boundary_patch[q] == 0) {
      sheet.lumen_quads.push_back(quads[q]);
      for (int v : quads[q]) slot[v] = 0;
    }
  if (sheet.lumen_quads.empty()) throw InternalError(kStage, "the lumen has no wall quads to put a wall on");
  for (std::size_t v = 0; v < p.size(); ++v)
    if (slot[v] == 0) {
      slot[v] = static_cast<int>(sheet.points.size());
      sheet.lumen_point.push_back(static_cast<int>(v));
      sheet.points.push_back(p[v]);
    }
  const std::size_t n = sheet.points.size();
  sheet.neighbours.resize(n);
  sheet.area_sum.assign(n, Vec3::Zero());
  sheet.quad_areas.resize(n);
  sheet.end_plane.assign(n, Vec3::Zero());
  for (const auto& lumen_quad : sheet.lumen_quads) {
    const std::array<int, 4> quad{slot[lumen_quad[0]], slot[lumen_quad[1]], slot[lumen_quad[2]], slot[lumen_quad[3]]};
    sheet.quads.push_back(quad);
    const Vec3 area =
        0.5 * (sheet.points[quad[2]] - sheet.points[quad[0]]).cross(sheet.points[quad[3]] - sheet.points[quad[1]]);
    for (int k = 0; k < 4; ++k) {
      sheet.neighbours[quad[k]].push_back(quad[(k + 1) % 4]);
      sheet.neighbours[quad[(k + 1) % 4]].push_back(quad[k]);
      sheet.area_sum[quad[k]] += area;
      sheet.quad_areas[quad[k]].push_back(area);
    }
  }
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const int patch = lumen.boundary_patch[q];
    if (patch < 1) continue;
    const auto end =
        std::find_if(lumen.ends.begin(), lumen.ends.end(), [&](const EndPatch& e) { return e.patch == patch; });
    if (end == lumen.ends.end())
      throw InternalError(kStage, "vessel end " + std::to_string(patch) + " has faces but no patch");
    for (int k = 0; k < 4; ++k) {
      const int a = slot[quads[q][k]], b = slot[quads[q][(k + 1) % 4]];
      if (a >= 0) sheet.end_plane[a] = end->normal;
      if (a >= 0 && b >= 0) sheet.end_edge[std::minmax(a, b)] = patch;
    }
  }
  return sheet;
}

/// Per point, the direction the wall grows in: its quads' area vectors, smoothed over its
/// neighbours (a crotch's quads tilt apart), in the end's plane at a rim (so each ring is flat).
std::vector<Vec3> growth_directions(const WallSheet& sheet) {
  const std::size_t n = sheet.points.size();
  std::vector<Vec3> direction(n);
  for (std::size_t i = 0; i < n; ++i) direction[i] = sheet.area_sum[i].normalized();
  smooth(direction, sheet.neighbours, kDirectionSmoothing);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& e = sheet.end_plane[i];
    const Vec3 d = direction[i] - direction[i].dot(e) * e;
    if (!(d.norm() > 1e-6))
      throw NotMeshableError(kStage, "the wall has no outward direction at " + format_position(sheet.points[i]));
    direction[i] = d.normalized();
  }
  return direction;
}

/// Per point, the thickness asked for: in the input's units, or x the local radius (smoothed).
std::vector<double> requested_thickness(const WallSheet& sheet, const CenterlineGraph& centerline,
                                        const VesselWallOptions& options) {
  if (!(options.thickness_radius > 0.0)) return std::vector<double>(sheet.points.size(), options.thickness);
  std::vector<double> radius = local_radii(sheet.points, centerline);
  smooth(radius, sheet.neighbours, kRadiusSmoothing);
  for (double& r : radius) r *= options.thickness_radius;
  return radius;
}

/// Per point i, layer j of the wall: point j n + i.
std::vector<Vec3> layer_points(const WallSheet& sheet, const std::vector<Vec3>& direction,
                               const std::vector<double>& offset, int layers) {
  std::vector<Vec3> points;
  points.reserve(sheet.points.size() * static_cast<std::size_t>(layers + 1));
  for (int j = 0; j <= layers; ++j)
    for (std::size_t i = 0; i < sheet.points.size(); ++i)
      points.push_back(j == 0 ? sheet.points[i]
                              : Vec3(sheet.points[i] + (static_cast<double>(j) / layers * offset[i]) * direction[i]));
  return points;
}

/// Per quad, the least scaled Jacobian of its hexes with these offsets.
std::vector<double> least_quality(const WallSheet& sheet, const std::vector<Vec3>& direction,
                                  const std::vector<double>& offset, int layers) {
  HexMesh trial;
  trial.points = layer_points(sheet, direction, offset, layers);
  const int m = static_cast<int>(sheet.points.size());
  for (const auto& q : sheet.quads)
    for (int j = 0; j < layers; ++j)
      trial.hexes.push_back({q[0] + j * m, q[1] + j * m, q[2] + j * m, q[3] + j * m, q[0] + (j + 1) * m,
                             q[1] + (j + 1) * m, q[2] + (j + 1) * m, q[3] + (j + 1) * m});
  const std::vector<double> quality = scaled_jacobians(trial);
  std::vector<double> least(sheet.quads.size());
  for (std::size_t q = 0; q < sheet.quads.size(); ++q)
    least[q] = *std::min_element(quality.begin() + static_cast<std::ptrdiff_t>(q * layers),
                                 quality.begin() + static_cast<std::ptrdiff_t>((q + 1) * layers));
  return least;
}

/// The lumen's wall, indexed for the outer points' distance to it.  An outer point whose nearest
/// point of it faces away from the direction it grew in has run into another part of the vessel
/// (two vessels closer than twice the wall is thick: their walls overlap); where the lumen is
/// only concave, the nearest faces along.
class InnerFace {
 public:
  explicit InnerFace(const WallSheet& sheet) : surface_(as_triangles(sheet)), locator_(surface_) {}
  [[nodiscard]] std::vector<SurfacePoint> nearest(const std::vector<Vec3>& points) const {
    return locator_.nearest(points);
  }
  [[nodiscard]] bool elsewhere(const SurfacePoint& nearest, const Vec3& direction) const {
    const auto& [a, b, c] = surface_.triangles[static_cast<std::size_t>(nearest.triangle)];
    const auto& p = surface_.points;
    return (p[b] - p[a]).cross(p[c] - p[a]).dot(direction) < 0.0;
  }

 private:
  static TriangleMesh as_triangles(const WallSheet& sheet) {
    QuadMesh quads;
    quads.points = sheet.points;
    quads.quads = sheet.quads;
    return triangulated(quads);
  }
  TriangleMesh surface_;
  SurfaceLocator locator_;
};

/// Per point, how far along its direction the outer face lies: the thickness normal to its quads
/// (the offset lengthened by their tilt), then corrected by the outer point's distance to the
/// lumen's wall as measured (where the wall is concave the nearest point of it is the point
/// itself, not its quads' planes).
std::vector<double> offsets_for(const WallSheet& sheet, const InnerFace& inner, const std::vector<Vec3>& direction,
                                const std::vector<double>& thickness) {
  const std::size_t n = sheet.points.size();
  std::vector<double> offset(n);
  for (std::size_t i = 0; i < n; ++i) {
    double cosine = 0.0, total = 0.0;
    for (const Vec3& a : sheet.quad_areas[i]) {
      cosine += direction[i].dot(a);
      total += a.norm();
    }
    offset[i] = thickness[i] / std::max(0.5, cosine / total);
  }
  std::vector<Vec3> outer(n);
  for (int round = 0; round < kThicknessRounds; ++round) {
    for (std::size_t i = 0; i < n; ++i) outer[i] = sheet.points[i] + offset[i] * direction[i];
    const std::vector<SurfacePoint> nearest = inner.nearest(outer);
    for (std::size_t i = 0; i < n; ++i) {
      const double distance = (nearest[i].point - outer[i]).norm();
      if (distance > 0.0 && !inner.elsewhere(nearest[i], direction[i]))
        offset[i] *= std::clamp(thickness[i] / distance, 0.8, 1.25);
    }
  }
  return offset;
}

/// Shrinks the offsets where a quad's hexes would come out poor (the rays from a crotch tighter
/// than the wall is thick converge): by kThinning a round, spread to the neighbours, until
/// every quad's hexes reach kLeastQuality or 0.9 of what they have as thin as can be (their
/// quad's shape and their directions' tilt).  Returns which points were thinned.
std::vector<char> thin_where_folding(const WallSheet& sheet, const std::vector<Vec3>& direction, int layers,
                                     std::vector<double>& offset) {
  const std::size_t n = sheet.points.size();
  std::vector<double> thin(n);
  for (std::size_t i = 0; i < n; ++i) thin[i] = 1e-6 * std::sqrt(sheet.area_sum[i].norm());
  std::vector<double> aim = least_quality(sheet, direction, thin, layers);
  for (double& value : aim) value = std::min(kLeastQuality, 0.9 * value);
  const std::vector<double> full = offset;
  std::vector<double> scale(n, 1.0);
  for (int round = 0; round < kThinningRounds; ++round) {
    const std::vector<double> quality = least_quality(sheet, direction, offset, layers);
    bool any = false;
    for (std::size_t q = 0; q < sheet.quads.size(); ++q) {
      if (quality[q] >= aim[q]) continue;
      for (int v : sheet.quads[q]) scale[v] *= kThinning;
      any = true;
    }
    if (!any) break;
    // Spread over the neighbours (never thickening), so that a thinned patch slopes instead of
    // stepping (a step shears the hexes beside it).
    std::vector<double> spread = scale;
    smooth(spread, sheet.neighbours, 2);
    for (std::size_t i = 0; i < n; ++i) {
      scale[i] = std::min(scale[i], spread[i]);
      offset[i] = full[i] * scale[i];
    }
  }
  std::vector<char> thinned(n);
  for (std::size_t i = 0; i < n; ++i) thinned[i] = scale[i] < 0.999;
  return thinned;
}

/// The wall's hexes, its boundary quads with their PatchIds and its point and cell data.
void assemble(const WallSheet& sheet, const HexResult& lumen, std::vector<Vec3> points, int layers,
              VesselWallResult& wall) {
  const int n = static_cast<int>(sheet.points.size());
  const auto at = [n](int point, int j) { return j * n + point; };
  wall.mesh.points = std::move(points);
  wall.lumen_point = sheet.lumen_point;
  wall.lumen_point.resize(wall.mesh.points.size(), -1);
  const std::vector<int> owner = face_owners(lumen.mesh.hexes, sheet.lumen_quads);
  for (std::size_t q = 0; q < sheet.quads.size(); ++q) {
    const auto& [a, b, c, d] = sheet.quads[q];
    if (owner[q] < 0) throw InternalError(kStage, "a wall quad of the lumen belongs to no hex");
    for (int j = 1; j <= layers; ++j) {
      wall.mesh.hexes.push_back(
          {at(a, j - 1), at(b, j - 1), at(c, j - 1), at(d, j - 1), at(a, j), at(b, j), at(c, j), at(d, j)});
      wall.hex_branch.push_back(lumen.hex_branch[owner[q]]);
    }
    wall.boundary.quads.push_back({at(d, 0), at(c, 0), at(b, 0), at(a, 0)});
    wall.boundary_patch.push_back(kWallInner);
    wall.boundary.quads.push_back({at(a, layers), at(b, layers), at(c, layers), at(d, layers)});
    wall.boundary_patch.push_back(kWallOuter);
    for (int k = 0; k < 4; ++k) {
      const int u = sheet.quads[q][k], v = sheet.quads[q][(k + 1) % 4];
      const auto ring = sheet.end_edge.find(std::minmax(u, v));
      if (ring == sheet.end_edge.end()) continue;
      for (int j = 1; j <= layers; ++j) {
        wall.boundary.quads.push_back({at(u, j - 1), at(v, j - 1), at(v, j), at(u, j)});
        wall.boundary_patch.push_back(1 + ring->second);
      }
    }
  }
  wall.scaled_jacobian = scaled_jacobians(wall.mesh);
  wall.quality = summarize(wall.scaled_jacobian);
  wall.mesh.attributes.cell_data.push_back(
      {"BranchId", std::vector<std::int32_t>(wall.hex_branch.begin(), wall.hex_branch.end())});
  wall.mesh.attributes.cell_data.push_back({"ScaledJacobian", wall.scaled_jacobian});
  wall.mesh.attributes.point_data.push_back(
      {"LumenPointId", std::vector<std::int32_t>(wall.lumen_point.begin(), wall.lumen_point.end())});
  wall.boundary.points = wall.mesh.points;
  wall.boundary.attributes.cell_data.push_back(
      {"PatchId", std::vector<std::int32_t>(wall.boundary_patch.begin(), wall.boundary_patch.end())});
}

/// "<centre> in branch <b>" of the wall's worst hex.
std::string worst_hex_place(const VesselWallResult& wall) {
  const auto worst = static_cast<std::size_t>(
      std::min_element(wall.scaled_jacobian.begin(), wall.scaled_jacobian.end()) - wall.scaled_jacobian.begin());
  Vec3 centre = Vec3::Zero();
  for (int v : wall.mesh.hexes[worst]) centre += wall.mesh.points[v] / 8.0;
  return format_position(centre) + " in branch " + std::to_string(wall.hex_branch[worst]);
}

/// The thickness as built, and the warnings and defects: each outer point's distance to the
/// inner face; and each inner point's to the outer face, which the outer quads' chords lengthen
/// where the wall is concave.
void measure(const WallSheet& sheet, const InnerFace& inner, const std::vector<Vec3>& direction,
             const std::vector<double>& thickness, const std::vector<char>& thinned, VesselWallResult& wall) {
  const std::size_t n = sheet.points.size();
  const std::vector<Vec3> outer_points(wall.mesh.points.end() - static_cast<std::ptrdiff_t>(n), wall.mesh.points.end());
  QuadMesh outer;
  outer.points = wall.mesh.points;
  for (std::size_t q = 0; q < wall.boundary.quads.size(); ++q)
    if (wall.boundary_patch[q] == kWallOuter) outer.quads.push_back(wall.boundary.quads[q]);
  const std::vector<SurfacePoint> nearest = inner.nearest(outer_points);
  const std::vector<double> to_outer = SurfaceLocator(triangulated(outer)).distances(sheet.points);
  wall.ratio_min = std::numeric_limits<double>::infinity();
  wall.ratio_max = 0.0;
  double worst = -1.0, thinnest = 1.0;
  Vec3 thinnest_at = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (inner.elsewhere(nearest[i], direction[i])) {
      if (wall.overlapping_points++ == 0) wall.first_overlap_at = outer_points[i];
      continue;
    }
    const double ratio = (nearest[i].point - outer_points[i]).norm() / thickness[i];
    wall.ratio_min = std::min(wall.ratio_min, ratio);
    wall.ratio_max = std::max(wall.ratio_max, ratio);
    wall.inner_ratio_min = std::min(wall.inner_ratio_min, to_outer[i] / thickness[i]);
    wall.inner_ratio_max = std::max(wall.inner_ratio_max, to_outer[i] / thickness[i]);
    if (thinned[i]) {
      if (ratio < thinnest) {
        thinnest = ratio;
        thinnest_at = outer_points[i];
      }
    } else if (std::abs(ratio - 1.0) > worst) {
      worst = std::abs(ratio - 1.0);
      wall.worst_ratio_at = outer_points[i];
    }
  }
  wall.thinned_points = static_cast<int>(std::count(thinned.begin(), thinned.end(), 1));
  if (wall.thinned_points > 0)
    wall.warnings.push_back(std::to_string(wall.thinned_points) + " of " + std::to_string(n) +
                            " wall points thinned where the lumen's wall is more concave than the wall is thick "
                            "(its hexes would fold), to " +
                            percent(thinnest) + " of the thickness asked for at the thinnest, at " +
                            format_position(thinnest_at));
  char text[320];
  const auto poor = static_cast<std::size_t>(std::count_if(wall.scaled_jacobian.begin(), wall.scaled_jacobian.end(),
                                                           [](double sj) { return sj < kLeastQuality; }));
  if (poor > wall.quality.inverted) {
    std::snprintf(text, sizeof text,
                  "%zu wall hexes below a scaled Jacobian of %.1f after thinning, the worst %.3f at %s", poor,
                  kLeastQuality, wall.quality.min, worst_hex_place(wall).c_str());
    wall.warnings.emplace_back(text);
  }
  if (wall.overlapping_points > 0)
    wall.defects.push_back(std::to_string(wall.overlapping_points) +
                           " outer wall points lie nearer another part of the lumen than their own (two vessels "
                           "closer than twice the wall is thick: their walls overlap), the first at " +
                           format_position(wall.first_overlap_at));
  if (wall.quality.inverted > 0) {
    std::snprintf(text, sizeof text,
                  "%zu of %zu wall hexes inverted (the wall thicker than the lumen's concave curvature allows), the "
                  "worst (scaled Jacobian %.3f) at %s",
                  wall.quality.inverted, wall.mesh.hexes.size(), wall.quality.min, worst_hex_place(wall).c_str());
    wall.defects.emplace_back(text);
  }
  if (worst > kThicknessTolerance)
    wall.defects.push_back("the wall's thickness is " + percent(1.0 - worst) + " to " + percent(1.0 + worst) +
                           " of the one asked for off the thinned points (within " + percent(kThicknessTolerance) +
                           " wanted), the farthest off at " + format_position(wall.worst_ratio_at));
}

}  // namespace

void VesselWallOptions::validate() const {
  if (!(thickness >= 0.0 && std::isfinite(thickness)))
    throw InvalidInputError(kStage,
                            "the wall's thickness must be positive and finite, not " + std::to_string(thickness));
  if (!(thickness_radius >= 0.0 && thickness_radius < 1.0))
    throw InvalidInputError(kStage, "the wall's thickness must be below the local radius, not " +
                                        std::to_string(thickness_radius) + " x it");
  if (thickness > 0.0 && thickness_radius > 0.0)
    throw InvalidInputError(kStage, "the wall's thickness is asked for twice: in the input's units and x the radius");
  if (layers < 1 || layers > kMostLayers)
    throw InvalidInputError(kStage, "the wall's layers must be between 1 and " + std::to_string(kMostLayers) +
                                        ", not " + std::to_string(layers));
}

std::vector<std::string> wall_patch_names(const std::vector<std::string>& lumen_names) {
  std::vector<std::string> names{"inner", "outer"};
  for (std::size_t k = 1; k < lumen_names.size(); ++k) names.push_back("ring_" + lumen_names[k]);
  return names;
}

VesselWallResult build_vessel_wall(const HexResult& lumen, const CenterlineGraph& centerline,
                                   const VesselWallOptions& options) {
  options.validate();
  VesselWallResult wall;
  wall.layers = options.layers;
  const WallSheet sheet = wall_sheet(lumen);
  wall.shared_points = static_cast<int>(sheet.points.size());
  const std::vector<Vec3> direction = growth_directions(sheet);
  const std::vector<double> thickness = requested_thickness(sheet, centerline, options);
  wall.requested_min = *std::min_element(thickness.begin(), thickness.end());
  wall.requested_max = *std::max_element(thickness.begin(), thickness.end());
  const InnerFace inner(sheet);
  std::vector<double> offset = offsets_for(sheet, inner, direction, thickness);
  const std::vector<char> thinned = thin_where_folding(sheet, direction, options.layers, offset);
  assemble(sheet, lumen, layer_points(sheet, direction, offset, options.layers), options.layers, wall);
  measure(sheet, inner, direction, thickness, thinned, wall);
  return wall;
}

}  // namespace tubemesh
