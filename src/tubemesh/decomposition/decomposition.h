// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/triangle_mesh.h"
#include "tubemesh/repair/repair.h"

namespace tubemesh {

/// \brief User intent for decomposition; lengths are relative to the local radius.
struct DecompositionOptions {
  double junction_reach = 1.0;  ///< the random walk decides this x radius around each junction
  double crease_sigma = 0.05;   ///< random-walk weight exp(-(1 - <N_i, N_j>) / sigma) x mean edge / |e|
  double snap = 0.1;            ///< a cut this close (fraction of the edge) to a vertex uses the vertex
  /// Vessel ends are trimmed at least this x their radius inside their innermost rim point, and
  /// deeper (up to one radius) where the wall there still rolls over into the end: past the lip
  /// that capping and clipping tools leave. Where that would reach a junction on some branch,
  /// every end is trimmed at its rim instead.
  double end_margin = 0.1;
};

/// \brief A piece of a contour along which one neighbouring patch lies.
struct ContourSegment {
  int neighbour = -1;       ///< BranchId across it; -1 on an open end, the branch itself at a cap
  std::vector<int> points;  ///< in loop order, both ends included (shared with the next segments)
  double length = 0.0;
};

enum class ContourKind { junction, vessel_end, blind_cap };

/// \brief One boundary loop of a branch patch.
struct Contour {
  ContourKind kind = ContourKind::junction;
  int node = -1;          ///< centerline node at this end of the branch
  std::vector<int> loop;  ///< points in the patch's boundary order (each once)
  std::vector<ContourSegment> segments;
  double length = 0.0;
  double turning_angle = 0.0;  ///< total turning of the loop in radians (2 pi for a planar circle)
};

/// \brief A branch cut out as a topological cylinder, and at a blind end its disk cap.
struct BranchPatch {
  std::vector<int> triangles;       ///< into DecompositionResult::mesh
  std::vector<int> cap_triangles;   ///< the disk beyond a blind end's plane; empty otherwise
  std::array<Contour, 2> contours;  ///< at the branch's first node, then at its last node
  double area = 0.0;
};

struct DecompositionResult {
  TriangleMesh mesh;                  ///< the trimmed surface with its triangles split along the cuts
  std::vector<int> triangle_branch;   ///< BranchId per triangle
  std::vector<bool> triangle_is_cap;  ///< on a blind end's disk cap
  std::vector<BranchPatch> branches;  ///< indexed by BranchId
  double trimmed_area = 0.0;          ///< area of the trimmed surface
  double removed_area = 0.0;          ///< area cut away at the vessel ends (caps included)
  std::vector<double> end_depths;     ///< per vessel end, how far inside its rim it was cut, x its radius
  CenterlineResult centerline;        ///< the centerline the branches follow (junctions merged, if any)
  int merged_junctions = 0;           ///< branches contracted into their junction (too short to cut)
  int reattached_branches = 0;        ///< side branches moved from a junction onto the branch they open from
};

/// \brief Cuts the surface into one cylinder per branch (paper section 4.2): random walks
/// (Lai et al. 2008) decide the junction regions, triangles split along the label boundaries,
/// vessel ends trimmed by a plane through their end node normal to the centerline (moved inward
/// past the rim by options.end_margin x the end's radius), blind ends cut
/// into a cylinder and a disk cap.
/// A branch between two junctions that does not come out a cylinder makes them one n-furcation
/// (`merge_junctions_along`) and the decomposition is run again.
/// \throw NotMeshableError (stage "decomposition") naming the branch and the junction where it is
/// when a patch is still not a cylinder; InvalidInputError for an end margin outside [0, 1]
[[nodiscard]] DecompositionResult decompose(const RepairResult& surface, const CenterlineResult& centerline,
                                            const DecompositionOptions& options = {});

}  // namespace tubemesh
