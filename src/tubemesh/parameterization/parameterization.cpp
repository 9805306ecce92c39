// SPDX-License-Identifier: GPL-3.0-or-later
// Parameterization in three steps: the distinct contour segments and their interval counts (one
// integer program for the whole tree), the grid points on every contour (placed once per
// segment, so the patches on both sides share them), then per branch the harmonic map.
#include "tubemesh/parameterization/parameterization.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <tuple>

#include <tbb/parallel_for.h>

#include "tubemesh/core/error.h"
#include "tubemesh/parameterization/harmonic_map.h"
#include "tubemesh/parameterization/interval_counts.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "parameterization";
constexpr double kMostQuads = 2e7;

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
Vec3 point_at(const std::vector<Vec3>& points, const std::vector<int>& chain, bool closed, double s) {
  const std::size_t edges = closed ? chain.size() : chain.size() - 1;
  for (std::size_t i = 0; i < edges; ++i) {
    const Vec3& a = points[chain[i]];
    const Vec3& b = points[chain[(i + 1) % chain.size()]];
    const double l = (b - a).norm();
    if (s <= l || i + 1 == edges) return l > 0.0 ? Vec3(a + std::clamp(s / l, 0.0, 1.0) * (b - a)) : a;
    s -= l;
  }
  return points[chain.front()];
}

/// One contour walked in the order of increasing v (loop order on a branch's first contour,
/// reverse on its second), from the loop's first point, with the conjugate v along it.
struct ContourWalk {
  std::vector<int> points;  ///< mesh points
  std::vector<double> arc;  ///< arc length from points[0]
  double length = 0.0;
  std::map<int, int> index;     ///< mesh point -> position in the walk
  std::vector<double> natural;  ///< conjugate v, unwrapped and non-decreasing along the walk

  /// Conjugate v at arc length `a` (any real: one more turn adds 1).
  [[nodiscard]] double natural_at(double a) const {
    const double turns = std::floor(a / length);
    a -= turns * length;
    const auto k = static_cast<std::size_t>(std::upper_bound(arc.begin(), arc.end(), a) - arc.begin()) - 1;
    const double a1 = k + 1 < arc.size() ? arc[k + 1] : length;
    const double n1 = k + 1 < arc.size() ? natural[k + 1] : natural[0] + 1.0;
    const double t = a1 > arc[k] ? (a - arc[k]) / (a1 - arc[k]) : 0.0;
    return turns + natural[k] + t * (n1 - natural[k]);
  }
  /// The arc length in [from, from + length) where the conjugate v reaches `value` (mod 1).
  [[nodiscard]] double arc_of_natural(double value, double from) const {
    double low = from, high = from + length;
    const double base = natural_at(from);
    value = base + (value - base - std::floor(value - base));
    for (int i = 0; i < 60; ++i) {  // bisection: natural_at is continuous and non-decreasing
      const double middle = 0.5 * (low + high);
      (natural_at(middle) < value ? low : high) = middle;
    }
    return 0.5 * (low + high);
  }
};

ContourWalk walk_of(const TriangleMesh& mesh, const std::vector<int>& loop, bool along_loop) {
  ContourWalk walk;
  walk.points = loop;
  if (!along_loop) std::reverse(walk.points.begin() + 1, walk.points.end());
  for (std::size_t i = 0; i < walk.points.size(); ++i) {
    if (i > 0) walk.length += (mesh.points[walk.points[i]] - mesh.points[walk.points[i - 1]]).norm();
    walk.arc.push_back(walk.length);
    walk.index[walk.points[i]] = static_cast<int>(i);
  }
  walk.length += (mesh.points[walk.points.front()] - mesh.points[walk.points.back()]).norm();
  return walk;
}

/// A branch cylinder in its own numbering, with what its seam cost and seams need.
struct BranchWork {
  CylinderProblem problem;
  std::vector<int> points;  ///< local -> mesh point
  std::map<int, int> local;
  std::array<ContourWalk, 2> walk;
  std::vector<bool> inner_neighbour;  ///< a local vertex with a neighbour off the contours
  bool no_inner_vertex = false;
  std::vector<Vec3> normal;
  std::vector<int> nearest_node;  ///< index into the branch's centerline nodes
};

BranchWork branch_work(const DecompositionResult& decomposition, int b) {
  const BranchPatch& patch = decomposition.branches[b];
  const CenterlineBranch& line = decomposition.centerline.branches[b];
  const auto& nodes = decomposition.centerline.graph.nodes;
  BranchWork work;
  auto local_of = [&](int p) {
    const auto [found, inserted] = work.local.emplace(p, static_cast<int>(work.points.size()));
    if (inserted) {
      work.points.push_back(p);
      work.problem.points.push_back(decomposition.mesh.points[p]);
    }
    return found->second;
  };
  for (int f : patch.triangles) {
    const auto& t = decomposition.mesh.triangles[f];
    work.problem.triangles.push_back({local_of(t[0]), local_of(t[1]), local_of(t[2])});
  }
  const std::size_t n = work.points.size();
  std::vector<bool> on_contour(n, false);
  for (int e = 0; e < 2; ++e) {
    work.walk[e] = walk_of(decomposition.mesh, patch.contours[e].loop, e == 0);
    for (int p : work.walk[e].points) {
      work.problem.boundary[e].push_back(work.local.at(p));
      on_contour[work.local.at(p)] = true;
    }
  }
  work.inner_neighbour.assign(n, false);
  work.normal.assign(n, Vec3::Zero());
  for (const auto& t : work.problem.triangles) {
    const auto& x = work.problem.points;
    const Vec3 normal = (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
    for (int k = 0; k < 3; ++k) {
      work.normal[t[k]] += normal;
      for (int l = 1; l < 3; ++l)
        if (!on_contour[t[(k + l) % 3]]) work.inner_neighbour[t[k]] = true;
    }
  }
  work.no_inner_vertex = std::find(on_contour.begin(), on_contour.end(), false) == on_contour.end();
  work.nearest_node.assign(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    work.normal[v].normalize();
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < line.nodes.size(); ++i) {
      const double d = (nodes[line.nodes[i]].position - work.problem.points[v]).squaredNorm();
      if (d < best) {
        best = d;
        work.nearest_node[v] = static_cast<int>(i);
      }
    }
  }
  return work;
}

/// Seam cost (paper eq. 3) per unit length: along the centerline's tangent, and where the surface
/// faces away from the centerline (not across a junction's saddle).
SeamCost seam_cost(const BranchWork& work, const CenterlineResult& centerline, int b) {
  return [&work, &centerline, b](int a, int c) {
    const CenterlineBranch& line = centerline.branches[b];
    const Vec3 edge = work.problem.points[c] - work.problem.points[a];
    const double length = edge.norm();
    if (length == 0.0) return 0.0;
    const Vec3& tangent = line.tangents[work.nearest_node[c]];
    const Vec3 inward =
        (centerline.graph.nodes[line.nodes[work.nearest_node[c]]].position - work.problem.points[c]).normalized();
    return length * (std::abs(1.0 - tangent.dot(edge / length)) + std::abs(1.0 + inward.dot(work.normal[c])) + 0.05);
  };
}

