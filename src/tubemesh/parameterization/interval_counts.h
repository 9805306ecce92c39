// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <string>
#include <vector>

namespace tubemesh {

/// \brief The small integer program of paper eq. 2: one count of circumferential intervals per
/// contour segment (a segment and its twin across the junction are one variable).
struct IntervalProblem {
  std::vector<double> target;  ///< desired count per segment (its length over the element size)
  std::vector<bool> even;      ///< the count must be even (a blind end's disk template needs it)
  /// Per branch, the segments of its first and of its second contour: their sums must be equal.
  std::vector<std::array<std::vector<int>, 2>> contours;
  std::vector<std::string> where;  ///< per branch, where it is (named when the program is infeasible)
  int minimum = 4;                 ///< fewest intervals around any contour
};

/// \brief Solves the program with GLPK: integer counts, each at least 1, equal sums on both
/// contours of every branch, at least `minimum` around every contour, and as close as possible
/// to the targets (the sum of relative deviations is minimised; the paper minimises the total
/// count within bounds, which ties the result to the bounds' width).
/// \throw NotMeshableError (stage "parameterization") naming a branch whose constraint makes the
/// program infeasible
[[nodiscard]] std::vector<int> solve_interval_counts(const IntervalProblem& problem);

}  // namespace tubemesh
