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
  /// Junctions whose volume gets an O-grid core (none: no core constraints).  Every branch's
  /// block is cut at the junction by spines made of spine lengths (at least 1 each): a bifurcation
  /// or a chain of them has parallel spines of one length k; spines that cross inside have a
  /// length per half and per piece between two crossings.  A sheet meets the wall along one
  /// segment that counts the spine lengths it spans, plus 2 m (m >= 1, its rows) when it is
  /// hinged on its spine (its two halves in line); a band between two parallel spines meets it
  /// along two segments of one count (its rows).  A contour's block has the side of its spine's
  /// lengths, close to a quarter of its count around.
  struct Sheet {
    int segment = -1;
    std::vector<int> lengths;  ///< the junction's spine lengths it spans
    bool hinged = true;
  };
  struct CoreJunction {
    int lengths = 1;                         ///< spine lengths
    std::vector<Sheet> sheets;               ///< every segment of the junction but the bands'
    std::vector<std::array<int, 2>> bands;   ///< per band, its two segments
    std::vector<std::vector<int>> contours;  ///< per branch end around it, that contour's segments
    std::vector<std::vector<int>> sides;     ///< per branch end, the lengths of its block's side
  };
  std::vector<CoreJunction> core_junctions;
  /// Per branch between two core junctions, (junction, contour) at either end: the branch's block
  /// is swept from one to the other, so both block sides have one count.
  std::vector<std::array<std::array<int, 2>, 2>> equal_sides;
};

/// \brief The program's solution.
struct IntervalCounts {
  std::vector<int> segments;              ///< per segment
  std::vector<std::vector<int>> lengths;  ///< per core junction, its spine lengths
};

/// \brief Solves the program with GLPK: integer counts, each at least 1, equal sums on both
/// contours of every branch, at least `minimum` around every contour, and as close as possible
/// to the targets (the sum of relative deviations is minimised; the paper minimises the total
/// count within bounds, which ties the result to the bounds' width); with core junctions, their
/// constraints too, a branch's departure from a square block (|4 side - its count|) costing a
/// quarter of a segment's relative deviation.
/// \throw NotMeshableError (stage "parameterization") naming a branch whose constraint makes the
/// program infeasible
[[nodiscard]] IntervalCounts solve_interval_counts(const IntervalProblem& problem);

}  // namespace tubemesh