bool can_start_seam(const BranchWork& work, int p) {
  return work.no_inner_vertex || work.inner_neighbour[work.local.at(p)];
}

/// Pass 1: the conjugate v of the branch (natural boundary conditions), read along its contours.
void conjugate_along_contours(BranchWork& work, const DecompositionResult& decomposition, int b) {
  CylinderProblem& problem = work.problem;
  problem.natural_v = true;
  const auto& first = work.walk[0].points;
  const auto start = std::find_if(first.begin(), first.end(), [&](int p) { return can_start_seam(work, p); });
  if (start == first.end())
    throw NotMeshableError(kStage, describe_branch(decomposition.centerline, b) +
                                       ": no contour point has a neighbour inside the patch to start a seam");
  problem.seam_start = work.local.at(*start);
  double best = std::numeric_limits<double>::infinity();
  for (int p : work.walk[1].points) {
    const double d = (decomposition.mesh.points[p] - decomposition.mesh.points[*start]).squaredNorm();
    if (can_start_seam(work, p) && d < best) {
      best = d;
      problem.seam_end = work.local.at(p);
    }
  }
  if (problem.seam_end < 0)
    throw NotMeshableError(kStage,
                           describe_branch(decomposition.centerline, b) +
                               ": no point of its second contour has a neighbour inside the patch to end a seam");
  const CylinderMap map = harmonic_cylinder_map(problem, seam_cost(work, decomposition.centerline, b));
  for (int e = 0; e < 2; ++e) {
    ContourWalk& walk = work.walk[e];
    walk.natural.clear();
    for (int p : walk.points) {
      const double value = map.v[work.local.at(p)];
      if (walk.natural.empty()) {
        walk.natural.push_back(value);
      } else {  // unwrapped, and never decreasing (it rises by 1 round the contour)
        const double step = std::remainder(value - walk.natural.back(), 1.0);
        walk.natural.push_back(walk.natural.back() + std::max(step, 0.0));
      }
    }
    if (walk.natural.back() - walk.natural.front() > 1.0)  // rounding at the last step
      for (double& x : walk.natural) x = std::min(x, walk.natural.front() + 1.0);
  }
  problem.natural_v = false;
}

/// Where the grid points of every shared segment go: per segment the arc lengths (along its
/// stored chain) at which the conjugate v of each patch beside it reaches k / count of the
/// segment's span, averaged over the patches with weights 1 / circumference: the thinner branch,
/// whose quads are smaller, has the larger say.
std::vector<std::vector<double>> shared_point_arcs(const SegmentTable& table, const std::vector<int>& count,
                                                   const std::vector<BranchWork>& work) {
  std::vector<std::vector<double>> arcs(table.chain.size());
  std::vector<double> weights(table.chain.size(), 0.0);
  for (std::size_t b = 0; b < work.size(); ++b) {
    const double weight = 2.0 / (work[b].walk[0].length + work[b].walk[1].length);
    for (int e = 0; e < 2; ++e)
      for (const SegmentUse& use : table.of_branch[b][e]) {
        const int s = use.id, x = count[s];
        if (table.open_end[s]) continue;
        const ContourWalk& walk = work[b].walk[e];
        const bool as_stored = use.forward == (e == 0);
        const auto& chain = table.chain[s];
        const int first = as_stored || table.closed[s] ? chain.front() : chain.back();
        const double a0 = walk.arc[walk.index.at(first)], span = table.length[s];
        const double n0 = walk.natural_at(a0), n1 = walk.natural_at(a0 + span);
        auto& own = arcs[s];
        own.resize(x + 1, 0.0);
        for (int k = 0; k <= x; ++k) {
          // Traversal point k is stored point k, or x - k when the walk runs the other way.
          const double along = std::clamp(walk.arc_of_natural(n0 + (n1 - n0) * k / x, a0) - a0, 0.0, span);
          const double t = k == 0 ? 0.0 : k == x ? span : along;
          own[as_stored ? k : x - k] += weight * (as_stored ? t : span - t);
        }
        weights[s] += weight;
      }
  }
  for (std::size_t s = 0; s < arcs.size(); ++s)
    for (double& a : arcs[s]) a /= weights[s] > 0.0 ? weights[s] : 1.0;
  return arcs;
}

/// A contour's grid: the arc lengths along its walk and the point ids, in the order of v.
struct ContourGrid {
  std::vector<double> arc;
  std::vector<int> id;
};

/// The grid of a shared contour from its segments' points.
ContourGrid fixed_grid(const SegmentTable& table, const std::vector<std::vector<int>>& ids,
                       const std::vector<std::vector<double>>& arcs, const std::vector<int>& count,
                       const std::vector<SegmentUse>& uses, const ContourWalk& walk, bool first_contour) {
  ContourGrid grid;
  std::vector<SegmentUse> order = uses;
  if (!first_contour) std::reverse(order.begin(), order.end());
  for (const SegmentUse& use : order) {
    const int s = use.id, x = count[s];
    const bool as_stored = use.forward == first_contour;
    const auto& chain = table.chain[s];
    const int first = as_stored || table.closed[s] ? chain.front() : chain.back();
    const double a0 = walk.arc[walk.index.at(first)];
    for (int k = 0; k < x; ++k) {  // the last point is the next segment's first
      const int stored = as_stored ? k : table.closed[s] ? (x - k) % x : x - k;
      const double t = as_stored ? arcs[s][stored] : table.length[s] - arcs[s][stored];
      grid.arc.push_back(std::fmod(a0 + t, walk.length));
      grid.id.push_back(ids[s][stored]);
    }
  }
  return grid;
}

/// A vessel end's grid: `total` points in equal steps of arc length, the first where the
/// conjugate v is `start` (a flat cut end is a near circle; equal spacing suits the solid there).
ContourGrid free_grid(const ContourWalk& walk, const std::vector<Vec3>& mesh_points, double start, int total,
                      std::vector<Vec3>& points) {
  ContourGrid grid;
  double first = walk.arc_of_natural(start, 0.0);
  if (first < 1e-12 * walk.length || first > (1.0 - 1e-12) * walk.length) first = 0.0;  // bisection's rounding
  for (int k = 0; k < total; ++k) {
    const double a = std::fmod(first + walk.length * k / total, walk.length);
    grid.arc.push_back(a);
    grid.id.push_back(static_cast<int>(points.size()));
    points.push_back(point_at(mesh_points, walk.points, true, a));
  }
  return grid;
}

