// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quad/quad.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "tubemesh/core/error.h"
#include "tubemesh/parameterization/harmonic_map.h"
#include "tubemesh/quad/parameter_triangle.h"
#include "tubemesh/quad/relax_grid.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "quad";
// Barycentric tolerance: a point on an edge is in both triangles.
constexpr double kInside = -1e-9;
// Quads under this scaled Jacobian get their inner points moved (not more: a moved point bends
// the grid lines, and the Catmull-Clark fit overshoots at such kinks).
constexpr double kRelaxBelow = 0.3;
/// Rings of the blind-end cap template at most (each V quads between the contour and the centre).
constexpr int kMaxCapRings = 8;

/// The best location found so far of one grid point: its triangle's weights, the worst of them.
struct Location {
  double worst = -std::numeric_limits<double>::infinity();
  Vec3 point = Vec3::Zero();
  void offer(const std::array<double, 3>& weights, const std::array<Vec3, 3>& corners) {
    const double w = std::min({weights[0], weights[1], weights[2]});
    if (w <= worst) return;
    worst = w;
    point = weights[0] * corners[0] + weights[1] * corners[1] + weights[2] * corners[2];
  }
  [[nodiscard]] bool found() const { return worst >= kInside; }
};

/// The inner rows (0 < i < U) of a branch's grid, located in its (v, u) parameter triangles.
std::vector<Location> locate_inner_rows(const DecompositionResult& decomposition,
                                        const BranchParameterization& branch) {
  const int U = branch.u_intervals(), V = branch.v_intervals;
  const std::vector<double>& rows = branch.rows;
  std::vector<Location> located(static_cast<std::size_t>(std::max(U - 1, 0)) * V);
  for (std::size_t f = 0; f < branch.triangles.size(); ++f) {
    const auto corner = parameter_corners(branch, f);
    const auto position = surface_corners(decomposition, branch, f);
    const auto [v_low, v_high] = std::minmax({corner[0][0], corner[1][0], corner[2][0]});
    const auto [u_low, u_high] = std::minmax({corner[0][1], corner[1][1], corner[2][1]});
    // The rows whose u lies in [u_low, u_high] (up to rounding), inner rows only.
    const int i_first =
        std::max(1, static_cast<int>(std::lower_bound(rows.begin(), rows.end(), u_low - 1e-9) - rows.begin()));
    const int i_last =
        std::min(U - 1, static_cast<int>(std::upper_bound(rows.begin(), rows.end(), u_high + 1e-9) - rows.begin()) - 1);
    const int j_first = static_cast<int>(std::ceil(v_low * V - 1e-9));
    const int j_last = static_cast<int>(std::floor(v_high * V + 1e-9));
    for (int i = i_first; i <= i_last; ++i)
      for (int j = j_first; j <= j_last; ++j) {
        const auto weights = barycentric(corner, static_cast<double>(j) / V, rows[i]);
        located[static_cast<std::size_t>(i - 1) * V + ((j % V) + V) % V].offer(weights, position);
      }
  }
  return located;
}

/// Arc position (fraction of the loop's length, from its first vertex) of the loop point nearest `p`.
double arc_fraction(const std::vector<Vec3>& points, const std::vector<int>& loop, const Vec3& p) {
  double total = 0.0, best_arc = 0.0, best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = points[loop[i]];
    const Vec3& b = points[loop[(i + 1) % loop.size()]];
    const double l2 = (b - a).squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((p - a).dot(b - a) / l2, 0.0, 1.0) : 0.0;
    const double d = (a + t * (b - a) - p).squaredNorm();
    if (d < best) {
      best = d;
      best_arc = total + t * std::sqrt(l2);
    }
    total += std::sqrt(l2);
  }
  return total > 0.0 ? best_arc / total : 0.0;
}

