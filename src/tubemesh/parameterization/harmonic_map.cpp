// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/parameterization/harmonic_map.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <set>

#include "tubemesh/core/error.h"
#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "parameterization";

using Edge = std::pair<int, int>;  // (lower, higher) vertex

Edge edge_of(int a, int b) {
  return {std::min(a, b), std::max(a, b)};
}

/// The triangles' edges, each once and sorted, with the corners that name each: sorted vectors
/// where std::map's nodes cost most of a branch's map (iterating them in the same order keeps
/// every sum, and so the result, as it was).
struct EdgeTable {
  std::vector<Edge> edges;                      // sorted, each once
  std::vector<std::array<int, 3>> corner_edge;  // per triangle corner k: its edge to corner k + 1
  std::vector<int> first;                       // per edge, into `corners`; edges.size() + 1 of them
  std::vector<int> corners;                     // 3 f + k, grouped by edge, ascending within one

  explicit EdgeTable(const std::vector<std::array<int, 3>>& triangles) {
    std::vector<std::pair<Edge, int>> keyed;
    keyed.reserve(3 * triangles.size());
    for (std::size_t f = 0; f < triangles.size(); ++f)
      for (int k = 0; k < 3; ++k)
        keyed.emplace_back(edge_of(triangles[f][k], triangles[f][(k + 1) % 3]), static_cast<int>(3 * f) + k);
    std::sort(keyed.begin(), keyed.end());
    corner_edge.resize(triangles.size());
    corners.reserve(keyed.size());
    for (std::size_t i = 0; i < keyed.size(); ++i) {
      if (i == 0 || keyed[i].first != keyed[i - 1].first) {
        edges.push_back(keyed[i].first);
        first.push_back(static_cast<int>(i));
      }
      const int corner = keyed[i].second;
      corner_edge[static_cast<std::size_t>(corner / 3)][static_cast<std::size_t>(corner % 3)] =
          static_cast<int>(edges.size()) - 1;
      corners.push_back(corner);
    }
    first.push_back(static_cast<int>(keyed.size()));
  }
  /// The index of edge (a, b), -1 when no triangle has it.
  [[nodiscard]] int find(int a, int b) const {
    const Edge e = edge_of(a, b);
    const auto at = std::lower_bound(edges.begin(), edges.end(), e);
    return at != edges.end() && *at == e ? static_cast<int>(at - edges.begin()) : -1;
  }
};

/// Cotangent of the angle at `c` in triangle a-b-c, bounded so that slivers stay finite.
double cotangent(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 x = a - c, y = b - c;
  const double sine = x.cross(y).norm();
  const double cosine = x.dot(y);
  if (sine <= 1e-14 * x.norm() * y.norm()) return cosine > 0 ? 1e4 : -1e4;
  return std::clamp(cosine / sine, -1e4, 1e4);
}

