// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/types.h"
#include "tubemesh/quality/face_checks.h"

namespace tubemesh {

/// \brief What mend_solver_faces did.
struct MendedFaces {
  int failing_before = 0;  ///< hexes failing checkMesh (face tets, concave, small determinant), before
  int failing_after = 0;
  int moved_points = 0;
  FaceChecks checks;  ///< of the mesh as it is left (check_faces)
};

/// \brief Moves the inner points (label kInteriorPoint) of the hexes on faces that fail
/// checkMesh's face-tets check, of the concave hexes and of those of small determinant
/// (quality/face_checks.h), each by a pattern search that first lowers the failures around it
/// (concave hexes, failing faces, small determinants), then raises the worst face-tets margin or
/// determinant there, never letting the worst scaled Jacobian around fall
/// below its own or 0.3, whichever is less.  Such faces are warped faces of thin hexes whose
/// centres lie close to them: the wedges around a branch's axis line or a junction's axis point.
/// At most `rounds` sweeps, until no face fails or a sweep mends none.
[[nodiscard]] MendedFaces mend_solver_faces(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                                            const std::vector<int>& point_label, int rounds);

}  // namespace tubemesh
