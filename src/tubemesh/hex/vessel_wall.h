// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/hex/hex.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {

/// \brief User intent for the vessel-wall mesh: a solid of `thickness` around the lumen, in
/// `layers` hexes through it.
struct VesselWallOptions {
  double thickness = 0.0;         ///< in the input's units; 0: by `thickness_radius`
  double thickness_radius = 0.0;  ///< x the local radius, instead; both 0: no wall
  int layers = 3;
  [[nodiscard]] bool any() const { return thickness > 0.0 || thickness_radius > 0.0; }
  /// \throw InvalidInputError (stage "wall") for a thickness that is negative or not finite, a
  /// fraction of the radius of 1 or more, both given, or layers outside [1, 64]
  void validate() const;
};

/// The vessel wall's PatchIds: the face against the lumen, the outer face, and 1 + k the ring
/// where vessel end k cuts the wall.
inline constexpr int kWallInner = 0;
inline constexpr int kWallOuter = 1;

struct VesselWallResult {
  HexMesh mesh;       ///< cell data BranchId, ScaledJacobian; point data LumenPointId
  QuadMesh boundary;  ///< cell data PatchId (kWallInner, kWallOuter, 1 + k); its points are the mesh's
  /// Per point of `mesh`, the lumen's point it is (the same position, bit for bit), or -1: the
  /// lumen's wall points come first, in the lumen's order.
  std::vector<int> lumen_point;
  std::vector<int> hex_branch;
  std::vector<int> boundary_patch;
  std::vector<double> scaled_jacobian;
  QualitySummary quality;
  int layers = 0;
  int shared_points = 0;                            ///< the lumen's wall points, each a point of the wall
  double requested_min = 0.0, requested_max = 0.0;  ///< the thickness asked for, absolute
  /// The thickness measured over the one asked for: each outer point's distance to the inner
  /// face over the thickness asked for there.
  double ratio_min = 0.0, ratio_max = 0.0;
  Vec3 worst_ratio_at = Vec3::Zero();
  /// Each inner point's distance to the outer face over the thickness asked for: above 1 where
  /// the wall is concave, as the outer quads' chords there lie farther out than their corners.
  double inner_ratio_min = std::numeric_limits<double>::infinity(), inner_ratio_max = 0.0;
  /// Wall points whose offset shrank so that the wall's hexes keep a scaled Jacobian of 0.3 (in
  /// a crotch tighter than the wall is thick).
  int thinned_points = 0;
  /// Outer points nearer to another part of the lumen than to where they left it: the wall runs
  /// into another vessel there (not counted in the ratios).
  int overlapping_points = 0;
  Vec3 first_overlap_at = Vec3::Zero();
  /// What makes the wall unfit for a solver (inverted hexes; a wall running into another vessel;
  /// a thickness off by more than 2 % away from the thinned points), one sentence each with
  /// counts and the worst place.
  std::vector<std::string> defects;
  std::vector<std::string> warnings;  ///< thinned points, how thin and where
};

/// \brief The wall's patch names by PatchId: "inner", "outer" and "ring_<name>" for each vessel
/// end named `lumen_names[k]` (hex/outputs: patch_names).
[[nodiscard]] std::vector<std::string> wall_patch_names(const std::vector<std::string>& lumen_names);

/// \brief A conforming all-hex mesh of the vessel wall: every wall quad of the lumen (PatchId 0,
/// extensions included) swept outward through `layers` equal hexes to the thickness asked for,
/// along the wall's normal at each point (its wall quads' area vectors, the offset lengthened so
/// that the thickness normal to those quads is the one asked, then corrected by the thickness
/// measured), in the end's plane at the rims so that each ring is flat; thinner where the
/// wall's hexes would fall below a scaled Jacobian of 0.3.  The local radius (for
/// `thickness_radius`) is the centerline's (its nodes' radii, linearly along the edge) nearest
/// a wall point, smoothed over the wall's neighbours.  Each hex takes the branch of the
/// lumen hex under its wall quad.
/// \pre `lumen` is a finished hex mesh (boundary quads outward, PatchIds, ends)
/// \throw InvalidInputError for options out of range; NotMeshableError when the local radius is
/// wanted and the centerline has no edge
[[nodiscard]] VesselWallResult build_vessel_wall(const HexResult& lumen, const CenterlineGraph& centerline,
                                                 const VesselWallOptions& options);

}  // namespace tubemesh
