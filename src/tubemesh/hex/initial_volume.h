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
  int prisms = 0;
  int tetrahedra = 0;
  /// Per vessel-end patch k >= 1 (at k - 1): the vessel end of the repaired surface it closes.
  std::vector<int> end_of_patch;
};

/// \brief Paper section 4.6: a point on the axis of every circumferential ring of the fitted
/// control mesh (the ring's centroid), one per junction (the centroid of all its contours'
/// points), and a prism per control quad between its two rings' axis points.  Boundary patches:
/// the wall (0, the control quads) and one disk of triangles per vessel end (k >= 1, around its
/// ring's centroid); the ends' rims are creases.  A blind end's disk template continues the
/// branch ring by ring; its central grid, whose quads cannot close the axis with prisms, is split
/// into triangles (along each quad's shorter diagonal) that make tetrahedra with the last ring's
/// axis point.
/// \throw NotMeshableError when a branch's two ends meet at one junction with no ring between;
/// InternalError when the surface and the decomposition disagree
[[nodiscard]] InitialVolume initial_volume(const RefinedSurface& surface, const DecompositionResult& decomposition);

}  // namespace tubemesh
