// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/mend_faces.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/hex/solid_subdivision.h"
#include "tubemesh/quality/face_checks.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {

namespace {

// A move may lower the worst scaled Jacobian around a point to this, when it is above.
constexpr double kQualityFloor = 0.3;
// The search stops once every face around the point passes by this margin (the tetrahedra's
// volume over the cube of the face's mean edge): well clear of the check, not merely on it.
constexpr double kEnoughMargin = 1e-3;
constexpr int kMostSearchSteps = 200;

double scaled_jacobian(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  std::array<Vec3, 8> corners;
  for (int k = 0; k < 8; ++k) corners[k] = points[hex[k]];
  const double q = hex_scaled_jacobian(corners);
  return q == kVerdictDegenerate ? -1.0 : q;
}

}  // namespace

MendedFaces mend_solver_faces(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                              const std::vector<int>& point_label, int rounds) {
  MendedFaces result;
  HexMesh mesh{std::move(points), hexes, {}};
  std::vector<int> across;
  FaceChecks checks = check_faces(mesh, &across);
  result.failing_before = static_cast<int>(checks.failing_hexes.size());
  std::vector<bool> moved(mesh.points.size(), false);
  if (!checks.failing_hexes.empty()) {
    for (int round = 0; round < rounds && !checks.failing_hexes.empty(); ++round) {
      // The inner points of the failing hexes, and the hexes around each.
      std::vector<int> slot(mesh.points.size(), -1);
      std::vector<int> movable;
      for (int h : checks.failing_hexes)
        for (int v : hexes[h])
          if (point_label[v] == kInteriorPoint && slot[v] < 0) {
            slot[v] = static_cast<int>(movable.size());
            movable.push_back(v);
          }
      std::vector<std::vector<int>> around(movable.size());
      for (std::size_t h = 0; h < hexes.size(); ++h)
        for (int v : hexes[h])
          if (slot[v] >= 0) around[slot[v]].push_back(static_cast<int>(h));
      for (std::size_t c = 0; c < movable.size(); ++c) {
        const int v = movable[c];
        const std::vector<int>& local = around[c];
        // The centres of the hexes across the local hexes' faces that do not hold v stay put.
        std::vector<Vec3> fixed_centre(6 * local.size());
        for (std::size_t i = 0; i < local.size(); ++i)
          for (int f = 0; f < 6; ++f)
            if (const int o = across[6 * local[i] + f] < 0 ? -1 : across[6 * local[i] + f] / 6;
                o >= 0 && std::find(local.begin(), local.end(), o) == local.end())
              fixed_centre[6 * i + f] = hex_centre(mesh.points, hexes[o]);
        // Lexicographic: fewer failures around (concave hexes, faces failing face tets, hexes of
        // small determinant) first, then the worst face-tets margin over kEnoughMargin or
        // determinant over twice the threshold (1: enough), so thin slabs thicken.
        struct Score {
          int failures = 0;
          double margin = std::numeric_limits<double>::infinity();
          [[nodiscard]] bool better_than(const Score& o) const {
            return failures != o.failures ? failures < o.failures : margin > o.margin;
          }
        };
        auto score = [&] {
          Score result;
          std::vector<Vec3> centre(local.size());
          for (std::size_t i = 0; i < local.size(); ++i) {
            centre[i] = hex_centre(mesh.points, hexes[local[i]]);
            result.failures += is_concave(mesh.points, hexes[local[i]]) ? 1 : 0;
            const double d = cell_determinant(mesh.points, hexes[local[i]], &across[6 * local[i]]);
            result.failures += d < kSmallDeterminant ? 1 : 0;
            result.margin = std::min(result.margin, std::min(1.0, d / (2.0 * kSmallDeterminant)));
          }
          for (std::size_t i = 0; i < local.size(); ++i)
            for (int f = 0; f < 6; ++f) {
              const int o = across[6 * local[i] + f] < 0 ? -1 : across[6 * local[i] + f] / 6;
              const Vec3* other = nullptr;
              if (o >= 0) {
                const auto at = std::find(local.begin(), local.end(), o);
                other = at != local.end() ? &centre[at - local.begin()] : &fixed_centre[6 * i + f];
              }
              const double m = face_tets_margin(mesh.points, hexes[local[i]], f, centre[i], other);
              result.failures += m > 0.0 ? 0 : 1;
              result.margin = std::min(result.margin, m / kEnoughMargin);
            }
          return result;
        };
        auto least_quality = [&] {
          double worst = 1.0;
          for (int h : local) worst = std::min(worst, scaled_jacobian(mesh.points, hexes[h]));
          return worst;
        };
        Score now = score();
        if (now.failures == 0 && now.margin >= 1.0) continue;
        const double floor = std::min(least_quality(), kQualityFloor);
        double edge = 0.0;
        int edges = 0;
        for (int h : local)
          for (const auto& [a, b] : kHexEdges)
            if (hexes[h][a] == v || hexes[h][b] == v) {
              edge += (mesh.points[hexes[h][a]] - mesh.points[hexes[h][b]]).norm();
              ++edges;
            }
        edge /= std::max(edges, 1);
        const Vec3 start = mesh.points[v];
        int steps = 0;
        for (double step = 0.2 * edge;
             step > 1e-3 * edge && (now.failures > 0 || now.margin < 1.0) && steps < kMostSearchSteps; ++steps) {
          const Vec3 from = mesh.points[v];
          Vec3 best = from;
          for (int axis = 0; axis < 3; ++axis)
            for (double sign : {-1.0, 1.0}) {
              mesh.points[v] = from + sign * step * Vec3::Unit(axis);
              const Score tried = score();
              if (tried.better_than(now) && least_quality() >= floor) {
                now = tried;
                best = mesh.points[v];
              }
            }
          mesh.points[v] = best;
          if (best == from) step *= 0.5;
        }
        if (mesh.points[v] != start) moved[v] = true;
      }
      const std::size_t before = checks.failing_hexes.size();
      checks = check_faces(mesh);
      if (checks.failing_hexes.size() >= before) break;
    }
  }
  result.failing_after = static_cast<int>(checks.failing_hexes.size());
  result.checks = std::move(checks);
  result.moved_points = static_cast<int>(std::count(moved.begin(), moved.end(), true));
  points = std::move(mesh.points);
  return result;
}

}  // namespace tubemesh