/// A blind end's disk cap: boundary grid points `ring` (counter-clockwise seen from outside),
/// a central n x m grid inside, and quads between; new points appended to `mesh`.  With an
/// O-grid block (`block_side` > 0, its first corner at ring point `block_corner`), the central
/// grid is the block's P x Q with its corners on the block's, so that the volume closes the block.
void mesh_cap(const DecompositionResult& decomposition, const BranchPatch& patch, std::vector<int> ring, int branch,
              int block_corner, int block_side, QuadResult& result) {
  const int V = static_cast<int>(ring.size());
  ensure(V >= 4 && V % 2 == 0, kStage,
         "the cap of " + describe_branch(decomposition.centerline, branch) + " has " + std::to_string(V) +
             " intervals around; its template needs an even number, at least 4");
  // The cap in its own numbering, mapped onto the unit disk.
  std::map<int, int> local;
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
  auto local_of = [&](int p) {
    const auto [found, inserted] = local.emplace(p, static_cast<int>(points.size()));
    if (inserted) points.push_back(decomposition.mesh.points[p]);
    return found->second;
  };
  for (int f : patch.cap_triangles) {
    const auto& t = decomposition.mesh.triangles[f];
    triangles.push_back({local_of(t[0]), local_of(t[1]), local_of(t[2])});
  }
  TriangleMesh cap{points, triangles, {}};
  const auto loops = boundary_loops(cap, triangle_adjacency(cap));
  if (loops.size() != 1)
    throw InternalError(kStage, "the cap of " + describe_branch(decomposition.centerline, branch) + " has " +
                                    std::to_string(loops.size()) + " boundary loops");
  const auto disk = harmonic_disk_map(points, triangles, loops[0]);
  // The ring's angles on the disk; its order must run counter-clockwise, like the loop.
  std::vector<double> angle(V);
  for (int k = 0; k < V; ++k)
    angle[k] = 2.0 * std::numbers::pi * arc_fraction(points, loops[0], result.mesh.points[ring[k]]);
  auto turning = [&](int k) { return std::remainder(angle[(k + 1) % V] - angle[k], 2.0 * std::numbers::pi); };
  double total_turn = 0.0;
  for (int k = 0; k < V; ++k) total_turn += turning(k);
  const bool reversed = total_turn < 0.0;
  if (reversed) {
    std::reverse(ring.begin(), ring.end());
    std::reverse(angle.begin(), angle.end());
  }
  // Central rectangle of n x m square cells with its corners at 0.55 of the radius.
  const int n = block_side > 0 ? block_side : std::max(1, V / 4), m = V / 2 - n;
  const double cell = 1.1 / std::hypot(n, m);
  std::vector<std::array<double, 2>> centre_grid;  // (n + 1) x (m + 1), index a + (n + 1) b
  for (int b = 0; b <= m; ++b)
    for (int a = 0; a <= n; ++a) centre_grid.push_back({(a - 0.5 * n) * cell, (b - 0.5 * m) * cell});
  std::vector<int> perimeter;  // counter-clockwise from corner (0, 0)
  for (int a = 0; a < n; ++a) perimeter.push_back(a);
  for (int b = 0; b < m; ++b) perimeter.push_back(n + (n + 1) * b);
  for (int a = n; a > 0; --a) perimeter.push_back(a + (n + 1) * m);
  for (int b = m; b > 0; --b) perimeter.push_back((n + 1) * b);
  // Turn the perimeter so that its points face the ring's.
  int shift = 0;
  double best = std::numeric_limits<double>::infinity();
  // The block's first corner, in the turned ring, must meet a perimeter corner from which the
  // sides run as the block's do (P then Q along the ring, or Q then P where the ring was reversed).
  const int block_start = reversed ? V - 1 - block_corner : block_corner;
  const auto meets_block = [&](int s) {
    if (block_side <= 0) return true;
    const int at = (block_start + s) % V;
    const bool p_next = at == 0 || at == n + m, q_next = at == n || at == 2 * n + m;
    return (reversed ? q_next : p_next) || (n == m && (p_next || q_next));
  };
  // With a block the rectangle also turns in the disk, by the mean of its points' angles off the
  // ring's, since only a few of the perimeter's turns meet the block.
  double turn = 0.0;
  for (int s = 0; s < V; ++s) {
    if (!meets_block(s)) continue;
    double off = 0.0;
    if (block_side > 0) {
      double x = 0.0, y = 0.0;
      for (int k = 0; k < V; ++k) {
        const auto& q = centre_grid[perimeter[(k + s) % V]];
        const double d = angle[k] - std::atan2(q[1], q[0]);
        x += std::cos(d);
        y += std::sin(d);
      }
      off = std::atan2(y, x);
    }
    double cost = 0.0;
    for (int k = 0; k < V; ++k) {
      const auto& q = centre_grid[perimeter[(k + s) % V]];
      cost += std::abs(std::remainder(std::atan2(q[1], q[0]) + off - angle[k], 2.0 * std::numbers::pi));
    }
    if (cost < best) {
      best = cost;
      shift = s;
      turn = off;
    }
  }
  std::rotate(perimeter.begin(), perimeter.begin() + shift, perimeter.end());
  for (auto& [x, y] : centre_grid) {
    const double turned_x = std::cos(turn) * x - std::sin(turn) * y;
    y = std::sin(turn) * x + std::cos(turn) * y;
    x = turned_x;
  }
  // Lifts points of the unit disk onto the cap surface, appending them to the mesh.
  auto lift = [&](const std::vector<std::array<double, 2>>& at) {
    std::vector<Location> located(at.size());
    for (const auto& t : triangles) {
      const std::array<std::array<double, 2>, 3> corner{disk[t[0]], disk[t[1]], disk[t[2]]};
      const std::array<Vec3, 3> position{points[t[0]], points[t[1]], points[t[2]]};
      const auto [x_low, x_high] = std::minmax({corner[0][0], corner[1][0], corner[2][0]});
      const auto [y_low, y_high] = std::minmax({corner[0][1], corner[1][1], corner[2][1]});
      for (std::size_t g = 0; g < at.size(); ++g) {
        const auto& [x, y] = at[g];
        if (x < x_low - 1e-9 || x > x_high + 1e-9 || y < y_low - 1e-9 || y > y_high + 1e-9) continue;
        located[g].offer(barycentric(corner, x, y), position);
      }
    }
    std::vector<int> ids(at.size());
    for (std::size_t g = 0; g < at.size(); ++g) {
      if (!located[g].found())
        throw InternalError(kStage, "a point of the cap template of " +
                                        describe_branch(decomposition.centerline, branch) + " falls outside its disk");
      ids[g] = static_cast<int>(result.mesh.points.size());
      result.mesh.points.push_back(located[g].point);
    }
    return ids;
  };
  const std::vector<int> id = lift(centre_grid);
  // Rings between the contour and the rectangle's perimeter, enough that their quads are no
  // longer than wide (by the chords): one ring of long quads on a hemisphere (1.4 x as long as
  // wide) or an aneurysm sac leaves the dome to the fit to overshoot (0.6 % of the diagonal on the
  // synthetic aneurysm and v4a's sac with one ring, 0.4 % with two).
  double radial = 0.0, around = 0.0;
  for (int k = 0; k < V; ++k) {
    radial += (result.mesh.points[id[perimeter[k]]] - result.mesh.points[ring[k]]).norm();
    around += (result.mesh.points[ring[(k + 1) % V]] - result.mesh.points[ring[k]]).norm();
  }
  const int rings = std::clamp(static_cast<int>(std::ceil(radial / around - 1e-9)), 1, kMaxCapRings);
  std::vector<std::array<double, 2>> between;  // ring r (1..rings-1) at (r - 1) V + k
  for (int r = 1; r < rings; ++r) {
    const double t = static_cast<double>(r) / rings;
    for (int k = 0; k < V; ++k) {
      const auto& inner = centre_grid[perimeter[k]];
      between.push_back({(1 - t) * std::cos(angle[k]) + t * inner[0], (1 - t) * std::sin(angle[k]) + t * inner[1]});
    }
  }
  const std::vector<int> between_id = lift(between);
  auto add = [&](int a, int b, int c, int d) {
    result.mesh.quads.push_back({a, b, c, d});
    result.quad_branch.push_back(branch);
    result.quad_on_cap.push_back(true);
    result.quad_row.push_back(-1);
  };
  auto layer = [&](int r, int k) {  // r = 0: the contour, r = rings: the rectangle's perimeter
    k %= V;
    if (r == 0) return ring[k];
    if (r == rings) return id[perimeter[k]];
    return between_id[static_cast<std::size_t>(r - 1) * V + k];
  };
  CapGrid& grid = result.caps.emplace_back();
  grid.branch = branch;
  grid.first_quad = static_cast<int>(result.mesh.quads.size());
  grid.n = n;
  grid.m = m;
  for (int r = 0; r <= rings; ++r) {
    auto& points_of_ring = grid.rings.emplace_back(V);
    for (int k = 0; k < V; ++k) points_of_ring[k] = layer(r, k);
  }
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < V; ++k) add(layer(r, k), layer(r, k + 1), layer(r + 1, k + 1), layer(r + 1, k));
  for (int b = 0; b < m; ++b)
    for (int a = 0; a < n; ++a)
      add(id[a + (n + 1) * b], id[a + 1 + (n + 1) * b], id[a + 1 + (n + 1) * (b + 1)], id[a + (n + 1) * (b + 1)]);
}

}  // namespace

