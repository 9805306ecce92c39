// SPDX-License-Identifier: GPL-3.0-or-later
// Parameterization in three steps: the distinct contour segments and their interval counts (one
// integer program for the whole tree), the grid points on every contour (placed once per
// segment, so the patches on both sides share them), then per branch the harmonic map.
#include "tubemesh/parameterization/parameterization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <tuple>

#include "tubemesh/core/error.h"
#include "tubemesh/parameterization/harmonic_map.h"
#include "tubemesh/parameterization/interval_counts.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "parameterization";

/// A contour segment as one branch sees it: which distinct segment, and whether the segment's
/// stored chain runs in this contour's loop order.
struct SegmentUse {
  int id = -1;
  bool forward = true;
};

/// The distinct segments of all contours; a segment and its twin across a junction are one.
struct SegmentTable {
  std::vector<std::vector<int>> chain;  ///< mesh points in the stored direction (closed: first not repeated)
  std::vector<double> length;
  std::vector<bool> closed;
  std::vector<bool> open_end;  ///< a vessel end: nobody shares it, its start is free
  std::vector<std::array<std::vector<SegmentUse>, 2>> of_branch;
};

/// A closed segment's loop (first point not repeated) rotated to start at its lowest point, which
/// both patches that share it find alike.
std::vector<int> canonical_loop(const std::vector<int>& points) {
  std::vector<int> loop(points.begin(), points.end() - 1);
  std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
  return loop;
}

double polyline_length(const TriangleMesh& mesh, const std::vector<int>& chain, bool closed) {
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < chain.size(); ++i)
    length += (mesh.points[chain[i + 1]] - mesh.points[chain[i]]).norm();
  if (closed && chain.size() > 1) length += (mesh.points[chain.front()] - mesh.points[chain.back()]).norm();
  return length;
}

SegmentTable distinct_segments(const DecompositionResult& decomposition) {
  SegmentTable table;
  std::map<std::tuple<int, int, int>, int> id_of_key;
  table.of_branch.resize(decomposition.branches.size());
  for (std::size_t b = 0; b < decomposition.branches.size(); ++b)
    for (int e = 0; e < 2; ++e)
      for (const ContourSegment& segment : decomposition.branches[b].contours[e].segments) {
        const std::vector<int>& p = segment.points;
        const bool closed = p.front() == p.back();
        std::vector<int> chain = closed ? canonical_loop(p) : p;
        std::tuple<int, int, int> key;
        bool forward = true;
        if (closed) {
          key = {chain.front(), -1, 1};
        } else {
          const std::pair<int, int> first{p[0], p[1]}, last{p[p.size() - 1], p[p.size() - 2]};
          forward = first <= last;
          const auto& k = forward ? first : last;
          key = {k.first, k.second, 0};
        }
        const auto [found, inserted] = id_of_key.emplace(key, static_cast<int>(table.chain.size()));
        if (inserted) {
          if (!closed && !forward) std::reverse(chain.begin(), chain.end());
          table.length.push_back(polyline_length(decomposition.mesh, chain, closed));
          table.chain.push_back(std::move(chain));
          table.closed.push_back(closed);
          table.open_end.push_back(segment.neighbour < 0);
          if (closed) forward = true;  // an open chain was stored in its canonical direction
        } else if (closed) {
          forward = chain.size() < 2 || table.chain[found->second][1] == chain[1];
        }
        table.of_branch[b][e].push_back({found->second, forward});
      }
  return table;
}

/// Point at arc length `s` along `chain` (wrapping round when closed).
Vec3 point_at(const TriangleMesh& mesh, const std::vector<int>& chain, bool closed, double s) {
  const std::size_t edges = closed ? chain.size() : chain.size() - 1;
  for (std::size_t i = 0; i < edges; ++i) {
    const Vec3& a = mesh.points[chain[i]];
    const Vec3& b = mesh.points[chain[(i + 1) % chain.size()]];
    const double l = (b - a).norm();
    if (s <= l || i + 1 == edges) return l > 0.0 ? Vec3(a + std::clamp(s / l, 0.0, 1.0) * (b - a)) : a;
    s -= l;
  }
  return mesh.points[chain.front()];
}

/// The grid points of every shared segment: ids into `points`; an end that is a mesh point (a
/// point where three patches meet) gets one id however many segments end there.
struct SegmentPoints {
  std::vector<std::vector<int>> of_segment;  ///< open: count + 1 points; closed: count points
};