/// Cheapest path from `start` to `end` whose inner vertices are not on the boundary; then every
/// shortcut (two path vertices joined by an edge) taken, so the seam is a simple cut.
std::vector<int> find_seam(const CylinderProblem& problem, const std::vector<std::vector<int>>& neighbours,
                           const std::vector<bool>& on_boundary, const SeamCost& cost) {
  const int n = static_cast<int>(problem.points.size());
  std::vector<double> distance(n, std::numeric_limits<double>::infinity());
  std::vector<int> previous(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  distance[problem.seam_start] = 0.0;
  queue.emplace(0.0, problem.seam_start);
  while (!queue.empty()) {
    const auto [d, a] = queue.top();
    queue.pop();
    if (d > distance[a] || a == problem.seam_end) continue;
    if (a != problem.seam_start && on_boundary[a]) continue;
    for (int b : neighbours[a]) {
      if (on_boundary[b] && b != problem.seam_end) continue;
      const double next = d + cost(a, b);
      if (next < distance[b]) {
        distance[b] = next;
        previous[b] = a;
        queue.emplace(next, b);
      }
    }
  }
  if (previous[problem.seam_end] < 0) return {};
  std::vector<int> path;
  for (int v = problem.seam_end; v >= 0; v = previous[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  for (bool shortened = true; shortened;) {
    shortened = false;
    for (std::size_t i = 0; i + 2 < path.size() && !shortened; ++i)
      for (std::size_t j = path.size() - 1; j > i + 1; --j)
        if (std::binary_search(neighbours[path[i]].begin(), neighbours[path[i]].end(), path[j])) {
          path.erase(path.begin() + static_cast<std::ptrdiff_t>(i) + 1, path.begin() + static_cast<std::ptrdiff_t>(j));
          shortened = true;
          break;
        }
  }
  return path;
}

/// 1 at the corners of seam vertices in triangles on the seam's left (the side where v is near
/// 1: the triangles holding the seam's half-edges, and the fans around each seam vertex up to
/// the seam edges and the boundary), else 0.
std::vector<std::array<double, 3>> seam_offsets(const CylinderProblem& problem, const EdgeTable& table,
                                                const std::vector<int>& seam) {
  const int faces = static_cast<int>(problem.triangles.size());
  std::vector<std::array<double, 3>> offset(faces, {0.0, 0.0, 0.0});
  // The triangle holding half-edge a -> b (the last one, should there be two), -1 for none.
  const auto face_of_halfedge = [&](int a, int b) {
    const int e = table.find(a, b);
    int face = -1;
    if (e >= 0)
      for (int i = table.first[e]; i < table.first[e + 1]; ++i) {
        const int f = table.corners[i] / 3, k = table.corners[i] % 3;
        if (problem.triangles[f][k] == a) face = f;
      }
    return face;
  };
  std::set<Edge> seam_edges;
  for (std::size_t i = 0; i + 1 < seam.size(); ++i) seam_edges.insert(edge_of(seam[i], seam[i + 1]));
  for (std::size_t i = 0; i < seam.size(); ++i) {
    const int s = seam[i];
    std::vector<int> stack;
    std::set<int> left;
    auto seed = [&](int a, int b) {
      const int face = face_of_halfedge(a, b);
      if (face >= 0 && left.insert(face).second) stack.push_back(face);
    };
    if (i + 1 < seam.size()) seed(s, seam[i + 1]);
    if (i > 0) seed(seam[i - 1], s);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int w : problem.triangles[f]) {
        if (w == s || seam_edges.count(edge_of(s, w))) continue;
        const int e = table.find(s, w);
        for (int c = table.first[e]; c < table.first[e + 1]; ++c)
          if (left.insert(table.corners[c] / 3).second) stack.push_back(table.corners[c] / 3);
      }
    }
    for (int f : left)
      for (int k = 0; k < 3; ++k)
        if (problem.triangles[f][k] == s) offset[f][k] = 1.0;
  }
  return offset;
}

/// One unknown field of a Laplace problem: its values (read at the fixed vertices, written at the
/// others) and whether v's jump along the edges applies to it.
struct Field {
  std::vector<double>* x;
  bool with_jumps;
};

/// Solves sum_j w_ij (x_i - x_j - jump_ij) = 0 at every vertex not `fixed`, for every field, with
/// one factorization of the matrix they share.
void solve_laplace(const std::vector<Edge>& edges, const std::vector<double>& weight, const std::vector<double>& jump,
                   const std::vector<bool>& fixed, const std::vector<Field>& fields) {
  const int n = static_cast<int>(fixed.size());
  std::vector<int> unknown(n, -1);
  int unknowns = 0;
  for (int v = 0; v < n; ++v)
    if (!fixed[v]) unknown[v] = unknowns++;
  if (unknowns == 0) return;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, static_cast<Eigen::Index>(fields.size()));
  std::vector<Eigen::Triplet<double>> entries;
  auto add = [&](int i, int j, double w, double jump) {
    if (unknown[i] < 0) return;
    entries.emplace_back(unknown[i], unknown[i], w);
    if (unknown[j] >= 0) entries.emplace_back(unknown[i], unknown[j], -w);
    for (std::size_t f = 0; f < fields.size(); ++f) {
      if (fields[f].with_jumps) rhs(unknown[i], static_cast<Eigen::Index>(f)) += w * jump;
      if (unknown[j] < 0) rhs(unknown[i], static_cast<Eigen::Index>(f)) += w * (*fields[f].x)[j];
    }
  };
  for (std::size_t e = 0; e < edges.size(); ++e) {
    add(edges[e].first, edges[e].second, weight[e], jump[e]);
    add(edges[e].second, edges[e].first, weight[e], -jump[e]);
  }
  Eigen::SparseMatrix<double> matrix(unknowns, unknowns);
  matrix.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
  if (solver.info() != Eigen::Success)
    throw SolverError(kStage,
                      "the Laplacian of a branch (" + std::to_string(unknowns) + " unknowns) could not be factored");
  const Eigen::MatrixXd solution = solver.solve(rhs);
  for (std::size_t f = 0; f < fields.size(); ++f)
    for (int v = 0; v < n; ++v)
      if (unknown[v] >= 0) (*fields[f].x)[v] = solution(unknown[v], static_cast<Eigen::Index>(f));
}

}  // namespace