/// Turns the grid so that point `shift` comes first (v = 0).
void rotate_grid(ContourGrid& grid, std::size_t shift) {
  std::rotate(grid.arc.begin(), grid.arc.begin() + static_cast<std::ptrdiff_t>(shift), grid.arc.end());
  std::rotate(grid.id.begin(), grid.id.begin() + static_cast<std::ptrdiff_t>(shift), grid.id.end());
}

double circular_distance(double a, double b) {
  const double d = std::abs(std::remainder(a - b, 1.0));
  return d;
}

double mean_contour_length(const BranchPatch& patch) {
  return 0.5 * (patch.contours[0].length + patch.contours[1].length);
}

double cylinder_area(const DecompositionResult& decomposition, const BranchPatch& patch) {
  double area = 0.0;
  for (int f : patch.triangles) area += 0.5 * triangle_area_normal(decomposition.mesh, f).norm();
  return area;
}

/// Arc length along the polyline `line` (cumulative arc lengths `arc`) of its point nearest `p`,
/// the search kept to arc lengths in [from, to].
double nearest_arc(const std::vector<Vec3>& line, const std::vector<double>& arc, const Vec3& p, double from,
                   double to) {
  double best = from, best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double width = arc[i + 1] - arc[i];
    if (arc[i + 1] < from || arc[i] > to || !(width > 0.0)) continue;
    const double t = std::clamp((p - line[i]).dot(line[i + 1] - line[i]) / (width * width),
                                std::max(0.0, (from - arc[i]) / width), std::min(1.0, (to - arc[i]) / width));
    const double distance = (line[i] + t * (line[i + 1] - line[i]) - p).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = arc[i] + t * width;
    }
  }
  return best;
}

/// Branch b's length along its centerline between its two contours (their centroids projected
/// onto the branch's polyline, the first contour's onto its first half, the second's onto its
/// second half, so that a loop's two ends at one junction are told apart); 0 when they project
/// onto one point.
double patch_length(const DecompositionResult& decomposition, int b) {
  const CenterlineBranch& branch = decomposition.centerline.branches[b];
  std::vector<Vec3> line;
  std::vector<double> arc;
  for (int n : branch.nodes) {
    line.push_back(decomposition.centerline.graph.nodes[n].position);
    arc.push_back(arc.empty() ? 0.0 : arc.back() + (line.back() - line[line.size() - 2]).norm());
  }
  if (line.size() < 2) return 0.0;
  const BranchPatch& patch = decomposition.branches[b];
  const double half = 0.5 * arc.back();
  const double first = nearest_arc(line, arc, loop_centroid(decomposition.mesh, patch.contours[0].loop), 0.0, half);
  const double last =
      nearest_arc(line, arc, loop_centroid(decomposition.mesh, patch.contours[1].loop), half, arc.back());
  return std::max(0.0, last - first);
}

/// A branch's patch seen as a tube: its area, and its circumference (the area over its length
/// along the centerline).
struct TubeSize {
  double area = 0.0;
  double circumference = 0.0;

  /// The intervals along for quads about square with `around` intervals around.
  [[nodiscard]] double along(double around) const { return area * around / (circumference * circumference); }
};

/// Branch b's patch as a tube. The contours' lengths follow where a junction's cut runs (on
/// gmsh_cerebral remeshed, a side branch's junction contour measured 5.9 to 13.2 against its
/// vessel end's 3.2), so the sizes are taken from this; the circumference is the mean contour
/// length where the contours project onto one point.
TubeSize tube_size(const DecompositionResult& decomposition, int b) {
  const BranchPatch& patch = decomposition.branches[b];
  const double length = patch_length(decomposition, b);
  TubeSize tube;
  tube.area = cylinder_area(decomposition, patch);
  tube.circumference = length > 0.0 && tube.area > 0.0 ? tube.area / length : mean_contour_length(patch);
  return tube;
}

/// Pass 2: the harmonic map with the grid's v on both contours (piecewise linear in arc length
/// between grid points), the seam leaving each contour at the point nearest v = 0.
BranchParameterization map_branch(BranchWork& work, const DecompositionResult& decomposition, int b,
                                  const std::array<ContourGrid, 2>& grids, const TubeSize& tube) {
  const int V = static_cast<int>(grids[0].id.size());
  CylinderProblem& problem = work.problem;
  problem.boundary_v.assign(problem.points.size(), 0.0);
  for (int e = 0; e < 2; ++e) {
    const ContourWalk& walk = work.walk[e];
    const ContourGrid& grid = grids[e];
    std::vector<double> unwrapped(grid.arc);  // increasing from grid.arc[0]
    for (int k = 1; k < V; ++k)
      while (unwrapped[k] < unwrapped[k - 1]) unwrapped[k] += walk.length;
    unwrapped.push_back(unwrapped[0] + walk.length);
    // v of every contour point as seen from the seam's right side, and the seam's start there.
    std::vector<double> v(walk.points.size()), past_zero(walk.points.size());
    for (std::size_t i = 0; i < walk.points.size(); ++i) {
      // Arc length past v = 0; a point a rounding error before it is on it, not a turn later.
      double offset = walk.arc[i] - unwrapped[0];
      if (offset < 0.0) offset = offset > -1e-9 * walk.length ? 0.0 : offset + walk.length;
      past_zero[i] = offset;
      const double a = unwrapped[0] + offset;
      const auto k = std::min<std::size_t>(
          static_cast<std::size_t>(std::upper_bound(unwrapped.begin(), unwrapped.end(), a) - unwrapped.begin()) - 1,
          static_cast<std::size_t>(V - 1));
      const double width = std::max(unwrapped[k + 1] - unwrapped[k], 1e-300);
      v[i] = (static_cast<double>(k) + std::min((a - unwrapped[k]) / width, 1.0)) / V;
    }
    std::size_t seam = walk.points.size();
    const auto from_zero = [](double x) { return std::min(x, 1.0 - x); };
    for (std::size_t i = 0; i < walk.points.size(); ++i)
      if (can_start_seam(work, walk.points[i]) && (seam == walk.points.size() || from_zero(v[i]) < from_zero(v[seam])))
        seam = i;
    if (seam == walk.points.size())
      throw NotMeshableError(kStage, describe_branch(decomposition.centerline, b) +
                                         ": no contour point has a neighbour inside the patch to start a seam");
    // Points between v = 0 and the seam lie on the seam's other side: they move by 1.
    for (std::size_t i = 0; i < walk.points.size(); ++i) {
      double value = v[i];
      const bool before_seam = past_zero[i] < past_zero[seam];
      if (v[seam] < 0.5 && before_seam) value += 1.0;
      if (v[seam] >= 0.5 && !before_seam) value -= 1.0;
      problem.boundary_v[work.local.at(walk.points[i])] = value;
    }
    (e == 0 ? problem.seam_start : problem.seam_end) = work.local.at(walk.points[seam]);
  }
  CylinderMap map = harmonic_cylinder_map(problem, seam_cost(work, decomposition.centerline, b));
  // The weights are kept positive, so what folds is a patch the input brought: triangles folded,
  // crossing or all but degenerate (noise, a damaged wall), where the clamped weights are tiny.
  // A refusal that says where, not an internal error.
  if (map.flipped_triangles > 0) {
    const auto& first = problem.triangles[static_cast<std::size_t>(map.first_flipped)];
    const Vec3 at = (problem.points[first[0]] + problem.points[first[1]] + problem.points[first[2]]) / 3.0;
    throw NotMeshableError(kStage, describe_branch(decomposition.centerline, b) +
                                       ": its surface does not map onto a tube without folding (" +
                                       std::to_string(map.flipped_triangles) + " triangle(s) fold over, the first at " +
                                       format_position(at) +
                                       "); the wall there is likely folded or noisy: smooth or remesh it");
  }
  BranchParameterization result;
  result.v_intervals = V;
  result.points = work.points;
  result.triangles = problem.triangles;
  result.u = std::move(map.u);
  result.corner_v = std::move(map.corner_v);
  result.seam = std::move(map.seam);
  result.clamped_weights = map.clamped_weights;
  for (int e = 0; e < 2; ++e) result.contour_grid[e] = grids[e].id;
  result.circumference = tube.circumference;
  // At least two bands (three rows), so that no quad joins one contour straight to the other.
  const int U = std::max(2, static_cast<int>(std::lround(tube.along(V))));
  for (int i = 0; i <= U; ++i) result.rows.push_back(static_cast<double>(i) / U);
  return result;
}

