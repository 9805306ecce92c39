// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/solid_subdivision.h"
#include "tubemesh/surface/refine_rows.h"

namespace tubemesh {

/// \brief The volume the solid subdivision starts from.
struct InitialVolume {
  CellComplex cells;  ///< the control points first (same indices), then the axis points
  int shell_hexes = 0;
  int prisms = 0;
  int tetrahedra = 0;
  /// Vessel-end patches: patch k >= 1 closes vessel end k - 1 of the repaired surface.
  int end_patches = 0;
};

/// \brief Paper section 4.6: a point on the axis of every circumferential ring of the fitted
/// control mesh (the ring's centroid), one per junction (the centroid of all its contours'
/// points), and under each control quad a column between its two rings' axis points.  Beyond the
/// paper, the column is a hex of a shell (down to the rings shrunk to half about their axis
/// points) and the paper's prism inside it.  Boundary patches: the wall (0, the control quads) and
/// one disk per vessel end (k >= 1, around its ring's centroid); the ends' rims are creases.  A
/// blind end's disk template continues the branch ring by ring; its central grid, whose quads
/// cannot close the axis with prisms, is split into triangles (along each quad's shorter
/// diagonal): a shell prism under each, and a tetrahedron from the core's triangle to the last
/// ring's axis point.
/// \throw NotMeshableError when a branch's two ends meet at one junction with no ring between;
/// InternalError when the surface and the decomposition disagree
[[nodiscard]] InitialVolume initial_volume(const RefinedSurface& surface, const DecompositionResult& decomposition);

}  // namespace tubemesh