SegmentPoints place_segment_points(const TriangleMesh& mesh, const SegmentTable& table, const std::vector<int>& count,
                                   std::vector<Vec3>& points) {
  SegmentPoints placed;
  placed.of_segment.resize(table.chain.size());
  std::map<int, int> id_of_mesh_point;
  auto mesh_point = [&](int p) {
    const auto [found, inserted] = id_of_mesh_point.emplace(p, static_cast<int>(points.size()));
    if (inserted) points.push_back(mesh.points[p]);
    return found->second;
  };
  for (std::size_t s = 0; s < table.chain.size(); ++s) {
    if (table.open_end[s]) continue;  // placed with its branch, where its start is chosen
    const auto& chain = table.chain[s];
    const int x = count[s];
    auto& ids = placed.of_segment[s];
    ids.push_back(mesh_point(chain.front()));
    for (int k = 1; k < x; ++k) {
      ids.push_back(static_cast<int>(points.size()));
      points.push_back(point_at(mesh, chain, table.closed[s], table.length[s] * k / x));
    }
    if (!table.closed[s]) ids.push_back(mesh_point(chain.back()));
  }
  return placed;
}

/// One contour in the order of increasing v: its mesh points with their v in [0, 1), and its
/// grid points (v = j / V).
struct ContourInV {
  std::vector<int> vertices;
  std::vector<double> v;
  std::vector<int> grid;
};

/// A shared contour: the segments in the order of increasing v (loop order on the first contour,
/// reverse on the second), each contributing its mesh points and grid points.
ContourInV fixed_contour(const TriangleMesh& mesh, const SegmentTable& table, const SegmentPoints& placed,
                         const std::vector<int>& count, const std::vector<SegmentUse>& uses, bool along_loop,
                         int total) {
  ContourInV contour;
  std::vector<SegmentUse> order = uses;
  if (!along_loop) std::reverse(order.begin(), order.end());
  int before = 0;
  for (const SegmentUse& use : order) {
    const int s = use.id;
    const bool as_stored = use.forward == along_loop;
    std::vector<int> chain = table.chain[s];
    std::vector<int> grid = placed.of_segment[s];
    if (!as_stored) {
      if (table.closed[s]) {  // the same start point, the other way round
        std::reverse(chain.begin() + 1, chain.end());
        std::reverse(grid.begin() + 1, grid.end());
      } else {
        std::reverse(chain.begin(), chain.end());
        std::reverse(grid.begin(), grid.end());
      }
    }
    if (!table.closed[s]) {
      chain.pop_back();  // the next segment's first point
      grid.pop_back();
    }
    double arc = 0.0;
    for (std::size_t i = 0; i < chain.size(); ++i) {
      if (i > 0) arc += (mesh.points[chain[i]] - mesh.points[chain[i - 1]]).norm();
      contour.vertices.push_back(chain[i]);
      contour.v.push_back((before + count[s] * arc / table.length[s]) / total);
    }
    contour.grid.insert(contour.grid.end(), grid.begin(), grid.end());
    before += count[s];
  }
  return contour;
}

/// A vessel end's contour: `total` grid points by arc length from `start` (a loop index).
ContourInV free_contour(const TriangleMesh& mesh, const std::vector<int>& loop, bool along_loop, int total,
                        std::size_t start, std::vector<Vec3>& points) {
  std::vector<int> chain = loop;
  if (!along_loop) std::reverse(chain.begin(), chain.end());
  const auto first = std::find(chain.begin(), chain.end(), loop[start]);
  std::rotate(chain.begin(), first, chain.end());
  const double length = polyline_length(mesh, chain, true);
  ContourInV contour;
  double arc = 0.0;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    if (i > 0) arc += (mesh.points[chain[i]] - mesh.points[chain[i - 1]]).norm();
    contour.vertices.push_back(chain[i]);
    contour.v.push_back(arc / length);
  }
  for (int k = 0; k < total; ++k) {
    contour.grid.push_back(static_cast<int>(points.size()));
    points.push_back(point_at(mesh, chain, true, length * k / total));
  }
  return contour;
}

