// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/parameterization/parameterization.h"

namespace tubemesh {

/// \brief A blind end's disk template in the quad mesh: rings of V points from the branch's
/// contour inwards, then a central n x m grid.
struct CapGrid {
  int branch = -1;
  /// rings[0] is the branch's contour, the last one the central grid's perimeter; ring quad k
  /// between rings r and r + 1 has corners (r, k), (r, k + 1), (r + 1, k + 1), (r + 1, k).
  std::vector<std::vector<int>> rings;
  int first_quad = 0;  ///< the ring quads from here, r V + k, then the n x m central quads
  int n = 0;
  int m = 0;
};

/// \brief The structured quad surface of the whole tree.
struct QuadResult {
  QuadMesh mesh;                  ///< cell data `BranchId`; outward, conforming across junctions
  std::vector<int> quad_branch;   ///< BranchId per quad
  std::vector<bool> quad_on_cap;  ///< on a blind end's disk template
  std::vector<int> quad_row;      ///< per quad its row band i (rows i..i+1 of its branch); -1 on a cap
  /// Per branch its (U + 1) x V grid of mesh points, row i (0 on the first contour) at i * V.
  std::vector<std::vector<int>> grid;
  std::vector<CapGrid> caps;  ///< one per blind end
  int relaxed_points = 0;  ///< grid points moved to unfold or improve poor quads (inner, or along a junction contour)
};

/// \brief How a quad mesh is stitched: edges in one quad (boundary), in more than two
/// (non-manifold), or in two that run it the same way (orientation flipped); open loops.
struct QuadTopology {
  int edges = 0;
  int boundary_edges = 0;
  int non_manifold_edges = 0;
  int misoriented_edges = 0;
  int boundary_loops = 0;
  int unused_points = 0;
};

[[nodiscard]] QuadTopology quad_topology(const QuadMesh& mesh);

/// \brief Paper section 4.4: per branch the grid points (i / U, j / V) located in the
/// parameter triangles and lifted to the surface by their barycentric coordinates (so every
/// point lies on the input surface); the contours' grid points shared across junctions, so the
/// branches' grids join into one conforming mesh.  A blind end's disk cap gets a pole-free
/// template: a central grid of n x m quads (2 (n + m) = V) and rings of V quads, as many as keep
/// them no longer than wide.  Inner grid
/// points next to a quad under 0.3 are then moved within the parameter domain (relax_branch_grid),
/// and junction-contour points at such a quad slide along their contour (counted in relaxed_points).
/// \throw InternalError when a grid point falls in no parameter triangle
[[nodiscard]] QuadResult build_quad_mesh(const DecompositionResult& decomposition,
                                         const ParameterizationResult& parameterization);

}  // namespace tubemesh
