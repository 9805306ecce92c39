// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/solid_subdivision.h"
#include "tubemesh/surface/refine_rows.h"

namespace tubemesh {

/// The core's rings are the surface's, shrunk to this fraction about their centre.  Between them,
/// the shell's hexes; inside, the O-grid's block or the paper's prisms.  With prisms:  The prisms' triangles make, in
/// every cross-section, an interior point of 3 cells (at most sin 120 = 0.87) per triangle and the axis of V cells;
/// with the prisms only in the core, 14 % of the hexes of two steps touch them instead of 33 %, and the wall gets a
/// layer of hexes with edges normal to it.
inline constexpr double kCoreScale = 0.5;

/// \brief The volume the solid subdivision starts from.
struct InitialVolume {
  CellComplex cells;  ///< the control points first (same indices), then the core's points
  int shell_hexes = 0;
  int core_hexes = 0;  ///< the O-grid core's blocks
  int prisms = 0;
  int tetrahedra = 0;
  /// Vessel-end patches: patch k >= 1 closes vessel end k - 1 of the repaired surface.
  int end_patches = 0;
};

/// \brief The O-grid volume when the parameterization laid one out (every branch has a block):
/// under every control quad `shell_layers` shell hexes down to its ring's core, the ring shrunk to half about
/// its centre and pulled toward the chords between the block's corners; inside every core ring
/// a block of P x Q hexes swept along the branch.  At a bifurcation the three blocks meet on
/// three sheets hinged on one spine through the junction's centre between the contours' triple
/// points; at other junctions the O-grid takes (parameterize), on the sheets between the spines of
/// its layout.  Otherwise (the fan core):
/// paper section 4.6: a point on the axis of every circumferential ring of the fitted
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
[[nodiscard]] InitialVolume initial_volume(const RefinedSurface& surface, const DecompositionResult& decomposition,
                                           int shell_layers = 1);

}  // namespace tubemesh
