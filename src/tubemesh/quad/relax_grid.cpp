// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quad/relax_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <set>

#include "tubemesh/quad/parameter_triangle.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

/// Finds the surface point at given (u, v) of a branch: its parameter triangles in buckets.
class ParameterLocator {
 public:
  ParameterLocator(const DecompositionResult& decomposition, const BranchParameterization& branch)
      : decomposition_(decomposition), branch_(branch) {
    for (const auto& corner : branch.corner_v)
      for (double v : corner) {
        v_low_ = std::min(v_low_, v);
        v_high_ = std::max(v_high_, v);
      }
    cells_ = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(branch.triangles.size()) / 2.0)));
    buckets_.resize(static_cast<std::size_t>(cells_) * cells_);
    for (int f = 0; f < static_cast<int>(branch.triangles.size()); ++f) {
      const auto& t = branch.triangles[f];
      const auto [v0, v1] = std::minmax({branch.corner_v[f][0], branch.corner_v[f][1], branch.corner_v[f][2]});
      const auto [u0, u1] = std::minmax({branch.u[t[0]], branch.u[t[1]], branch.u[t[2]]});
      for (int a = cell_u(u0); a <= cell_u(u1); ++a)
        for (int b = cell_v(v0); b <= cell_v(v1); ++b) buckets_[a * cells_ + b].push_back(f);
    }
  }

  /// The point at (u, v), v taken modulo 1; nothing when (u, v) is in no triangle.
  [[nodiscard]] std::optional<Vec3> lift(double u, double v) const {
    v -= std::floor(v);
    for (const double shifted : {v, v + 1.0, v - 1.0}) {
      if (shifted < v_low_ || shifted > v_high_) continue;
      for (int f : buckets_[cell_u(u) * cells_ + cell_v(shifted)]) {
        const auto w = barycentric(parameter_corners(branch_, f), shifted, u);
        if (std::min({w[0], w[1], w[2]}) < -1e-12) continue;
        const auto p = surface_corners(decomposition_, branch_, f);
        return w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
      }
    }
    return std::nullopt;
  }

 private:
  [[nodiscard]] int cell_u(double u) const { return std::clamp(static_cast<int>(u * cells_), 0, cells_ - 1); }
  [[nodiscard]] int cell_v(double v) const {
    return std::clamp(static_cast<int>((v - v_low_) / (v_high_ - v_low_) * cells_), 0, cells_ - 1);
  }

  const DecompositionResult& decomposition_;
  const BranchParameterization& branch_;
  double v_low_ = std::numeric_limits<double>::infinity();
  double v_high_ = -std::numeric_limits<double>::infinity();
  int cells_ = 1;
  std::vector<std::vector<int>> buckets_;
};

}  // namespace