/// How one junction's blocks are cut.  Parallel spines (a bifurcation, or a chain of them side by
/// side), or spines that cross inside (`inner` nodes): two crossing at the junction's centre (4
/// branch ends, each meeting the other three), or one long spine crossed twice (5 ends, two of
/// which do not meet).  Then every triple point hangs on an inner node by a half-spine, inner
/// nodes are joined by pieces, and each sheet spans some of those lengths: a hinged sheet (the
/// two halves at its node in line) meets the wall along a segment of its span plus 2 m, a sheet
/// with the corner of two halves along their lengths' sum, a sheet between two pieces along the
/// piece alone (`bare`, no block corner).
struct JunctionLayout {
  std::vector<std::array<int, 2>> bands;    // parallel: per band, its two segments
  int inner = 0;                            // inner nodes: 0 for parallel spines
  int lengths = 1;                          // spine lengths of the interval program
  std::map<int, std::array<int, 2>> hangs;  // triple point (mesh point) -> (inner node, length index)
  std::vector<std::array<int, 3>> pieces;   // (inner node, inner node, length index)
  std::map<int, std::vector<int>> span;     // inner: segment -> the lengths it spans
  std::set<int> hinged, bare;               // inner: segments with 2 block corners, with none
};

/// The O-grid cores' layout: why the tree's cores must be fans (empty: they can be O-grids), and
/// per junction how its blocks are cut.
struct CoreLayout {
  std::string fan_reason;
  std::vector<bool> in_band;         // per distinct segment
  std::map<int, JunctionLayout> at;  // junction node -> its layout
};

/// The junction's segments by the two branches they join, and its triple points by the three.
struct JunctionGraph {
  std::map<std::pair<int, int>, int> segment;      // (branch, branch), lower first -> segment
  std::map<std::array<int, 3>, int> triple;        // sorted branches -> triple point (mesh point)
  std::map<int, std::pair<int, int>> branches_of;  // segment -> its two branches
  std::string problem;                             // why it is not one contour per branch pair
};

JunctionGraph junction_graph(const DecompositionResult& decomposition, const SegmentTable& table,
                             const std::vector<std::pair<int, int>>& contours) {
  JunctionGraph graph;
  std::map<int, std::set<int>> around;  // triple point -> the branches of its segments
  for (const auto& [b, e] : contours)
    for (std::size_t k = 0; k < table.of_branch[b][e].size(); ++k) {
      const int id = table.of_branch[b][e][k].id;
      const auto pair = std::minmax(b, decomposition.branches[b].contours[e].segments[k].neighbour);
      graph.branches_of[id] = pair;
      graph.segment[pair] = id;
      for (int end : {table.chain[id].front(), table.chain[id].back()}) around[end].insert({pair.first, pair.second});
    }
  if (graph.segment.size() != graph.branches_of.size()) graph.problem = "two branch ends meet along two segments";
  for (const auto& [point, branches] : around) {
    if (branches.size() != 3) {
      graph.problem = std::to_string(branches.size()) + " contours meet at one point";
      continue;
    }
    const std::vector<int> three(branches.begin(), branches.end());
    graph.triple[{three[0], three[1], three[2]}] = point;
  }
  return graph;
}

/// Two spines crossing at the centre of a junction of branches a, b, c, d: the pair of opposite
/// sheets hinged on them is the pair of longest segments, where the blocks' sides along the spines
/// want to be.
std::string crossing_layout(const DecompositionResult& decomposition, const SegmentTable& table,
                            const std::vector<std::pair<int, int>>& contours, JunctionLayout& layout) {
  const JunctionGraph graph = junction_graph(decomposition, table, contours);
  if (!graph.problem.empty()) return "its 4 contours: " + graph.problem;
  if (graph.segment.size() != 6 || graph.triple.size() != 4)
    return "its 4 contours meet along " + std::to_string(graph.segment.size()) + " segments with " +
           std::to_string(graph.triple.size()) + " triple points, not 6 and 4";
  double best = -1.0;
  for (const auto& [x, xb] : graph.branches_of)
    for (const auto& [y, yb] : graph.branches_of) {
      const bool opposite =
          xb.first != yb.first && xb.first != yb.second && xb.second != yb.first && xb.second != yb.second;
      if (x < y && opposite && table.length[x] + table.length[y] > best) {
        best = table.length[x] + table.length[y];
        layout.hinged = {x, y};
      }
    }
  layout.inner = 1;
  layout.lengths = 4;
  int half = 0;
  for (const auto& [branches, point] : graph.triple) layout.hangs[point] = {0, half++};
  for (const auto& [id, pair] : graph.branches_of)
    layout.span[id] = {layout.hangs.at(table.chain[id].front())[1], layout.hangs.at(table.chain[id].back())[1]};
  return {};
}