QuadTopology quad_topology(const QuadMesh& mesh) {
  std::map<std::pair<int, int>, std::pair<int, int>> uses;  // (low, high) -> (forward, backward)
  std::vector<bool> used(mesh.points.size(), false);
  for (const auto& q : mesh.quads)
    for (int k = 0; k < 4; ++k) {
      const int a = q[k], b = q[(k + 1) % 4];
      used[a] = true;
      auto& [forward, backward] = uses[{std::min(a, b), std::max(a, b)}];
      ++(a < b ? forward : backward);
    }
  QuadTopology topology;
  topology.edges = static_cast<int>(uses.size());
  std::map<int, int> next_on_boundary;
  for (const auto& [edge, count] : uses) {
    const int total = count.first + count.second;
    if (total == 1) {
      ++topology.boundary_edges;
      if (count.first == 1)
        next_on_boundary[edge.first] = edge.second;
      else
        next_on_boundary[edge.second] = edge.first;
    }
    if (total > 2) ++topology.non_manifold_edges;
    if (total == 2 && count.first != 1) ++topology.misoriented_edges;
  }
  topology.unused_points = static_cast<int>(std::count(used.begin(), used.end(), false));
  std::set<int> seen;
  for (const auto& [start, next] : next_on_boundary) {
    if (seen.count(start)) continue;
    ++topology.boundary_loops;
    for (int v = start; seen.insert(v).second;) {
      const auto found = next_on_boundary.find(v);
      if (found == next_on_boundary.end()) break;
      v = found->second;
    }
  }
  return topology;
}

