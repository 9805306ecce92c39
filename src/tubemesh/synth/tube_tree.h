// SPDX-License-Identifier: GPL-3.0-or-later
// Private to synth/: the geometric description every example is built from.
#pragma once

#include <functional>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh::synth::detail {

/// \brief A centerline node that ends or joins branches.
struct KeyNode {
  Vec3 position;
  NodeType type = NodeType::vessel_end;
};

/// \brief One branch: a dense polyline (spacing ~r/4) from key node `from` to key node `to`.
struct TubeBranch {
  std::vector<Vec3> points;   ///< front() at key node `from`, back() at key node `to`
  std::vector<double> radii;  ///< one per point
  int from = -1;
  int to = -1;
  bool in_surface = true;  ///< false for a centerline-only branch (the aneurysm stub)
  /// Branches sharing a group >= 0 are one shape (hard min, no smooth-min bulge where they meet):
  /// a straight vessel split by a side branch.
  int surface_group = -1;
};

/// \brief A saccular bulge, blended with the tubes.
struct Sphere {
  Vec3 centre;
  double radius = 0.0;
};

/// \brief Tubes and spheres whose smooth union is the surface.
struct TubeTree {
  std::vector<KeyNode> key_nodes;
  std::vector<TubeBranch> branches;
  std::vector<Sphere> spheres;
};

/// \brief An open end: the cut plane through the end node, `normal` pointing out of the tube.
struct EndPlane {
  Vec3 centre;
  Vec3 normal;
  double radius = 0.0;
};

/// \brief Branch along `curve(t)`, t in [0, 1], sampled at ~r/4 by arc length; radius linear in t.
TubeBranch curve_branch(const std::function<Vec3(double)>& curve, double r0, double r1, int from, int to);

/// \brief Points of `polyline` (radii alongside) resampled uniformly by arc length into `segments`.
void resample_polyline(const std::vector<Vec3>& polyline, const std::vector<double>& radii, int segments,
                       std::vector<Vec3>& points_out, std::vector<double>& radii_out);

/// \brief Unit tangent at the end of `branch` touching key node `key`, pointing out of the branch.
Vec3 end_tangent(const TubeBranch& branch, int key);

/// \brief The true centerline: key nodes plus nodes every ~r/2 along each branch.
CenterlineGraph true_centerline(const TubeTree& tree);

/// \brief The cut plane of every vessel-end key node.
std::vector<EndPlane> end_planes(const TubeTree& tree);

/// \brief Meshes, cuts and (optionally) caps the tree; the complete example.
Example build_example(const TubeTree& tree, const ExampleOptions& options);

/// \brief A random tree with exactly `options.branches` branches (see ExampleOptions).
TubeTree random_tree(const ExampleOptions& options);

}  // namespace tubemesh::synth::detail
