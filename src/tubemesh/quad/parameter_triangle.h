// SPDX-License-Identifier: GPL-3.0-or-later
// A branch's triangles in its (v, u) parameter plane, for locating points there (quad.cpp,
// relax_grid.cpp).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/parameterization/parameterization.h"

namespace tubemesh {

/// \brief Barycentric coordinates of (x, y) in the triangle with 2-D corners `c`; the first is
/// -inf when the triangle is degenerate, so no point is inside it.
[[nodiscard]] inline std::array<double, 3> barycentric(const std::array<std::array<double, 2>, 3>& c, double x,
                                                       double y) {
  const double det = (c[1][0] - c[0][0]) * (c[2][1] - c[0][1]) - (c[2][0] - c[0][0]) * (c[1][1] - c[0][1]);
  if (std::abs(det) < 1e-300) return {-std::numeric_limits<double>::infinity(), 0.0, 0.0};
  const double l1 = ((x - c[0][0]) * (c[2][1] - c[0][1]) - (c[2][0] - c[0][0]) * (y - c[0][1])) / det;
  const double l2 = ((c[1][0] - c[0][0]) * (y - c[0][1]) - (x - c[0][0]) * (c[1][1] - c[0][1])) / det;
  return {1.0 - l1 - l2, l1, l2};
}

/// \brief Triangle `f` of a branch in the (v, u) plane, the seam's jump applied to v.
[[nodiscard]] inline std::array<std::array<double, 2>, 3> parameter_corners(const BranchParameterization& branch,
                                                                            std::size_t f) {
  const auto& t = branch.triangles[f];
  return {{{branch.corner_v[f][0], branch.u[t[0]]},
           {branch.corner_v[f][1], branch.u[t[1]]},
           {branch.corner_v[f][2], branch.u[t[2]]}}};
}

/// \brief Triangle `f` of a branch on the surface.
[[nodiscard]] inline std::array<Vec3, 3> surface_corners(const DecompositionResult& decomposition,
                                                         const BranchParameterization& branch, std::size_t f) {
  const auto& t = branch.triangles[f];
  const auto& p = decomposition.mesh.points;
  return {p[branch.points[t[0]]], p[branch.points[t[1]]], p[branch.points[t[2]]]};
}

}  // namespace tubemesh