/// A ladder of F >= 5 branch ends: two branches c and d that meet each other and every other
/// branch, the others a path x1, ..., xk (k = F - 2) of which consecutive ones meet (x1 and xk
/// then meet 3 branches, the rest 4).  One long spine runs from triple point x1cd through the
/// inner nodes n1, ..., n(k-1), where x_i, x_i+1, c and d meet, to xkcd; at every node a spine
/// across crosses it (x_i x_i+1 c to x_i x_i+1 d).  Sheets x_i|x_i+1 are hinged on the spines
/// across, c|d on the long one; x1's and xk's sheets with c and d each hold a block corner, and
/// the middle x_i's sheets with c and d lie between two nodes (their segments count the piece
/// alone).  Every block is then one of: a spine across with half a spine from its middle (x1,
/// xk), two spines across joined by the piece (the middle x_i), the long spine with halves from
/// it (c, d).  Lengths: 0 the halves toward c, 1 toward d, 2 x1cd's, 3 xkcd's, 4 + i the piece
/// from n(i+1) to n(i+2).
std::string ladder_layout(const JunctionGraph& graph, int c, int d, const std::vector<int>& path,
                          JunctionLayout& layout) {
  const int F = static_cast<int>(path.size()) + 2, k = F - 2;
  if (graph.segment.size() != static_cast<std::size_t>(3 * F - 6) ||
      graph.triple.size() != static_cast<std::size_t>(2 * F - 4))
    return "its " + std::to_string(F) + " contours meet along " + std::to_string(graph.segment.size()) +
           " segments with " + std::to_string(graph.triple.size()) + " triple points, not " +
           std::to_string(3 * F - 6) + " and " + std::to_string(2 * F - 4);
  const auto segment = [&](int x, int y) {
    const auto found = graph.segment.find(std::minmax(x, y));
    return found == graph.segment.end() ? -1 : found->second;
  };
  const auto triple = [&](int x, int y, int z) {
    std::array<int, 3> key{x, y, z};
    std::sort(key.begin(), key.end());
    const auto found = graph.triple.find(key);
    return found == graph.triple.end() ? -1 : found->second;
  };
  const int first = triple(path.front(), c, d), last = triple(path.back(), c, d);
  if (first < 0 || last < 0 || segment(c, d) < 0) return "its triple points are not those of a ladder";
  layout.inner = k - 1;
  layout.lengths = 4 + (k - 2);
  layout.hangs = {{first, {0, 2}}, {last, {k - 2, 3}}};
  layout.span = {{segment(c, d), {2, 3}}};
  for (int i = 0; i + 1 < k; ++i) {
    const int x = path[i], y = path[i + 1], xyc = triple(x, y, c), xyd = triple(x, y, d);
    if (xyc < 0 || xyd < 0 || segment(x, y) < 0) return "its triple points are not those of a ladder";
    layout.hangs[xyc] = {i, 0};
    layout.hangs[xyd] = {i, 1};
    layout.span[segment(x, y)] = {0, 1};
    layout.hinged.insert(segment(x, y));
    if (i + 2 < k) {
      layout.pieces.push_back({i, i + 1, 4 + i});
      layout.span[segment(c, d)].insert(layout.span[segment(c, d)].end() - 1, 4 + i);
    }
  }
  layout.hinged.insert(segment(c, d));
  for (int i = 0; i < k; ++i)
    for (const auto& [side, half] : {std::pair{c, 0}, std::pair{d, 1}}) {
      const int s = segment(path[i], side);
      if (s < 0) return "its triple points are not those of a ladder";
      if (i == 0) {
        layout.span[s] = {half, 2};
      } else if (i + 1 == k) {
        layout.span[s] = {half, 3};
      } else {
        layout.span[s] = {4 + i - 1};
        layout.bare.insert(s);
      }
    }
  return {};
}

/// A junction of F >= 5 ends as a ladder (see ladder_layout): with 5 ends (a prism, a on top and
/// b below c, d, e), the path is a, m, b with m the one of the three whose sheets with a and b are
/// longest; with more, c and d are the two branches that meet all others.
std::string ladder_junction_layout(const DecompositionResult& decomposition, const SegmentTable& table,
                                   const std::vector<std::pair<int, int>>& contours, const std::vector<int>& by_three,
                                   const std::vector<int>& by_all, const std::vector<int>& others,
                                   JunctionLayout& layout) {
  const int F = static_cast<int>(contours.size());
  const JunctionGraph graph = junction_graph(decomposition, table, contours);
  if (!graph.problem.empty()) return "its " + std::to_string(F) + " contours: " + graph.problem;
  const auto length = [&](int x, int y) {
    const auto found = graph.segment.find(std::minmax(x, y));
    return found == graph.segment.end() ? 0.0 : table.length[found->second];
  };
  if (F == 5) {
    const int a = by_three[0], b = by_three[1];
    std::array<int, 3> around{by_all[0], by_all[1], by_all[2]};
    double best = -1.0;
    for (int i = 0; i < 3; ++i)
      if (length(a, by_all[i]) + length(b, by_all[i]) > best) {
        best = length(a, by_all[i]) + length(b, by_all[i]);
        around = {by_all[i], by_all[(i + 1) % 3], by_all[(i + 2) % 3]};
      }
    return ladder_layout(graph, around[1], around[2], {a, around[0], b}, layout);
  }
  // The path from the lower of the two branches that meet three, through those that meet four.
  std::vector<int> path{by_three[0]};
  std::set<int> left(others.begin(), others.end());
  left.erase(by_three[0]);
  while (!left.empty()) {
    int next = -1, choices = 0;
    for (int x : left)
      if (graph.segment.contains(std::minmax(path.back(), x))) {
        next = x;
        ++choices;
      }
    if (choices != 1) return "its branches other than the two that meet all do not make a path";
    path.push_back(next);
    left.erase(next);
  }
  if (path.back() != by_three[1]) return "its path of branches does not end at a branch that meets three";
  return ladder_layout(graph, by_all[0], by_all[1], path, layout);
}

