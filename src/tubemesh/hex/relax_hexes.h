// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief Moves points inside the volume (label kInteriorPoint) that are corners of a hex whose
/// scaled Jacobian is under `below`, and, when `onto_wall` is given, the wall's points (label 0)
/// of those hexes, each try put back onto the wall by `onto_wall`.  First, around inverted or
/// nearly inverted hexes, each such point moves by a pattern search that lowers the corners'
/// total shortfall below a scaled Jacobian of 0.05 without inverting another hex (untangling).
/// Then each goes to the best of a few tries (toward the mean of its neighbours along the hexes'
/// edges, or a step along an axis) by the worst scaled Jacobian around it, if that is better.
/// Gauss-Seidel, at most `rounds` sweeps each; the two take turns while a hex stays inverted.
/// Where one does, a second attempt from the same points, in which no move makes an edge much
/// shorter than its neighbours, is kept if it leaves fewer (or as many, with a better worst).
/// Vessel ends' disks and rims never move.
/// \return the points moved
int relax_poor_hexes(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                     const std::vector<int>& point_label, double below, int rounds,
                     const std::function<Vec3(const Vec3&)>& onto_wall = {});

}  // namespace tubemesh
