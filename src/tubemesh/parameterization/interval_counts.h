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
  /// Junctions whose volume gets an O-grid core (none: no core constraints).  The core's square
  /// block of every branch is cut across at the junction by spines of k intervals, parallel and
  /// all of one count k (a bifurcation has one, a chain of n branch ends n - 2).  A sheet hinged
  /// on one spine meets the wall along one segment of k + 2 m (m >= 1, the rows between the spine
  /// and the block's side); a band between two spines meets it along two segments of one count
  /// (its rows).  k is close to a quarter of every branch's count around.
  struct CoreJunction {
    std::vector<int> segments;               ///< its hinged sheets' segments
    std::vector<std::array<int, 2>> bands;   ///< per band, its two segments
    std::vector<std::vector<int>> contours;  ///< per branch around it, that branch's segments there
  };
  std::vector<CoreJunction> core_junctions;
  /// Pairs of core junctions joined by a branch: the branch's block is swept from one to the
  /// other, so both spines have one count.
  std::vector<std::array<int, 2>> equal_spines;
};

/// \brief The program's solution.
struct IntervalCounts {
  std::vector<int> segments;  ///< per segment
  std::vector<int> spines;    ///< per core junction, its spine's count k
};

/// \brief Solves the program with GLPK: integer counts, each at least 1, equal sums on both
/// contours of every branch, at least `minimum` around every contour, and as close as possible
/// to the targets (the sum of relative deviations is minimised; the paper minimises the total
/// count within bounds, which ties the result to the bounds' width); with core junctions, their
/// constraints too, a branch's departure from a square block (|4 k - its count|) costing a
/// quarter of a segment's relative deviation.
/// \throw NotMeshableError (stage "parameterization") naming a branch whose constraint makes the
/// program infeasible
[[nodiscard]] IntervalCounts solve_interval_counts(const IntervalProblem& problem);

}  // namespace tubemesh