/// The block template cuts every junction contour's block by spines.  Parallel spines: around
/// each contour, two neighbours meet it once (the sheets hinged on its first and last spine,
/// which hold the block's corners), and the others twice, in mirrored order on its two sides (the
/// bands between consecutive spines, one segment each side).  Otherwise two crossing spines, at a
/// junction of 4 branch ends that each meet the other three once, or a ladder of 5 or more.
CoreLayout core_layout(const DecompositionResult& decomposition, const SegmentTable& table) {
  const CenterlineResult& centerline = decomposition.centerline;
  CoreLayout layout;
  layout.in_band.assign(table.chain.size(), false);
  std::map<int, std::vector<std::pair<int, int>>> contours_at;  // junction node -> (branch, end)
  for (int b = 0; b < static_cast<int>(decomposition.branches.size()); ++b)
    for (int e = 0; e < 2; ++e) {
      const Contour& contour = decomposition.branches[b].contours[e];
      if (contour.kind == ContourKind::junction) contours_at[contour.node].emplace_back(b, e);
    }
  for (const auto& [node, contours] : contours_at) {
    const std::string where = "the junction at " + format_position(centerline.graph.nodes[node].position);
    JunctionLayout& junction = layout.at[node];
    const int ends = static_cast<int>(contours.size());
    bool parallel = true, crossing = ends == 4, ladder = ends >= 5;
    std::string why;
    std::vector<std::array<int, 2>> bands;
    std::vector<int> by_three, by_all, others;  // ladder: the branches meeting 3, all and fewer than all others
    for (const auto& [b, e] : contours) {
      const auto& segments = decomposition.branches[b].contours[e].segments;
      const int n = static_cast<int>(segments.size());
      std::map<int, int> meetings;  // neighbour -> segments along it
      bool closed = false;
      for (const ContourSegment& segment : segments) ++meetings[segment.neighbour];
      for (const SegmentUse& use : table.of_branch[b][e]) closed = closed || table.closed[use.id];
      std::vector<int> once;
      for (int k = 0; k < n; ++k)
        if (meetings[segments[k].neighbour] == 1) once.push_back(k);
      const bool plain = !closed && !meetings.contains(b);
      crossing = crossing && plain && n == 3 && once.size() == 3;
      ladder = ladder && plain && static_cast<int>(once.size()) == n && (n == 3 || n == 4 || n == ends - 1);
      if (n == 3) by_three.push_back(b);
      (n == ends - 1 ? by_all : others).push_back(b);
      bool chain = plain && once.size() == 2 &&
                   std::all_of(meetings.begin(), meetings.end(), [](const auto& m) { return m.second <= 2; });
      // The segments strictly between the two met once, either way round.
      const auto between = [&](int from, int to) {
        std::vector<int> ks;
        for (int k = (from + 1) % n; k != to; k = (k + 1) % n) ks.push_back(k);
        return ks;
      };
      std::vector<int> one_side, other_side;
      if (chain) {
        one_side = between(once[0], once[1]);
        other_side = between(once[1], once[0]);
        std::reverse(other_side.begin(), other_side.end());
        chain = one_side.size() == other_side.size();
        for (std::size_t k = 0; chain && k < one_side.size(); ++k)
          chain = segments[one_side[k]].neighbour == segments[other_side[k]].neighbour;
      }
      if (!chain && parallel)
        why = describe_branch(centerline, b) + " meets the others along " + std::to_string(n) + " segment(s)";
      parallel = parallel && chain;
      for (std::size_t k = 0; chain && k < one_side.size(); ++k) {
        const int x = table.of_branch[b][e][one_side[k]].id, y = table.of_branch[b][e][other_side[k]].id;
        bands.push_back({std::min(x, y), std::max(x, y)});
      }
    }
    if (parallel) {
      for (const auto& band : bands) {
        layout.in_band[band[0]] = layout.in_band[band[1]] = true;
        if (std::find(junction.bands.begin(), junction.bands.end(), band) == junction.bands.end())
          junction.bands.push_back(band);
      }
      continue;
    }
    ladder = ladder && by_three.size() == 2 && by_all.size() == (ends == 5 ? 3u : 2u);
    if (crossing || ladder) {
      const std::string problem =
          crossing ? crossing_layout(decomposition, table, contours, junction)
                   : ladder_junction_layout(decomposition, table, contours, by_three, by_all, others, junction);
      if (problem.empty()) continue;
      why = problem;
    }
    return {where + ": " + why + ", neither a chain of bifurcations, a crossing nor a ladder", {}, {}};
  }
  return layout;
}

/// The O-grid block's corners on a junction contour's grid, in the grid's order, the first one
/// starting a side of `side` intervals (along the spine).  Parallel spines: a hinged sheet's
/// segment of n intervals has the side's intervals in its middle, so corners at (n - side) / 2
/// and (n + side) / 2 past the segment's start; a band's segments have none.  Crossing spines:
/// the hinged sheet's segment from triple point i to j likewise with the halves l_i + l_j in its
/// middle; another sheet's segment from i to j, a corner l_j past i (the sheet is l_i x l_j).
std::vector<int> block_corners(const SegmentTable& table, const std::vector<SegmentUse>& uses, bool first_contour,
                               const std::vector<int>& count, int side, const JunctionLayout& junction,
                               const std::vector<int>& lengths, const std::vector<bool>& in_band) {
  std::vector<SegmentUse> order = uses;
  if (!first_contour) std::reverse(order.begin(), order.end());
  std::vector<int> corners;
  int start = 0;
  for (const SegmentUse& use : order) {
    const int n = count[use.id];
    if (junction.inner > 0) {
      const std::vector<int>& chain = table.chain[use.id];
      const bool from_front = use.forward == first_contour;
      int spanned = 0;
      for (int l : junction.span.at(use.id)) spanned += lengths[l];
      if (junction.hinged.contains(use.id)) {
        corners.push_back(start + (n - spanned) / 2);
        corners.push_back(start + (n + spanned) / 2);
      } else if (!junction.bare.contains(use.id)) {
        corners.push_back(start + lengths[junction.hangs.at(from_front ? chain.back() : chain.front())[1]]);
      }
    } else if (!in_band[use.id]) {
      corners.push_back(start + (n - side) / 2);
      corners.push_back(start + (n + side) / 2);
    }
    start += n;
  }
  for (std::size_t c = 0; c < corners.size(); ++c)
    if ((corners[(c + 1) % corners.size()] - corners[c] + start) % start == side) {
      std::rotate(corners.begin(), corners.begin() + static_cast<std::ptrdiff_t>(c), corners.end());
      break;
    }
  return corners;
}

