// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/repair/repair.h"

namespace tubemesh {

/// \brief User intent for centerline extraction; lengths are relative to the local radius.
struct CenterlineOptions {
  double twig_length = 2.5;      ///< a dead end shorter than this x radius is a skeleton artefact
  double junction_merge = 1.0;   ///< junctions closer than this x radius become one n-furcation
  double dome_protrusion = 2.4;  ///< a twig whose surface reaches this x the vessel radius from the
                                 ///< vessel's axis ends in a dome: a blind end, never pruned
};

/// \brief One branch: the chain of nodes between two non-regular nodes.
struct CenterlineBranch {
  std::vector<int> nodes;      ///< in order, from one end or junction to the other
  std::vector<Vec3> tangents;  ///< unit tangent at every node, along the node order
  double length = 0.0;
};

struct CenterlineResult {
  CenterlineGraph graph;                    ///< with `vertex_to_node` covering every vertex of the surface
  std::vector<CenterlineBranch> branches;   ///< indexed by BranchId
  std::vector<int> end_node_of_vessel_end;  ///< node of each vessel end of the repaired surface
  std::map<int, int> junction_valences;     ///< valence -> number of junctions
  int raw_skeleton_ends = 0;                ///< ends of the skeleton before the graph was made right
};

/// \brief "branch B (from (x, y, z) to (x, y, z))": how error messages name a branch.
[[nodiscard]] std::string describe_branch(const CenterlineResult& centerline, int branch);

/// \brief Centerline of a repaired tubular surface: CGAL's mean-curvature-flow skeleton of the
/// surface with its open ends closed, then made right: one end node at the centre of every vessel
/// end (bridged with nodes where the skeleton stops short of it), dead-end twigs pruned, except
/// a long one or one reaching into a dome, which becomes a blind end carried to the dome's centre;
/// junctions closer than their radius merged and placed where the branch axes cross; loops kept.
/// \cite Tagliasacchi et al. 2012, Mean curvature skeletons; Au et al. 2008
/// \pre `surface` comes from repair_surface (one manifold, outward-oriented component)
/// \throw NotMeshableError (stage "centerline") when the surface has no tubular structure
[[nodiscard]] CenterlineResult extract_centerline(const RepairResult& surface, const CenterlineOptions& options = {});

/// \brief The centerline with `branch` contracted into its junction: two different junctions it
/// joins become one n-furcation at its middle (junctions too close to separate, paper 4.2); a stub
/// from a junction to a blind end goes back into the junction (a dome too small to cut apart).
/// Branch ids are renumbered; every vertex of the contracted branch maps to the junction.
/// \throw InternalError when `branch` joins no junction to a junction or blind end
[[nodiscard]] CenterlineResult merge_junctions_along(const CenterlineResult& centerline, const RepairResult& surface,
                                                     int branch);

/// \brief The centerline with the leaf `branch` (a junction to a vessel or blind end) hung from
/// the inner node of branch `onto` nearest `opening` instead of from its junction: for a side
/// branch whose opening on the surface lies wholly on `onto` (a thin side branch the skeleton lost
/// and that was joined to the nearest junction).  `onto` splits there into two branches; the
/// leaf's nodes between its old junction and its own node nearest `opening` go into the junction.
/// \throw InternalError when `branch` is no leaf or `onto` has no inner node
[[nodiscard]] CenterlineResult reattach_branch(const CenterlineResult& centerline, const RepairResult& surface,
                                               int branch, int onto, const Vec3& opening);

}  // namespace tubemesh
