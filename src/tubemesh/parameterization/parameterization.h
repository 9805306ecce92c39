// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "tubemesh/decomposition/decomposition.h"

namespace tubemesh {

/// \brief User intent for the parameterization: how many quads, never their size in the
/// input's units.
struct ParameterizationOptions {
  int circumferential = 12;  ///< fewest intervals around any contour; the median branch gets this many
  /// Scales the number of intervals in both directions (above the minimum), and so the hex
  /// volume's ring across (HexOptions::radial's default follows the count around).
  double density = 1.0;
  /// Per branch (by BranchId), a further factor on the counts' targets around and so along; empty:
  /// 1 everywhere.  The surface stage raises it on the branches where its fit stays far or folds.
  std::vector<double> branch_density;
  /// Lay the counts out for an O-grid core (a block in every cross-section, cut across at each
  /// junction by a spine its branches share) where the tree allows it; else the paper's fan.
  bool block_core = true;
};

/// \brief One branch cylinder mapped to the unit square, periodic in v.
struct BranchParameterization {
  /// u of the grid's rows along the branch, increasing from 0 (first contour) to 1 (second);
  /// evenly spaced at first, split where the surface fit needs them (refine_rows).
  std::vector<double> rows;
  [[nodiscard]] int u_intervals() const { return static_cast<int>(rows.size()) - 1; }  ///< U
  int v_intervals = 0;                          ///< V: around it, on both contours
  double circumference = 0.0;                   ///< as a tube's: the patch's area over its length along the centerline
  std::vector<int> points;                      ///< local vertex -> DecompositionResult::mesh point
  std::vector<std::array<int, 3>> triangles;    ///< the cylinder in local vertices
  std::vector<double> u;                        ///< per local vertex: 0 on the first contour, 1 on the second
  std::vector<std::array<double, 3>> corner_v;  ///< per triangle corner, the seam's jump of 1 applied
  /// Per contour, the grid points v = j / V (j = 0..V-1) as ids into
  /// ParameterizationResult::contour_points; shared with the patches across the contour.
  std::array<std::vector<int>, 2> contour_grid;
  std::vector<int> seam;  ///< local vertices from the first contour to the second
  int clamped_weights = 0;
  /// The O-grid core's block: grid index j of its first corner on every ring, and its first
  /// side's count (the second's is V / 2 minus that); at a junction the first side runs along the
  /// spine.  0 sides: a fan core.
  int block_corner = 0;
  int block_side = 0;
  int twist = 0;  ///< intervals the second contour's grid was turned by to align the block's corners
};

struct ParameterizationResult {
  std::vector<Vec3> contour_points;              ///< the contours' grid points, each once
  std::vector<BranchParameterization> branches;  ///< indexed by BranchId
  double median_circumference = 0.0;             ///< the median branch's circumference as a tube (area / length)
  double element_size = 0.0;           ///< target quad edge length (median_circumference / circumferential / density)
  std::vector<int> segment_intervals;  ///< per distinct contour segment (twins counted once)
  /// Per centerline node, the O-grid core's spine count at a junction of parallel spines (0 at
  /// crossing spines, whose blocks give their halves, and elsewhere); empty when the cores are
  /// fans, `fan_reason` then saying why.
  std::vector<int> spine_intervals;
  /// Where an O-grid core's spines cross inside a junction: its inner nodes (ids from 0), per
  /// triple point (a contour point) the inner node its half-spine hangs on and the half's
  /// intervals, and the pieces of spine between two inner nodes (node, node, intervals).
  int inner_nodes = 0;
  std::map<int, std::array<int, 2>> half_spines;
  std::vector<std::array<int, 3>> inner_pieces;
  std::string fan_reason;
};

/// \brief Paper section 4.3.  Circumferential interval counts per contour segment from the
/// integer program of eq. 2 (equal as seen from both sides, equal sums on both contours of a
/// branch, close to the segment's length over the element size, even around a blind end's cap);
/// the contours' grid points placed by arc length, shared across junctions; then per branch a
/// harmonic u (0 and 1 on the contours) and v (the grid's values on the contours, a jump of 1
/// across a seam found by Dijkstra with the cost of eq. 3).  Grid points sit where the conjugate
/// v (natural boundary conditions) puts them, and the v = 0 points of the two contours lie on one
/// iso-line of it, so the grid does not twist, unless a branch between two junctions must turn to
/// bring its O-grid block's corners together (by the fewest intervals).
/// U = the branch's length along the centerline between its contours over its circumference as
/// a tube (its area over that length) x V, so quads are about square; the element size is the
/// median branch's such circumference over circumferential x density.
/// \throw InvalidInputError for options out of range; NotMeshableError when the interval
/// program is infeasible (naming the branch) or a branch has no room for a seam
[[nodiscard]] ParameterizationResult parameterize(const DecompositionResult& decomposition,
                                                  const ParameterizationOptions& options = {});

}  // namespace tubemesh