/// Runs `job` for every branch, in parallel; when some fail, the error of the lowest branch is
/// the one thrown, whatever the threads' timing.
template <typename Job>
void for_each_branch(int branch_count, const Job& job) {
  std::vector<std::exception_ptr> failure(branch_count);
  tbb::parallel_for(0, branch_count, [&](int b) {
    try {
      job(b);
    } catch (...) {
      failure[b] = std::current_exception();
    }
  });
  for (const std::exception_ptr& error : failure)
    if (error) std::rethrow_exception(error);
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
  if (!options.branch_density.empty() && static_cast<int>(options.branch_density.size()) != branch_count)
    throw InvalidInputError(kStage, std::to_string(options.branch_density.size()) + " branch densities for " +
                                        std::to_string(branch_count) + " branches");
  for (std::size_t b = 0; b < options.branch_density.size(); ++b)
    if (!(options.branch_density[b] > 0.0) || !(options.branch_density[b] <= 1000.0))
      throw InvalidInputError(kStage, "branch " + std::to_string(b) +
                                          "'s density must be above 0 and at most 1000, not " +
                                          std::to_string(options.branch_density[b]));
  ensure(branch_count > 0 && decomposition.centerline.branches.size() == decomposition.branches.size(), kStage,
         std::to_string(branch_count) + " branch patches for " +
             std::to_string(decomposition.centerline.branches.size()) + " centerline branches");
  ParameterizationResult result;

  // 1. Interval counts: the element size from the median branch's circumference.
  std::vector<TubeSize> tube;
  std::vector<double> sorted;
  for (int b = 0; b < branch_count; ++b) {
    tube.push_back(tube_size(decomposition, b));
    sorted.push_back(tube.back().circumference);
  }
  std::nth_element(sorted.begin(), sorted.begin() + branch_count / 2, sorted.end());
  result.median_circumference = sorted[branch_count / 2];
  result.element_size = result.median_circumference / (options.circumferential * options.density);
  const SegmentTable table = distinct_segments(decomposition);
  // A segment's target: its share of each contour it lies on times that branch's circumference
  // as a tube (averaged over its two sides), so that a branch's counts follow its tube, not how
  // long the junction's cut made its contour; times the branch's own density.
  std::vector<double> target_sum(table.chain.size(), 0.0);
  std::vector<int> sides(table.chain.size(), 0);
  for (int b = 0; b < branch_count; ++b)
    for (int e = 0; e < 2; ++e) {
      const double contour_length = decomposition.branches[b].contours[e].length;
      if (!(contour_length > 0.0)) continue;
      for (const SegmentUse& use : table.of_branch[b][e]) {
        target_sum[use.id] += table.length[use.id] / contour_length * tube[b].circumference *
                              (options.branch_density.empty() ? 1.0 : options.branch_density[b]);
        ++sides[use.id];
      }
    }
  IntervalProblem problem;
  problem.minimum = options.circumferential;
  for (std::size_t s = 0; s < table.chain.size(); ++s) {
    const double length = sides[s] > 0 ? target_sum[s] / sides[s] : table.length[s];
    problem.target.push_back(length / result.element_size);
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
  // The O-grid core's constraints: per junction its sheets and bands; per branch between two
  // junctions one block side at both; vessel ends even, so that a lone tube's block has two
  // equal halves.
  const CoreLayout layout = options.block_core ? core_layout(decomposition, table)
                                               : CoreLayout{"asked for (block_core off, --core fan)", {}, {}};
  result.fan_reason = layout.fan_reason;
  std::map<int, int> core_junction_of_node;
  std::vector<std::array<std::array<int, 2>, 2>> core_of_end(branch_count, {{{-1, -1}, {-1, -1}}});
  const std::vector<bool> fan_even = problem.even;
  if (result.fan_reason.empty()) {
    for (int b = 0; b < branch_count; ++b)
      for (int e = 0; e < 2; ++e) {
        const Contour& contour = decomposition.branches[b].contours[e];
        if (contour.kind == ContourKind::vessel_end)
          for (const SegmentUse& use : table.of_branch[b][e]) problem.even[use.id] = true;
        if (contour.kind != ContourKind::junction) continue;
        const auto [found, inserted] =
            core_junction_of_node.emplace(contour.node, static_cast<int>(problem.core_junctions.size()));
        if (inserted) problem.core_junctions.emplace_back();
        IntervalProblem::CoreJunction& junction = problem.core_junctions[found->second];
        const JunctionLayout& cut = layout.at.at(contour.node);
        if (inserted) {
          junction.bands = cut.bands;
          junction.lengths = cut.lengths;
        }
        core_of_end[b][e] = {found->second, static_cast<int>(junction.contours.size())};
        junction.contours.emplace_back();
        junction.sides.push_back({0});
        for (const SegmentUse& use : table.of_branch[b][e]) {
          junction.contours.back().push_back(use.id);
          std::vector<int> spanned{0};
          if (cut.inner > 0) {
            spanned = cut.span.at(use.id);
            if (cut.hinged.contains(use.id)) junction.sides.back() = spanned;
          }
          const auto known = [&](const IntervalProblem::Sheet& sheet) { return sheet.segment == use.id; };
          if (!layout.in_band[use.id] && std::none_of(junction.sheets.begin(), junction.sheets.end(), known))
            junction.sheets.push_back({use.id, spanned, cut.inner == 0 || cut.hinged.contains(use.id)});
        }
      }
    for (int b = 0; b < branch_count; ++b)
      if (core_of_end[b][0][0] >= 0 && core_of_end[b][1][0] >= 0) problem.equal_sides.push_back(core_of_end[b]);
  }
  IntervalCounts solution;
  try {
    solution = solve_interval_counts(problem);
  } catch (const Error& error) {
    const bool no_counts = dynamic_cast<const NotMeshableError*>(&error) != nullptr;
    if (problem.core_junctions.empty() || !(no_counts || dynamic_cast<const SolverError*>(&error))) throw;
    // The O-grid's constraints can leave no counts where the fan's leave some, or none that
    // branch and bound finds within its nodes.
    result.fan_reason = std::string(no_counts ? "the O-grid's interval counts do not exist: "
                                              : "the O-grid's interval program found no counts: ") +
                        error.what();
    problem.core_junctions.clear();
    problem.equal_sides.clear();
    problem.even = fan_even;
    core_of_end.assign(branch_count, {{{-1, -1}, {-1, -1}}});
    core_junction_of_node.clear();
    solution = solve_interval_counts(problem);
  }
  result.segment_intervals = solution.segments;
  const std::vector<int>& count = result.segment_intervals;
  // Per branch end, its block's side along the spine at its junction (0: none).
  std::vector<std::array<int, 2>> spine(branch_count, {0, 0});
  if (result.fan_reason.empty()) {
    result.spine_intervals.assign(decomposition.centerline.graph.nodes.size(), 0);
    for (const auto& [node, j] : core_junction_of_node)
      if (layout.at.at(node).inner == 0) result.spine_intervals[node] = solution.lengths[j][0];
    for (int b = 0; b < branch_count; ++b)
      for (int e = 0; e < 2; ++e)
        if (const auto [j, c] = core_of_end[b][e]; j >= 0)
          for (int l : problem.core_junctions[j].sides[c]) spine[b][e] += solution.lengths[j][l];
  }
  // The block's corners on the contour at branch b's end e, its first corner first.
  const auto corners_at = [&](int b, int e) {
    const int j = core_of_end[b][e][0];
    return block_corners(table, table.of_branch[b][e], e == 0, count, spine[b][e],
                         layout.at.at(decomposition.branches[b].contours[e].node), solution.lengths[j], layout.in_band);
  };
  double quads = 0.0;  // refuse a density no machine could mesh before trying
  for (int b = 0; b < branch_count; ++b) {
    double around = 0.0;
    for (const SegmentUse& use : table.of_branch[b][0]) around += count[use.id];
    quads += around * std::max(2.0, tube[b].along(around));
  }
  if (quads > kMostQuads)
    throw InvalidInputError(kStage, "the density asks for about " + std::to_string(static_cast<long long>(quads)) +
                                        " quads, more than " + std::to_string(static_cast<long long>(kMostQuads)) +
                                        "; lower --density or --circumferential");

  // 2. The conjugate v of every branch says where the contours' grid points go.
  // Branches are independent here and in step 3: one per core.
  std::vector<BranchWork> work(branch_count);
  for_each_branch(branch_count, [&](int b) {
    work[b] = branch_work(decomposition, b);
    conjugate_along_contours(work[b], decomposition, b);
  });
  const auto arcs = shared_point_arcs(table, count, work);
  std::vector<std::vector<int>> ids(table.chain.size());
  std::map<int, int> id_of_mesh_point;  // a segment's ends: the points where patches meet
  for (std::size_t s = 0; s < table.chain.size(); ++s) {
    if (table.open_end[s]) continue;
    const int x = count[s];
    for (int k = 0; k < (table.closed[s] ? x : x + 1); ++k) {
      const bool end = k == 0 || k == x;
      const int mesh_point = k == 0 ? table.chain[s].front() : table.chain[s].back();
      if (end) {
        const auto [found, inserted] =
            id_of_mesh_point.emplace(mesh_point, static_cast<int>(result.contour_points.size()));
        if (inserted) result.contour_points.push_back(decomposition.mesh.points[mesh_point]);
        ids[s].push_back(found->second);
      } else {
        ids[s].push_back(static_cast<int>(result.contour_points.size()));
        result.contour_points.push_back(
            point_at(decomposition.mesh.points, table.chain[s], table.closed[s], arcs[s][k]));
      }
    }
  }

  // The spines' inner nodes, by contour point, for the volume.
  if (result.fan_reason.empty())
    for (const auto& [node, j] : core_junction_of_node) {
      const JunctionLayout& cut = layout.at.at(node);
      const int first = result.inner_nodes;
      for (const auto& [point, hang] : cut.hangs)
        result.half_spines[id_of_mesh_point.at(point)] = {first + hang[0], solution.lengths[j][hang[1]]};
      for (const auto& [x, y, l] : cut.pieces)
        result.inner_pieces.push_back({first + x, first + y, solution.lengths[j][l]});
      result.inner_nodes += cut.inner;
    }

  // 3. Per branch: the grids of both contours, v = 0 where the conjugate v of the other
  // contour's v = 0 is (so the grid does not twist), then the harmonic map.
  std::vector<std::array<ContourGrid, 2>> branch_grids(branch_count);
  std::vector<int> twist(branch_count, 0);
  std::vector<std::array<int, 2>> block(branch_count, {0, 0});  // first corner, first side
  for (int b = 0; b < branch_count; ++b) {
    const BranchPatch& patch = decomposition.branches[b];
    int total = 0;
    for (const SegmentUse& use : table.of_branch[b][0]) total += count[use.id];
    std::array<bool, 2> free;
    for (int e = 0; e < 2; ++e) free[e] = patch.contours[e].kind == ContourKind::vessel_end;
    const int reference = free[0] && !free[1] ? 1 : 0;
    const int other = 1 - reference;
    std::array<ContourGrid, 2> grids;
    std::size_t other_shift = 0;
    const auto& walk = work[b].walk;
    if (free[reference])
      grids[reference] = free_grid(walk[reference], decomposition.mesh.points, walk[reference].natural[0], total,
                                   result.contour_points);
    else
      grids[reference] =
          fixed_grid(table, ids, arcs, count, table.of_branch[b][reference], walk[reference], reference == 0);
    const double zero = walk[reference].natural_at(grids[reference].arc[0]);
    if (free[other]) {
      grids[other] = free_grid(walk[other], decomposition.mesh.points, zero, total, result.contour_points);
    } else {
      grids[other] = fixed_grid(table, ids, arcs, count, table.of_branch[b][other], walk[other], other == 0);
      if (static_cast<int>(grids[other].id.size()) != total)
        throw InternalError(kStage, describe_branch(decomposition.centerline, b) + " has " + std::to_string(total) +
                                        " intervals on one contour and " + std::to_string(grids[other].id.size()) +
                                        " on the other");
      // Between two junctions the O-grid block's corners must meet: only the turns that bring
      // the other contour's corners onto the reference's are allowed.
      std::vector<int> wanted, corners;
      if (spine[b][0] > 0 && spine[b][1] > 0) {
        wanted = corners_at(b, reference);
        corners = corners_at(b, other);
        std::sort(wanted.begin(), wanted.end());
      }
      const auto aligned = [&](int turn) {
        if (wanted.empty()) return true;
        std::vector<int> turned;
        for (int c : corners) turned.push_back(((c - turn) % total + total) % total);
        std::sort(turned.begin(), turned.end());
        return turned == wanted;
      };
      std::size_t no_twist = 0;
      for (std::size_t k = 1; k < grids[other].arc.size(); ++k)
        if (circular_distance(walk[other].natural_at(grids[other].arc[k]), zero) <
            circular_distance(walk[other].natural_at(grids[other].arc[no_twist]), zero))
          no_twist = k;
      int shift = -1;
      for (int k = 0; k < total; ++k) {
        const int distance = std::min((k - static_cast<int>(no_twist) + total) % total,
                                      (static_cast<int>(no_twist) - k + total) % total);
        if (aligned(k) && (shift < 0 || distance < std::abs(twist[b]))) {
          shift = k;
          twist[b] = distance;
        }
      }
      if (shift < 0)
        throw InternalError(kStage, describe_branch(decomposition.centerline, b) +
                                        ": no turn of its second contour's grid brings the O-grid block's corners "
                                        "together");
      rotate_grid(grids[other], static_cast<std::size_t>(shift));
      other_shift = static_cast<std::size_t>(shift);
    }
    // The block from a junction's contour (the other's turned by its shift), else a lone tube's.
    const int at_junction = spine[b][reference] > 0 ? reference : spine[b][other] > 0 ? other : -1;
    if (at_junction >= 0) {
      const std::vector<int> corners = corners_at(b, at_junction);
      const int turn = at_junction == other ? static_cast<int>(other_shift) : 0;
      block[b] = {((corners[0] - turn) % total + total) % total, spine[b][at_junction]};
    } else if (result.fan_reason.empty()) {
      block[b] = {0, total / 4};  // a lone tube: the most nearly square block of its even count
    }
    branch_grids[b] = std::move(grids);
  }
  result.branches.resize(branch_count);
  for_each_branch(branch_count, [&](int b) {
    result.branches[b] = map_branch(work[b], decomposition, b, branch_grids[b], tube[b]);
    result.branches[b].block_corner = block[b][0];
    result.branches[b].block_side = block[b][1];
    result.branches[b].twist = twist[b];
  });
  return result;
}

}  // namespace tubemesh
