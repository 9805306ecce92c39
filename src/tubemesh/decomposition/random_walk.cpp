// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/decomposition/random_walk.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <set>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "decomposition";

std::vector<Vec3> vertex_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.points.size(), Vec3::Zero());
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) {
    const Vec3 n = triangle_area_normal(mesh, f);
    for (int v : mesh.triangles[f]) normals[v] += n;
  }
  for (Vec3& n : normals)
    if (n.norm() > 0.0) n.normalize();
  return normals;
}

}  // namespace

double RandomWalkLabels::likelihood(int v, int l) const {
  if (unknown_index[v] < 0) return label[v] == l ? 1.0 : 0.0;
  const int column = l >= 0 && l < static_cast<int>(column_of_label.size()) ? column_of_label[l] : -1;
  return column < 0 ? 0.0 : values[unknown_index[v]][column];
}

RandomWalkLabels random_walk_labels(const TriangleMesh& mesh, const std::vector<int>& seed_label, double sigma) {
  const int n = static_cast<int>(mesh.points.size());
  RandomWalkLabels result;
  result.label = seed_label;
  result.unknown_index.assign(n, -1);
  int unknowns = 0;
  for (int v = 0; v < n; ++v)
    if (seed_label[v] < 0) result.unknown_index[v] = unknowns++;
  if (unknowns == 0) return result;

  std::set<std::pair<int, int>> edges;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(t[k], t[(k + 1) % 3]));
  double mean_edge = 0.0;
  for (const auto& [a, b] : edges) mean_edge += (mesh.points[a] - mesh.points[b]).norm();
  mean_edge /= static_cast<double>(std::max<std::size_t>(edges.size(), 1));
  const std::vector<Vec3> normals = vertex_normals(mesh);

  int max_label = -1;
  for (int l : seed_label) max_label = std::max(max_label, l);
  result.column_of_label.assign(max_label + 1, -1);
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<std::vector<std::pair<int, double>>> seed_pull(unknowns);  // (label, weight)
  std::vector<double> diagonal(unknowns, 0.0);
  for (const auto& [a, b] : edges) {
    const int ua = result.unknown_index[a], ub = result.unknown_index[b];
    if (ua < 0 && ub < 0) continue;
    const double length = std::max((mesh.points[a] - mesh.points[b]).norm(), 1e-12 * mean_edge);
    const double w = std::exp(-(1.0 - normals[a].dot(normals[b])) / sigma) * mean_edge / length;
    if (ua >= 0) diagonal[ua] += w;
    if (ub >= 0) diagonal[ub] += w;
    if (ua >= 0 && ub >= 0) {
      entries.emplace_back(ua, ub, -w);
      entries.emplace_back(ub, ua, -w);
    } else if (ua >= 0) {
      seed_pull[ua].emplace_back(seed_label[b], w);
    } else {
      seed_pull[ub].emplace_back(seed_label[a], w);
    }
  }
  int columns = 0;
  for (const auto& pulls : seed_pull)
    for (const auto& [l, w] : pulls)
      if (result.column_of_label[l] < 0) result.column_of_label[l] = columns++;
  if (columns == 0)
    throw NotMeshableError(
        kStage,
        std::to_string(unknowns) + " junction vertices touch no branch (first at " +
            format_position(mesh.points[std::find(seed_label.begin(), seed_label.end(), -1) - seed_label.begin()]) +
            ")");
  for (int u = 0; u < unknowns; ++u) entries.emplace_back(u, u, diagonal[u]);
  Eigen::SparseMatrix<double> laplacian(unknowns, unknowns);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, columns);
  for (int u = 0; u < unknowns; ++u)
    for (const auto& [l, w] : seed_pull[u]) rhs(u, result.column_of_label[l]) += w;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
  if (solver.info() != Eigen::Success)
    throw NotMeshableError(kStage, "random walk: a junction region of " + std::to_string(unknowns) +
                                       " vertices is cut off from every branch");
  const Eigen::MatrixXd x = solver.solve(rhs);
  if (!x.allFinite()) throw SolverError(kStage, "random walk: the solution is not finite");

  std::vector<int> label_of_column(columns);
  for (int l = 0; l <= max_label; ++l)
    if (result.column_of_label[l] >= 0) label_of_column[result.column_of_label[l]] = l;
  result.values.assign(unknowns, std::vector<double>(columns));
  for (int v = 0; v < n; ++v) {
    const int u = result.unknown_index[v];
    if (u < 0) continue;
    int best = 0;
    for (int c = 0; c < columns; ++c) {
      result.values[u][c] = x(u, c);
      if (x(u, c) > x(u, best)) best = c;
    }
    result.label[v] = label_of_column[best];
  }
  return result;
}

}  // namespace tubemesh
