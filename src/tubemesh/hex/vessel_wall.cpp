// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/vessel_wall.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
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
  const std::vector<Vec3>& p = lumen.mesh.points;
  const auto& quads = lumen.boundary.quads;
  VesselWallResult wall;
  wall.layers = options.layers;

  // The lumen's wall quads and their points, in the lumen's order.
  std::vector<std::array<int, 4>> wall_quads;
  std::vector<int> slot(p.size(), -1);
  for (std::size_t q = 0; q < quads.size(); ++q)
    if (lumen.boundary_patch[q] == 0) {
      wall_quads.push_back(quads[q]);
      for (int v : quads[q]) slot[v] = 0;
    }
  for (std::size_t v = 0; v < p.size(); ++v)
    if (slot[v] == 0) {
      slot[v] = static_cast<int>(wall.lumen_point.size());
      wall.lumen_point.push_back(static_cast<int>(v));
    }
  const std::size_t n = wall.lumen_point.size();
  wall.shared_points = static_cast<int>(n);
  if (wall_quads.empty()) throw InternalError(kStage, "the lumen has no wall quads to put a wall on");

  // The ends' edges (a ring face on each wall quad edge among them) and the rims' points.
  std::map<std::pair<int, int>, int> end_edge;
  std::vector<int> rim_end(n, 0);
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const int patch = lumen.boundary_patch[q];
    if (patch < 1) continue;
    for (int k = 0; k < 4; ++k) {
      end_edge[std::minmax(quads[q][k], quads[q][(k + 1) % 4])] = patch;
      if (slot[quads[q][k]] >= 0) rim_end[slot[quads[q][k]]] = patch;
    }
  }
  const auto end_normal = [&](int patch) {
    for (const EndPatch& end : lumen.ends)
      if (end.patch == patch) return end.normal;
    throw InternalError(kStage, "vessel end " + std::to_string(patch) + " has faces but no patch");
  };

  std::vector<std::vector<int>> neighbours(n);
  for (const auto& quad : wall_quads)
    for (int k = 0; k < 4; ++k) {
      neighbours[slot[quad[k]]].push_back(slot[quad[(k + 1) % 4]]);
      neighbours[slot[quad[(k + 1) % 4]]].push_back(slot[quad[k]]);
    }

  // The offset direction and how far along it: the wall quads' area vectors around each point,
  // smoothed over its neighbours (a crotch's quads tilt apart); in the end's plane at a rim.
  std::vector<Vec3> area_sum(n, Vec3::Zero());
  std::vector<std::vector<Vec3>> face_normals(n);
  for (const auto& quad : wall_quads) {
    const Vec3 area = 0.5 * (p[quad[2]] - p[quad[0]]).cross(p[quad[3]] - p[quad[1]]);
    for (int v : quad) {
      area_sum[slot[v]] += area;
      face_normals[slot[v]].push_back(area);
    }
  }
  // A direction in the end's plane at a rim; and the offset's length over the thickness normal
  // to the point's quads.
  const auto in_plane = [&](std::size_t i, Vec3 d) {
    if (rim_end[i] > 0) {
      const Vec3 e = end_normal(rim_end[i]);
      d -= d.dot(e) * e;
    }
    if (!(d.norm() > 1e-6))
      throw NotMeshableError(kStage, "the wall has no outward direction at " + format_position(p[wall.lumen_point[i]]));
    return Vec3(d.normalized());
  };
  const auto stretch_of = [&](std::size_t i, const Vec3& d) {
    double cosine = 0.0, total = 0.0;
    for (const Vec3& a : face_normals[i]) {
      cosine += d.dot(a);
      total += a.norm();
    }
    return 1.0 / std::max(0.5, cosine / total);
  };
  std::vector<Vec3> direction(n);
  for (std::size_t i = 0; i < n; ++i) direction[i] = area_sum[i].normalized();
  smooth(direction, neighbours, kDirectionSmoothing);
  for (std::size_t i = 0; i < n; ++i) direction[i] = in_plane(i, direction[i]);

  const int layers = options.layers;
  // Each quad's hexes, their least scaled Jacobian, with the offsets `length`.
  const auto least_quality = [&](const std::vector<double>& length) {
    HexMesh trial;
    for (int j = 0; j <= layers; ++j)
      for (std::size_t i = 0; i < n; ++i)
        trial.points.push_back(p[wall.lumen_point[i]] + (static_cast<double>(j) / layers * length[i]) * direction[i]);
    const int m = static_cast<int>(n);
    for (const auto& q : wall_quads)
      for (int j = 0; j < layers; ++j) {
        const int a = slot[q[0]] + j * m, b = slot[q[1]] + j * m, c = slot[q[2]] + j * m, d = slot[q[3]] + j * m;
        trial.hexes.push_back({a, b, c, d, a + m, b + m, c + m, d + m});
      }
    const std::vector<double> quality = scaled_jacobians(trial);
    std::vector<double> least(wall_quads.size());
    for (std::size_t q = 0; q < wall_quads.size(); ++q)
      least[q] = *std::min_element(quality.begin() + static_cast<std::ptrdiff_t>(q * layers),
                                   quality.begin() + static_cast<std::ptrdiff_t>((q + 1) * layers));
    return least;
  };
  // The hexes as thin as can be are as good as their quad and the directions' tilt make them.
  std::vector<double> thin(n);
  for (std::size_t i = 0; i < n; ++i) thin[i] = 1e-6 * std::sqrt(area_sum[i].norm());
  const std::vector<double> limit = least_quality(thin);
  std::vector<double> stretch(n);
  for (std::size_t i = 0; i < n; ++i) stretch[i] = stretch_of(i, direction[i]);

  // The thickness asked for at each point.
  std::vector<double> thickness(n, options.thickness);
  if (options.thickness_radius > 0.0) {
    std::vector<Vec3> positions(n);
    for (std::size_t i = 0; i < n; ++i) positions[i] = p[wall.lumen_point[i]];
    std::vector<double> radius = local_radii(positions, centerline);
    smooth(radius, neighbours, kRadiusSmoothing);
    for (std::size_t i = 0; i < n; ++i) thickness[i] = options.thickness_radius * radius[i];
  }
  wall.requested_min = *std::min_element(thickness.begin(), thickness.end());
  wall.requested_max = *std::max_element(thickness.begin(), thickness.end());

  // The offset's lengths: the thickness normal to the wall quads around, then corrected by the
  // outer points' distance to the wall as measured (where the wall is concave the nearest point
  // of it is the point itself, not its quads' planes).
  std::vector<Vec3> inner_points(n), outer_points(n);
  for (std::size_t i = 0; i < n; ++i) inner_points[i] = p[wall.lumen_point[i]];
  std::vector<double> offset(n);
  for (std::size_t i = 0; i < n; ++i) offset[i] = stretch[i] * thickness[i];
  TriangleMesh inner_surface;
  {
    QuadMesh inner;
    inner.points = inner_points;
    for (const auto& quad : wall_quads)
      inner.quads.push_back({slot[quad[0]], slot[quad[1]], slot[quad[2]], slot[quad[3]]});
    inner_surface = triangulated(inner);
  }
  const SurfaceLocator inner_locator(inner_surface);
  // An outer point whose nearest point of the lumen faces away from the direction it left in
  // has run into another part of the vessel (two vessels closer than twice the wall is thick:
  // their walls overlap); where the lumen is only concave, the nearest faces along.
  const auto elsewhere = [&](std::size_t i, const SurfacePoint& nearest) {
    const auto& [a, b, c] = inner_surface.triangles[static_cast<std::size_t>(nearest.triangle)];
    const Vec3 normal =
        (inner_surface.points[b] - inner_surface.points[a]).cross(inner_surface.points[c] - inner_surface.points[a]);
    return normal.dot(direction[i]) < 0.0;
  };
  for (int round = 0; round <= kThicknessRounds; ++round) {
    for (std::size_t i = 0; i < n; ++i) outer_points[i] = inner_points[i] + offset[i] * direction[i];
    if (round == kThicknessRounds) break;
    const std::vector<SurfacePoint> nearest = inner_locator.nearest(outer_points);
    for (std::size_t i = 0; i < n; ++i) {
      const double distance = (nearest[i].point - outer_points[i]).norm();
      if (distance > 0.0 && !elsewhere(i, nearest[i])) offset[i] *= std::clamp(thickness[i] / distance, 0.8, 1.25);
    }
  }

  // Where a wall quad's hexes would come out poor (the rays from a crotch tighter than the wall
  // is thick converge), its points' offsets shrink, and the thickness falls short there.
  // Thinning cannot make a quad's hexes better than their thin limit: it aims at 0.9 of it.
  std::vector<double> aim(limit);
  for (double& value : aim) value = std::min(kLeastQuality, 0.9 * value);
  const std::vector<double> full_offset = offset;
  std::vector<double> scale(n, 1.0);
  for (int round = 0; round < kThinningRounds; ++round) {
    const std::vector<double> quality = least_quality(offset);
    bool any = false;
    for (std::size_t q = 0; q < wall_quads.size(); ++q) {
      if (quality[q] >= aim[q]) continue;
      for (int v : wall_quads[q]) scale[slot[v]] = std::min(scale[slot[v]], 1.0) * kThinning;
      any = true;
    }
    if (!any) break;
    // Spread over the neighbours (never thickening), so that a thinned patch slopes instead of
    // stepping (a step shears the hexes beside it).
    std::vector<double> spread = scale;
    smooth(spread, neighbours, 2);
    for (std::size_t i = 0; i < n; ++i) scale[i] = std::min(scale[i], spread[i]);
    for (std::size_t i = 0; i < n; ++i) offset[i] = full_offset[i] * scale[i];
  }
  std::vector<char> thinned(n, 0);
  for (std::size_t i = 0; i < n; ++i) thinned[i] = scale[i] < 0.999;
  for (std::size_t i = 0; i < n; ++i) outer_points[i] = inner_points[i] + offset[i] * direction[i];
  wall.thinned_points = static_cast<int>(std::count(thinned.begin(), thinned.end(), 1));

  // Points: layer j of wall point i is j n + i.
  wall.mesh.points.reserve(n * (layers + 1));
  for (int j = 0; j <= layers; ++j)
    for (std::size_t i = 0; i < n; ++i)
      wall.mesh.points.push_back(
          j == 0 ? inner_points[i] : inner_points[i] + (static_cast<double>(j) / layers * offset[i]) * direction[i]);
  wall.lumen_point.resize(wall.mesh.points.size(), -1);
  const auto at = [&](int lumen_point, int j) { return j * static_cast<int>(n) + slot[lumen_point]; };

  const std::vector<int> owner = face_owners(lumen.mesh.hexes, wall_quads);
  for (std::size_t q = 0; q < wall_quads.size(); ++q) {
    const auto& [a, b, c, d] = wall_quads[q];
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
      const int u = wall_quads[q][k], v = wall_quads[q][(k + 1) % 4];
      const auto ring = end_edge.find(std::minmax(u, v));
      if (ring == end_edge.end()) continue;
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

  // The thickness as built: each outer point's distance to the inner face; and each inner
  // point's to the outer face, which the outer quads' chords lengthen where the wall is concave.
  QuadMesh outer;
  outer.points = wall.mesh.points;
  for (std::size_t q = 0; q < wall.boundary.quads.size(); ++q)
    if (wall.boundary_patch[q] == kWallOuter) outer.quads.push_back(wall.boundary.quads[q]);
  const std::vector<SurfacePoint> nearest_inner = inner_locator.nearest(outer_points);
  const std::vector<double> to_outer = SurfaceLocator(triangulated(outer)).distances(inner_points);
  wall.ratio_min = std::numeric_limits<double>::infinity();
  wall.ratio_max = 0.0;
  double worst = -1.0, thinnest = 1.0;
  Vec3 thinnest_at = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (elsewhere(i, nearest_inner[i])) {
      if (wall.overlapping_points++ == 0) wall.first_overlap_at = outer_points[i];
      continue;
    }
    const double ratio = (nearest_inner[i].point - outer_points[i]).norm() / thickness[i];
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
  if (wall.thinned_points > 0)
    wall.warnings.push_back(std::to_string(wall.thinned_points) + " of " + std::to_string(n) +
                            " wall points thinned where the lumen's wall is more concave than the wall is thick "
                            "(its hexes would fold), to " +
                            percent(thinnest) + " of the thickness asked for at the thinnest, at " +
                            format_position(thinnest_at));

  char text[320];
  if (const auto poor = static_cast<std::size_t>(std::count_if(wall.scaled_jacobian.begin(), wall.scaled_jacobian.end(),
                                                               [](double sj) { return sj < kLeastQuality; }));
      poor > wall.quality.inverted) {
    const auto bad = std::min_element(wall.scaled_jacobian.begin(), wall.scaled_jacobian.end());
    Vec3 centre = Vec3::Zero();
    for (int v : wall.mesh.hexes[static_cast<std::size_t>(bad - wall.scaled_jacobian.begin())])
      centre += wall.mesh.points[v] / 8.0;
    std::snprintf(text, sizeof text,
                  "%zu wall hexes below a scaled Jacobian of %.1f after thinning, the worst %.3f at %s", poor,
                  kLeastQuality, *bad, format_position(centre).c_str());
    wall.warnings.emplace_back(text);
  }
  if (wall.overlapping_points > 0)
    wall.defects.push_back(std::to_string(wall.overlapping_points) +
                           " outer wall points lie nearer another part of the lumen than their own (two vessels "
                           "closer than twice the wall is thick: their walls overlap), the first at " +
                           format_position(wall.first_overlap_at));
  if (wall.quality.inverted > 0) {
    const auto bad = std::min_element(wall.scaled_jacobian.begin(), wall.scaled_jacobian.end());
    const std::size_t h = static_cast<std::size_t>(bad - wall.scaled_jacobian.begin());
    Vec3 centre = Vec3::Zero();
    for (int v : wall.mesh.hexes[h]) centre += wall.mesh.points[v] / 8.0;
    std::snprintf(
        text, sizeof text,
        "%zu of %zu wall hexes inverted (the wall thicker than the lumen's concave curvature allows), the worst "
        "(scaled Jacobian %.3f) at %s in branch %d",
        wall.quality.inverted, wall.mesh.hexes.size(), *bad, format_position(centre).c_str(), wall.hex_branch[h]);
    wall.defects.emplace_back(text);
  }
  if (worst > kThicknessTolerance)
    wall.defects.push_back("the wall's thickness is " + percent(1.0 - worst) + " to " + percent(1.0 + worst) +
                           " of the one asked for off the thinned points (within " + percent(kThicknessTolerance) +
                           " wanted), the farthest off at " + format_position(wall.worst_ratio_at));
  return wall;
}

}  // namespace tubemesh
