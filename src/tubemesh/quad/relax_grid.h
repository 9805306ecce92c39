// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/types.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/parameterization/parameterization.h"

namespace tubemesh {

/// \brief Improves the worst quads of one branch grid: each inner grid point next to a quad with
/// scaled Jacobian under `threshold` moves within the branch's parameter domain (so it stays on
/// the input surface, and the grid keeps its structure) to where the worst of its four quads is
/// best, by a pattern search.  A deep bay in a junction contour (a thin side branch opening out
/// of this one) is where iso-lines alone fold a quad; this unfolds it.  The moves are then
/// spread to the other inner points (harmonic in the grid), so grid lines bend rather than kink.
/// `grid` holds the (U + 1) x V point ids into `points`, row 0 on the first contour.
/// \return the number of points moved
int relax_branch_grid(const DecompositionResult& decomposition, const BranchParameterization& branch,
                      const std::vector<int>& grid, std::vector<Vec3>& points, double threshold);

}  // namespace tubemesh
