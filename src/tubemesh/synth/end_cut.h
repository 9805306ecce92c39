// SPDX-License-Identifier: GPL-3.0-or-later
// Private to synth/: local plane cuts at vessel ends and flat caps.
#pragma once

#include <vector>

#include "tubemesh/synth/tube_tree.h"

namespace tubemesh::synth::detail {

/// \brief Cuts the closed surface at every end plane and deletes the rounded tip beyond it.
///
/// The cut is local: only the connected part of the surface beyond the plane that holds the tip
/// (within a few radii of the end node) is removed, so a plane that also crosses far-away branches
/// leaves them alone.  Vertices within 15 % of an edge length of the plane are snapped onto it, then
/// triangles crossing the plane are split (new vertices shared across each crossing edge).
/// \throw InternalError when the part beyond a plane is not local to its end
void cut_ends(TriangleMesh& mesh, const std::vector<EndPlane>& planes);

/// \brief Closes each planar end loop by a constrained Delaunay triangulation with interior points
/// (a jittered hexagonal lattice), oriented outward along the plane normal.
/// \throw InternalError when a plane has no planar boundary loop
void cap_ends(TriangleMesh& mesh, const std::vector<EndPlane>& planes, unsigned seed);

}  // namespace tubemesh::synth::detail