/// Turns a contour so that grid point `shift` becomes v = 0.
void rotate_grid(ContourInV& contour, int shift) {
  const int total = static_cast<int>(contour.grid.size());
  std::rotate(contour.grid.begin(), contour.grid.begin() + shift, contour.grid.end());
  for (double& v : contour.v) v = std::fmod(v - static_cast<double>(shift) / total + 1.0, 1.0);
  // The points again in the order of increasing v, from the new v = 0.
  const auto first = std::min_element(contour.v.begin(), contour.v.end()) - contour.v.begin();
  std::rotate(contour.v.begin(), contour.v.begin() + first, contour.v.end());
  std::rotate(contour.vertices.begin(), contour.vertices.begin() + first, contour.vertices.end());
}

/// Angle about the centerline at one end of a branch, in a frame carried along the branch
/// (projected from node to node), so angles at its two ends are comparable.
struct EndFrames {
  std::array<Vec3, 2> centre, axis, reference;
  [[nodiscard]] double angle(int end, const Vec3& p) const {
    const Vec3 d = p - centre[end];
    return std::atan2(d.dot(axis[end].cross(reference[end])), d.dot(reference[end]));
  }
};

EndFrames end_frames(const CenterlineBranch& branch, const std::array<Vec3, 2>& centres) {
  EndFrames frames;
  frames.centre = centres;
  const Vec3& t0 = branch.tangents.front();
  Vec3 reference = std::abs(t0.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  reference = (reference - reference.dot(t0) * t0).normalized();
  frames.axis[0] = t0;
  frames.reference[0] = reference;
  for (const Vec3& t : branch.tangents) {
    const Vec3 projected = reference - reference.dot(t) * t;
    if (projected.norm() > 1e-9) reference = projected.normalized();
  }
  frames.axis[1] = branch.tangents.back();
  frames.reference[1] = reference;
  return frames;
}

double angular_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 2.0 * std::numbers::pi);
  return std::min(d, 2.0 * std::numbers::pi - d);
}

/// The grid point (fixed contour) or loop vertex (free contour) whose angle is nearest `target`.
template <typename Position>
std::size_t nearest_angle(std::size_t count, const Position& position, const EndFrames& frames, int end,
                          double target) {
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < count; ++i) {
    const double d = angular_distance(frames.angle(end, position(i)), target);
    if (d < best_distance) {
      best_distance = d;
      best = i;
    }
  }
  return best;
}

double mean_contour_length(const BranchPatch& patch) {
  return 0.5 * (patch.contours[0].length + patch.contours[1].length);
}

double cylinder_area(const DecompositionResult& decomposition, const BranchPatch& patch) {
  double area = 0.0;
  for (int f : patch.triangles) area += 0.5 * triangle_area_normal(decomposition.mesh, f).norm();
  return area;
}

std::string describe_branch(const CenterlineResult& centerline, int b) {
  const auto& nodes = centerline.branches[b].nodes;
  return "branch " + std::to_string(b) + " (from " + format_position(centerline.graph.nodes[nodes.front()].position) +
         " to " + format_position(centerline.graph.nodes[nodes.back()].position) + ")";
}

