// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <functional>
#include <utility>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief A topological cylinder in its own vertex numbering, with Dirichlet data on both
/// boundary loops: u = 0 on the first, 1 on the second; v given at every boundary vertex as seen
/// from the seam's right side: increasing along the loop from near 0 at the seam's end to near 1
/// just before it (v jumps by 1 across the seam).
struct CylinderProblem {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;  ///< consistently oriented
  std::array<std::vector<int>, 2> boundary;   ///< vertices of the first and of the second loop
  std::vector<double> boundary_v;             ///< per vertex; read at boundary vertices only
  int seam_start = -1;                        ///< on the first loop, where v = 0
  int seam_end = -1;                          ///< on the second loop, where v = 0
  /// Natural boundary conditions for v instead (boundary_v unused, v = 0 at the seam's start, u
  /// not solved): then v is the harmonic conjugate of u up to scale, its iso-lines cross u's at
  /// right angles, and its values along the contours say where grid points should go.
  bool natural_v = false;
};

/// \brief Harmonic u and v on a cylinder: u increases from the first loop to the second, v
/// around it, with a jump of exactly 1 across the seam.
struct CylinderMap {
  std::vector<double> u;                        ///< per vertex (with natural_v: only the contours' 0 and 1)
  std::vector<double> v;                        ///< per vertex, as seen from the seam's right side
  std::vector<std::array<double, 3>> corner_v;  ///< per triangle corner, continuous over the triangle
  std::vector<int> seam;                        ///< vertices from seam_start to seam_end
  int clamped_weights = 0;                      ///< negative cotangent weights raised to a small positive
  int flipped_triangles = 0;                    ///< triangles reversed in the (v, u) plane (0 expected)
  int first_flipped = -1;                       ///< the first of them, or -1
};

/// \brief The cotangent weight of every edge (half the sum of the two opposite cotangents),
/// negative ones raised to 1e-3 x the mean magnitude; `clamped` counts those.  Edges are (lower,
/// higher) vertex, sorted.
[[nodiscard]] std::vector<std::pair<std::pair<int, int>, double>> positive_cotangent_weights(
    const std::vector<Vec3>& points, const std::vector<std::array<int, 3>>& triangles, int& clamped);

/// \brief Harmonic map of a topological disk onto the unit disk: `boundary` (a vertex loop in
/// the triangles' orientation) on the unit circle by arc length, counter-clockwise from angle 0 at
/// its first vertex; positive weights make it an embedding (Tutte).  Returns (x, y) per vertex.
[[nodiscard]] std::vector<std::array<double, 2>> harmonic_disk_map(const std::vector<Vec3>& points,
                                                                   const std::vector<std::array<int, 3>>& triangles,
                                                                   const std::vector<int>& boundary);

/// Cost of walking the seam along edge a -> b.
using SeamCost = std::function<double(int a, int b)>;

/// \brief Solves both Dirichlet problems with one factorization of the cotangent Laplacian.
/// Negative cotangent weights (obtuse pairs) are raised to a small positive value so that the
/// discrete maximum principle holds: u is then monotone and (u, v) an embedding of the cylinder
/// into the periodic strip (a Tutte-type map with positive weights).  The seam is the cheapest
/// path under `cost` through inner vertices.
/// \throw NotMeshableError (stage "parameterization") when no seam joins the two loops
[[nodiscard]] CylinderMap harmonic_cylinder_map(const CylinderProblem& problem, const SeamCost& cost);

}  // namespace tubemesh