int relax_branch_grid(const DecompositionResult& decomposition, const BranchParameterization& branch,
                      const std::vector<int>& grid, std::vector<Vec3>& points, double threshold) {
  const int U = branch.u_intervals(), V = branch.v_intervals;
  if (U < 2) return 0;  // no inner row
  const std::vector<double>& rows = branch.rows;
  auto row_spacing = [&](int i) { return 0.5 * (rows[i + 1] - rows[i - 1]); };  // around inner row i
  auto id = [&](int i, int j) { return grid[static_cast<std::size_t>(i) * V + ((j % V) + V) % V]; };
  auto quality = [&](int i, int j) {  // quad (i, j): rows i..i+1, columns j..j+1
    return quad_scaled_jacobian(
        {points[id(i, j)], points[id(i, j + 1)], points[id(i + 1, j + 1)], points[id(i + 1, j)]});
  };
  auto worst_around = [&](int i, int j) {
    return std::min({quality(i - 1, j - 1), quality(i - 1, j), quality(i, j - 1), quality(i, j)});
  };
  // A point stays within 0.45 of the spacing of its home (rows[i], j / V) in u and in v: one
  // that wandered onto its neighbour would make a quad with a vanishing edge, whose scaled
  // Jacobian is the round-off's direction of that edge, not a measure of the quad.
  auto near_home = [&](int i, int j, double u, double v) {
    return std::abs(u - rows[i]) <= 0.45 * std::min(rows[i + 1] - rows[i], rows[i] - rows[i - 1]) &&
           std::abs(v - static_cast<double>(j) / V) * V <= 0.45;
  };
  const ParameterLocator locator(decomposition, branch);
  std::vector<std::array<double, 2>> parameter(grid.size());  // (u, v) of inner points
  for (int i = 1; i < U; ++i)
    for (int j = 0; j < V; ++j) parameter[static_cast<std::size_t>(i) * V + j] = {rows[i], static_cast<double>(j) / V};
  std::set<int> moved;
  for (int pass = 0; pass < 8; ++pass) {
    std::set<std::pair<int, int>> candidates;  // inner points next to a poor quad
    for (int i = 0; i < U; ++i)
      for (int j = 0; j < V; ++j)
        if (quality(i, j) < threshold)
          for (const auto& [a, b] : {std::pair{i, j}, {i, j + 1}, {i + 1, j}, {i + 1, j + 1}})
            if (a > 0 && a < U) candidates.emplace(a, (b + V) % V);
    bool improved = false;
    for (const auto& [i, j] : candidates) {
      const std::size_t k = static_cast<std::size_t>(i) * V + j;
      Vec3& point = points[grid[k]];
      double best = worst_around(i, j);
      for (const double step : {0.4, 0.2, 0.1, 0.05}) {
        for (bool again = true; again;) {
          again = false;
          const std::array<double, 2> from = parameter[k];
          for (int d = 0; d < 8; ++d) {
            const double angle = d * std::numbers::pi / 4.0;
            const double u = from[0] + step * std::cos(angle) * row_spacing(i),
                         v = from[1] + step * std::sin(angle) / V;
            if (u <= 0.0 || u >= 1.0 || !near_home(i, j, u, v)) continue;
            const auto lifted = locator.lift(u, v);
            if (!lifted) continue;
            const Vec3 kept = point;
            point = *lifted;
            const double worst = worst_around(i, j);
            if (worst > best + 1e-9) {
              best = worst;
              parameter[k] = {u, v};
              again = improved = true;
              moved.insert(grid[k]);
            } else {
              point = kept;
            }
          }
        }
      }
    }
    if (!improved) break;
  }
  if (moved.empty()) return 0;
  // Spread the moves: every other inner point shifts (in u, v) by the average of its neighbours'
  // shifts (none on the contours), so grid lines bend gently instead of kinking, which the
  // Catmull-Clark fit would overshoot.  Kept only if the branch's worst quad is no worse.
  auto k_of = [&](int i, int j) { return static_cast<std::size_t>(i) * V + ((j % V) + V) % V; };
  std::vector<std::array<double, 2>> shift(grid.size(), {0.0, 0.0});
  for (int i = 1; i < U; ++i)
    for (int j = 0; j < V; ++j) {
      const std::size_t k = k_of(i, j);
      shift[k] = {parameter[k][0] - rows[i], parameter[k][1] - static_cast<double>(j) / V};
    }
  for (int sweep = 0; sweep < 30; ++sweep)
    for (int i = 1; i < U; ++i)
      for (int j = 0; j < V; ++j) {
        const std::size_t k = k_of(i, j);
        if (moved.count(grid[k])) continue;
        for (int c = 0; c < 2; ++c)
          shift[k][c] = 0.25 * (shift[k_of(i - 1, j)][c] + shift[k_of(i + 1, j)][c] + shift[k_of(i, j - 1)][c] +
                                shift[k_of(i, j + 1)][c]);
      }
  auto worst_quad = [&] {
    double worst = std::numeric_limits<double>::infinity();
    for (int i = 0; i < U; ++i)
      for (int j = 0; j < V; ++j) worst = std::min(worst, quality(i, j));
    return worst;
  };
  const double before = worst_quad();
  const std::vector<Vec3> kept = points;
  for (int i = 1; i < U; ++i)
    for (int j = 0; j < V; ++j) {
      const std::size_t k = k_of(i, j);
      if (moved.count(grid[k]) || std::hypot(shift[k][0] / row_spacing(i), shift[k][1] * V) < 1e-3) continue;
      const double u = rows[i] + shift[k][0];
      if (u <= 0.0 || u >= 1.0) continue;
      if (const auto lifted = locator.lift(u, static_cast<double>(j) / V + shift[k][1])) points[grid[k]] = *lifted;
    }
  if (worst_quad() < before - 1e-9) points = kept;
  return static_cast<int>(moved.size());
}

}  // namespace tubemesh