namespace {

/// `positive_cotangent_weights` over a table's edges: per edge, in its order.
std::vector<double> cotangent_weights(const std::vector<Vec3>& points, const std::vector<std::array<int, 3>>& triangles,
                                      const EdgeTable& table, int& clamped) {
  std::vector<double> weights(table.edges.size(), 0.0);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles[f][k], b = triangles[f][(k + 1) % 3], c = triangles[f][(k + 2) % 3];
      weights[static_cast<std::size_t>(table.corner_edge[f][k])] += 0.5 * cotangent(points[a], points[b], points[c]);
    }
  double mean = 0.0;
  for (double weight : weights) mean += std::abs(weight);
  mean /= static_cast<double>(std::max<std::size_t>(weights.size(), 1));
  clamped = 0;
  for (double& weight : weights)
    if (weight < 1e-3 * mean) {
      weight = 1e-3 * mean;
      ++clamped;
    }
  return weights;
}

}  // namespace

std::vector<std::pair<std::pair<int, int>, double>> positive_cotangent_weights(
    const std::vector<Vec3>& points, const std::vector<std::array<int, 3>>& triangles, int& clamped) {
  const EdgeTable table(triangles);
  const std::vector<double> weights = cotangent_weights(points, triangles, table, clamped);
  std::vector<std::pair<Edge, double>> result;
  result.reserve(weights.size());
  for (std::size_t e = 0; e < weights.size(); ++e) result.emplace_back(table.edges[e], weights[e]);
  return result;
}

std::vector<std::array<double, 2>> harmonic_disk_map(const std::vector<Vec3>& points,
                                                     const std::vector<std::array<int, 3>>& triangles,
                                                     const std::vector<int>& boundary) {
  const int n = static_cast<int>(points.size());
  ensure(boundary.size() >= 3, kStage, "disk map: a boundary of " + std::to_string(boundary.size()) + " vertices");
  std::vector<std::array<double, 2>> position(n, {0.0, 0.0});
  std::vector<int> unknown(n, 0);
  double length = 0.0;
  for (std::size_t i = 0; i < boundary.size(); ++i)
    length += (points[boundary[(i + 1) % boundary.size()]] - points[boundary[i]]).norm();
  double arc = 0.0;
  for (std::size_t i = 0; i < boundary.size(); ++i) {
    if (i > 0) arc += (points[boundary[i]] - points[boundary[i - 1]]).norm();
    const double angle = 2.0 * std::numbers::pi * arc / length;
    position[boundary[i]] = {std::cos(angle), std::sin(angle)};
    unknown[boundary[i]] = -1;
  }
  int unknowns = 0;
  for (int v = 0; v < n; ++v)
    if (unknown[v] == 0)
      unknown[v] = unknowns++;
    else
      unknown[v] = -1;
  if (unknowns == 0) return position;
  int clamped = 0;
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, 2);
  for (const auto& [edge, w] : positive_cotangent_weights(points, triangles, clamped))
    for (const auto& [i, j] : {edge, Edge{edge.second, edge.first}}) {
      if (unknown[i] < 0) continue;
      entries.emplace_back(unknown[i], unknown[i], w);
      if (unknown[j] >= 0) {
        entries.emplace_back(unknown[i], unknown[j], -w);
      } else {
        rhs(unknown[i], 0) += w * position[j][0];
        rhs(unknown[i], 1) += w * position[j][1];
      }
    }
  Eigen::SparseMatrix<double> matrix(unknowns, unknowns);
  matrix.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
  if (solver.info() != Eigen::Success)
    throw SolverError(
        kStage, "the Laplacian of a disk (" + std::to_string(unknowns) + " inner vertices) could not be factored");
  const Eigen::MatrixXd inner = solver.solve(rhs);
  for (int v = 0; v < n; ++v)
    if (unknown[v] >= 0) position[v] = {inner(unknown[v], 0), inner(unknown[v], 1)};
  return position;
}