/// Slides the grid points of junction contours along their contour where a quad at them is under
/// kRelaxBelow, to where the worst quad around them (in both branches) is best.  The inner points'
/// relaxation cannot open a quad whose corner on the contour is acute because the branch's v
/// lines meet the contour at a slant; moving that corner along the contour can.  A point where
/// three branches meet stays.  \return the number of points moved
int slide_junction_contour_points(const DecompositionResult& decomposition,
                                  const ParameterizationResult& parameterization, QuadResult& result) {
  std::vector<std::vector<int>> quads_at(result.mesh.points.size());
  for (int q = 0; q < static_cast<int>(result.mesh.quads.size()); ++q)
    for (int v : result.mesh.quads[q]) quads_at[v].push_back(q);
  auto worst_at = [&](int v) {
    double worst = std::numeric_limits<double>::infinity();
    for (int q : quads_at[v]) {
      const auto& quad = result.mesh.quads[q];
      const auto& p = result.mesh.points;
      worst = std::min(worst, quad_scaled_jacobian({p[quad[0]], p[quad[1]], p[quad[2]], p[quad[3]]}));
    }
    return worst;
  };
  const auto& surface = decomposition.mesh.points;
  int moved = 0;
  for (std::size_t b = 0; b < parameterization.branches.size(); ++b)
    for (int c = 0; c < 2; ++c) {
      const Contour& contour = decomposition.branches[b].contours[c];
      if (contour.kind != ContourKind::junction || contour.loop.size() < 3) continue;
      const std::vector<int>& loop = contour.loop;
      std::vector<double> arc(loop.size() + 1, 0.0);  // arc length at each loop point, closed
      for (std::size_t k = 0; k < loop.size(); ++k)
        arc[k + 1] = arc[k] + (surface[loop[(k + 1) % loop.size()]] - surface[loop[k]]).norm();
      const double length = arc.back();
      if (!(length > 0.0)) continue;
      auto point_at = [&](double s) {
        s -= length * std::floor(s / length);
        const std::size_t k = std::min<std::size_t>(
            loop.size() - 1, static_cast<std::size_t>(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin()) - 1);
        const double t = arc[k + 1] > arc[k] ? (s - arc[k]) / (arc[k + 1] - arc[k]) : 0.0;
        return Vec3((1.0 - t) * surface[loop[k]] + t * surface[loop[(k + 1) % loop.size()]]);
      };
      const std::vector<int>& ids = parameterization.branches[b].contour_grid[c];
      const int V = static_cast<int>(ids.size());
      for (int j = 0; j < V; ++j) {
        const int id = ids[j];
        double best = worst_at(id);
        if (best >= kRelaxBelow) continue;
        std::set<int> branches;
        for (int q : quads_at[id]) branches.insert(result.quad_branch[q]);
        if (branches.size() > 2) continue;
        auto arc_of = [&](int point) { return length * arc_fraction(surface, loop, result.mesh.points[point]); };
        const double s = arc_of(id);
        auto gap = [&](int other) {  // along the loop from s to the neighbour, either way
          double d = arc_of(other) - s;
          d -= length * std::floor(d / length + 0.5);
          return d;
        };
        const double towards_previous = gap(ids[(j + V - 1) % V]), towards_next = gap(ids[(j + 1) % V]);
        const Vec3 start = result.mesh.points[id];
        Vec3 kept = start;
        for (const double fraction : {0.4, 0.2, 0.1, 0.05})
          for (const double step : {fraction * towards_previous, fraction * towards_next}) {
            result.mesh.points[id] = point_at(s + step);
            const double worst = worst_at(id);
            if (worst > best + 1e-9) {
              best = worst;
              kept = result.mesh.points[id];
            }
            result.mesh.points[id] = kept;
          }
        if (kept != start) ++moved;
      }
    }
  return moved;
}