/// The harmonic map of one branch, with its contours' grids already chosen.
BranchParameterization map_branch(const DecompositionResult& decomposition, int b,
                                  const std::array<ContourInV, 2>& contours, int v_intervals) {
  const BranchPatch& patch = decomposition.branches[b];
  const CenterlineBranch& line = decomposition.centerline.branches[b];
  const auto& nodes = decomposition.centerline.graph.nodes;
  BranchParameterization result;
  result.v_intervals = v_intervals;
  std::map<int, int> local;
  CylinderProblem problem;
  auto local_of = [&](int p) {
    const auto [found, inserted] = local.emplace(p, static_cast<int>(result.points.size()));
    if (inserted) {
      result.points.push_back(p);
      problem.points.push_back(decomposition.mesh.points[p]);
    }
    return found->second;
  };
  for (int f : patch.triangles) {
    const auto& t = decomposition.mesh.triangles[f];
    problem.triangles.push_back({local_of(t[0]), local_of(t[1]), local_of(t[2])});
  }
  // The seam leaves each contour at the point nearest v = 0 that has an inner neighbour (a
  // corner of the patch may have none).  Contour points between v = 0 and the seam lie on the
  // seam's other side: their v moves by 1, so v jumps exactly where the seam meets the contour.
  std::vector<bool> on_contour(problem.points.size(), false);
  for (const ContourInV& contour : contours)
    for (int p : contour.vertices) on_contour[local.at(p)] = true;
  std::vector<bool> inner_neighbour(problem.points.size(), false);
  for (const auto& t : problem.triangles)
    for (int k = 0; k < 3; ++k)
      for (int l = 1; l < 3; ++l)
        if (!on_contour[t[(k + l) % 3]]) inner_neighbour[t[k]] = true;
  const bool no_inner_vertex = std::find(on_contour.begin(), on_contour.end(), false) == on_contour.end();
  problem.boundary_v.assign(problem.points.size(), 0.0);
  for (int e = 0; e < 2; ++e) {
    const ContourInV& contour = contours[e];
    const auto circular = [](double x) { return std::min(x, 1.0 - x); };
    std::size_t seam = contour.vertices.size();
    for (std::size_t i = 0; i < contour.vertices.size(); ++i)
      if ((no_inner_vertex || inner_neighbour[local.at(contour.vertices[i])]) &&
          (seam == contour.vertices.size() || circular(contour.v[i]) < circular(contour.v[seam])))
        seam = i;
    if (seam == contour.vertices.size())
      throw NotMeshableError(kStage, describe_branch(decomposition.centerline, b) +
                                         ": no contour point has a neighbour inside the patch to start a seam");
    for (std::size_t i = 0; i < contour.vertices.size(); ++i) {
      const int v = local.at(contour.vertices[i]);
      problem.boundary[e].push_back(v);
      double value = contour.v[i];
      if (contour.v[seam] < 0.5 && i < seam) value += 1.0;    // before the seam: its left side
      if (contour.v[seam] >= 0.5 && i >= seam) value -= 1.0;  // from the seam on: its right side
      problem.boundary_v[v] = value;
    }
    (e == 0 ? problem.seam_start : problem.seam_end) = local.at(contour.vertices[seam]);
  }

  // Seam cost (paper eq. 3) per unit length: along the centerline's tangent, and where the
  // surface faces away from the centerline (not across a junction's saddle).
  std::vector<Vec3> normal(problem.points.size(), Vec3::Zero());
  for (const auto& t : problem.triangles) {
    const Vec3 n = (problem.points[t[1]] - problem.points[t[0]]).cross(problem.points[t[2]] - problem.points[t[0]]);
    for (int k : t) normal[k] += n;
  }
  std::vector<int> nearest_node(problem.points.size(), 0);
  for (std::size_t v = 0; v < problem.points.size(); ++v) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < line.nodes.size(); ++i) {
      const double d = (nodes[line.nodes[i]].position - problem.points[v]).squaredNorm();
      if (d < best) {
        best = d;
        nearest_node[v] = static_cast<int>(i);
      }
    }
    normal[v].normalize();
  }
  const SeamCost cost = [&](int a, int c) {
    const Vec3 edge = problem.points[c] - problem.points[a];
    const double length = edge.norm();
    if (length == 0.0) return 0.0;
    const Vec3& tangent = line.tangents[nearest_node[c]];
    const Vec3 inward = (nodes[line.nodes[nearest_node[c]]].position - problem.points[c]).normalized();
    return length * (std::abs(1.0 - tangent.dot(edge / length)) + std::abs(1.0 + inward.dot(normal[c])) + 0.05);
  };
  CylinderMap map = harmonic_cylinder_map(problem, cost);
  if (map.flipped_triangles > 0)
    throw InternalError(kStage, describe_branch(decomposition.centerline, b) + ": " +
                                    std::to_string(map.flipped_triangles) +
                                    " triangle(s) fold over in the parameter domain");
  result.triangles = std::move(problem.triangles);
  result.u = std::move(map.u);
  result.corner_v = std::move(map.corner_v);
  result.seam = std::move(map.seam);
  result.clamped_weights = map.clamped_weights;
  for (int e = 0; e < 2; ++e) result.contour_grid[e] = contours[e].grid;
  const double length = cylinder_area(decomposition, patch) / mean_contour_length(patch);
  result.u_intervals = std::max(1, static_cast<int>(std::lround(length * v_intervals / mean_contour_length(patch))));
  return result;
}

}  // namespace

