// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {

/// \brief How flat caps are recognised; angles in degrees, lengths relative to the cap size.
struct VesselEndOptions {
  double crease_angle = 40.0;       ///< dihedral angle (between normals) that bounds a cap
  double flatness_angle = 30.0;     ///< every cap face normal within this of the cap normal
  double flatness = 0.12;           ///< max distance to the cap plane, x cap diameter
  double max_area_fraction = 0.25;  ///< a cap is a small part of the whole surface
  double rim_turning_angle = 38.5;  ///< mean angle between the cap and the wall just outside it
  double max_elongation = 2.2;      ///< rim perimeter^2 / (4 pi area): 1 for a circle
};

/// \brief A vessel end: an open boundary loop or a flat cap.
struct VesselEnd {
  enum class Kind { open, cap };
  Kind kind = Kind::open;
  Vec3 centre = Vec3::Zero();
  Vec3 normal = Vec3::Zero();  ///< unit, pointing out of the vessel
  double radius = 0.0;         ///< of the disc with the same area
  /// Open ends: the longest of 12 rays in the end's plane, from half a radius behind its centre,
  /// before it meets the wall, in radii: about 1 across a tube, far more for a hole in a wall.
  double wall_reach = 0.0;
  std::vector<int> rim;            ///< vertex loop where the end meets the wall
  std::vector<int> cap_triangles;  ///< triangles of a flat cap (empty for an open end)
};

/// \brief The open boundary loops and flat caps of an oriented, manifold mesh.
/// \pre `mesh` is edge- and vertex-manifold and consistently oriented outward
[[nodiscard]] std::vector<VesselEnd> vessel_ends(const TriangleMesh& mesh, const VesselEndOptions& options = {});

}  // namespace tubemesh