CylinderMap harmonic_cylinder_map(const CylinderProblem& problem, const SeamCost& cost) {
  const int n = static_cast<int>(problem.points.size());
  ensure(n > 0 && !problem.triangles.empty() &&
             (problem.natural_v || problem.boundary_v.size() == problem.points.size()) && problem.seam_start >= 0 &&
             problem.seam_start < n && problem.seam_end >= 0 && problem.seam_end < n,
         kStage,
         "cylinder map: " + std::to_string(n) + " points, " + std::to_string(problem.triangles.size()) +
             " triangles, " + std::to_string(problem.boundary_v.size()) + " boundary values, seam " +
             std::to_string(problem.seam_start) + " -> " + std::to_string(problem.seam_end));
  std::vector<bool> on_boundary(n, false);
  std::vector<double> fixed_u(n, 0.0);
  for (int e = 0; e < 2; ++e)
    for (int v : problem.boundary[e]) {
      on_boundary[v] = true;
      fixed_u[v] = e;
    }
  CylinderMap map;
  const auto neighbours = vertex_neighbours(problem.points.size(), problem.triangles);
  map.seam = find_seam(problem, neighbours, on_boundary, cost);
  if (map.seam.empty())
    throw NotMeshableError(kStage, "no seam joins the two contours of a branch through its inside (from " +
                                       format_position(problem.points[problem.seam_start]) + " to " +
                                       format_position(problem.points[problem.seam_end]) + ")");
  const EdgeTable table(problem.triangles);
  const auto offset = seam_offsets(problem, table, map.seam);

  // Edge weights and the jump of v along each edge, from lower to higher vertex.
  const std::vector<double> weight = cotangent_weights(problem.points, problem.triangles, table, map.clamped_weights);
  std::vector<double> jump(table.edges.size(), 0.0);
  for (std::size_t f = 0; f < problem.triangles.size(); ++f) {
    const auto& t = problem.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      jump[static_cast<std::size_t>(table.corner_edge[f][k])] =
          a < b ? offset[f][(k + 1) % 3] - offset[f][k] : offset[f][k] - offset[f][(k + 1) % 3];
    }
  }

  // v: Dirichlet on both contours, or natural there with only the seam's start pinned.
  std::vector<bool> fixed_v = on_boundary;
  if (problem.natural_v) {
    fixed_v.assign(n, false);
    fixed_v[problem.seam_start] = true;
  }
  std::vector<double> v(n, 0.0);
  for (int i = 0; i < n; ++i)
    if (on_boundary[i] && !problem.natural_v) v[i] = problem.boundary_v[i];
  map.u = fixed_u;
  if (problem.natural_v)
    solve_laplace(table.edges, weight, jump, fixed_v, {{&v, true}});
  else
    solve_laplace(table.edges, weight, jump, on_boundary, {{&v, true}, {&map.u, false}});
  map.v = v;
  map.corner_v.resize(problem.triangles.size());
  for (std::size_t f = 0; f < problem.triangles.size(); ++f) {
    const auto& t = problem.triangles[f];
    for (int k = 0; k < 3; ++k) map.corner_v[f][k] = v[t[k]] + offset[f][k];
    const double x1 = map.corner_v[f][1] - map.corner_v[f][0], y1 = map.u[t[1]] - map.u[t[0]];
    const double x2 = map.corner_v[f][2] - map.corner_v[f][0], y2 = map.u[t[2]] - map.u[t[0]];
    if (!problem.natural_v && x1 * y2 - x2 * y1 < 0.0 && map.flipped_triangles++ == 0)
      map.first_flipped = static_cast<int>(f);
  }
  return map;
}

}  // namespace tubemesh