ParameterizationResult parameterize(const DecompositionResult& decomposition, const ParameterizationOptions& options) {
  if (options.circumferential < 4 || options.circumferential > 10000)
    throw InvalidInputError(kStage, "the circumferential count must be between 4 and 10000, not " +
                                        std::to_string(options.circumferential));
  if (!(options.density > 0.0) || !std::isfinite(options.density) || options.density > 1000.0)
    throw InvalidInputError(
        kStage, "the density must be a number above 0 and at most 1000, not " + std::to_string(options.density));
  const int branch_count = static_cast<int>(decomposition.branches.size());
  ensure(branch_count > 0 && decomposition.centerline.branches.size() == decomposition.branches.size(), kStage,
         std::to_string(branch_count) + " branch patches for " +
             std::to_string(decomposition.centerline.branches.size()) + " centerline branches");
  ParameterizationResult result;

  // 1. Interval counts: the element size from the median branch's circumference.
  std::vector<double> circumference;
  for (const BranchPatch& patch : decomposition.branches) circumference.push_back(mean_contour_length(patch));
  std::nth_element(circumference.begin(), circumference.begin() + branch_count / 2, circumference.end());
  result.element_size = circumference[branch_count / 2] / (options.circumferential * options.density);
  const SegmentTable table = distinct_segments(decomposition);
  IntervalProblem problem;
  problem.minimum = options.circumferential;
  for (std::size_t s = 0; s < table.chain.size(); ++s) {
    problem.target.push_back(table.length[s] / result.element_size);
    problem.even.push_back(false);
  }
  for (int b = 0; b < branch_count; ++b) {
    std::array<std::vector<int>, 2> sums;
    for (int e = 0; e < 2; ++e) {
      for (const SegmentUse& use : table.of_branch[b][e]) sums[e].push_back(use.id);
      if (decomposition.branches[b].contours[e].kind == ContourKind::blind_cap)
        for (int s : sums[e]) problem.even[s] = true;  // the cap's disk template needs an even count
    }
    problem.contours.push_back(sums);
    problem.where.push_back(describe_branch(decomposition.centerline, b));
  }
  result.segment_intervals = solve_interval_counts(problem);

  // 2. Grid points on the contours; 3. the harmonic map of every branch.
  const SegmentPoints placed =
      place_segment_points(decomposition.mesh, table, result.segment_intervals, result.contour_points);
  for (int b = 0; b < branch_count; ++b) {
    const BranchPatch& patch = decomposition.branches[b];
    int total = 0;
    for (const SegmentUse& use : table.of_branch[b][0]) total += result.segment_intervals[use.id];
    std::array<Vec3, 2> centres;
    for (int e = 0; e < 2; ++e) {
      centres[e] = Vec3::Zero();
      for (int p : patch.contours[e].loop) centres[e] += decomposition.mesh.points[p];
      centres[e] /= static_cast<double>(patch.contours[e].loop.size());
    }
    const EndFrames frames = end_frames(decomposition.centerline.branches[b], centres);
    std::array<bool, 2> free;
    for (int e = 0; e < 2; ++e) free[e] = patch.contours[e].kind == ContourKind::vessel_end;
    // v = 0 on a shared contour is one of its grid points; on a vessel end any loop point.  The
    // second contour's v = 0 is put where the first's lies, seen along the centerline.
    std::array<ContourInV, 2> contours;
    const int reference = free[0] && !free[1] ? 1 : 0;
    const int other = 1 - reference;
    auto build = [&](int e, std::size_t start) {
      return free[e]
                 ? free_contour(decomposition.mesh, patch.contours[e].loop, e == 0, total, start, result.contour_points)
                 : fixed_contour(decomposition.mesh, table, placed, result.segment_intervals, table.of_branch[b][e],
                                 e == 0, total);
    };
    contours[reference] = build(reference, 0);
    const double target = frames.angle(reference, result.contour_points[contours[reference].grid[0]]);
    if (free[other]) {
      const auto& loop = patch.contours[other].loop;
      const std::size_t start = nearest_angle(
          loop.size(), [&](std::size_t i) { return decomposition.mesh.points[loop[i]]; }, frames, other, target);
      contours[other] = build(other, start);
    } else {
      contours[other] = build(other, 0);
      const auto& grid = contours[other].grid;
      if (static_cast<int>(grid.size()) != total)
        throw InternalError(kStage, describe_branch(decomposition.centerline, b) + " has " + std::to_string(total) +
                                        " intervals on one contour and " + std::to_string(grid.size()) +
                                        " on the other");
      const std::size_t shift = nearest_angle(
          grid.size(), [&](std::size_t i) { return result.contour_points[grid[i]]; }, frames, other, target);
      rotate_grid(contours[other], static_cast<int>(shift));
    }
    result.branches.push_back(map_branch(decomposition, b, contours, total));
  }
  return result;
}

}  // namespace tubemesh