QuadResult build_quad_mesh(const DecompositionResult& decomposition, const ParameterizationResult& parameterization) {
  const int branch_count = static_cast<int>(parameterization.branches.size());
  ensure(branch_count == static_cast<int>(decomposition.branches.size()), kStage,
         std::to_string(branch_count) + " parameterized branches for " + std::to_string(decomposition.branches.size()) +
             " patches");
  QuadResult result;
  result.mesh.points = parameterization.contour_points;
  result.grid.resize(branch_count);
  for (int b = 0; b < branch_count; ++b) {
    const BranchParameterization& branch = parameterization.branches[b];
    const int U = branch.u_intervals(), V = branch.v_intervals;
    ensure(U >= 1 && branch.rows.front() == 0.0 && branch.rows.back() == 1.0 &&
               std::adjacent_find(branch.rows.begin(), branch.rows.end(), std::greater_equal<>()) == branch.rows.end(),
           kStage,
           describe_branch(decomposition.centerline, b) + ": its " + std::to_string(branch.rows.size()) +
               " grid rows do not rise strictly from u = 0 to u = 1");
    ensure(V >= 3 && static_cast<int>(branch.contour_grid[0].size()) == V &&
               static_cast<int>(branch.contour_grid[1].size()) == V,
           kStage,
           describe_branch(decomposition.centerline, b) + ": grid " + std::to_string(U) + " x " + std::to_string(V) +
               " with " + std::to_string(branch.contour_grid[0].size()) + " and " +
               std::to_string(branch.contour_grid[1].size()) + " contour points");
    std::vector<int>& grid = result.grid[b];
    grid.resize(static_cast<std::size_t>(U + 1) * V);
    std::copy(branch.contour_grid[0].begin(), branch.contour_grid[0].end(), grid.begin());
    std::copy(branch.contour_grid[1].begin(), branch.contour_grid[1].end(),
              grid.begin() + static_cast<std::ptrdiff_t>(U) * V);
    const std::vector<Location> inner = locate_inner_rows(decomposition, branch);
    for (std::size_t k = 0; k < inner.size(); ++k) {
      if (!inner[k].found())
        throw InternalError(kStage, "grid point (" + std::to_string(k / V + 1) + ", " + std::to_string(k % V) +
                                        ") of " + describe_branch(decomposition.centerline, b) +
                                        " falls in no parameter triangle");
      grid[V + k] = static_cast<int>(result.mesh.points.size());
      result.mesh.points.push_back(inner[k].point);
    }
    result.relaxed_points += relax_branch_grid(decomposition, branch, grid, result.mesh.points, kRelaxBelow);
    for (int i = 0; i < U; ++i)
      for (int j = 0; j < V; ++j) {
        const int jn = (j + 1) % V;
        result.mesh.quads.push_back({grid[i * V + j], grid[i * V + jn], grid[(i + 1) * V + jn], grid[(i + 1) * V + j]});
        result.quad_branch.push_back(b);
        result.quad_on_cap.push_back(false);
        result.quad_row.push_back(i);
      }
    for (int e = 0; e < 2; ++e)
      if (decomposition.branches[b].contours[e].kind == ContourKind::blind_cap)
        mesh_cap(decomposition, decomposition.branches[b], branch.contour_grid[e], b, branch.block_corner,
                 branch.block_side, result);
  }
  result.relaxed_points += slide_junction_contour_points(decomposition, parameterization, result);
  std::vector<std::int32_t> ids(result.quad_branch.begin(), result.quad_branch.end());
  result.mesh.attributes.cell_data.push_back({"BranchId", std::move(ids)});
  return result;
}

}  // namespace tubemesh
