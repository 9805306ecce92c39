// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/synth/tube_tree.h"

#include <algorithm>
#include <cmath>

#include "tubemesh/core/error.h"
#include "tubemesh/synth/end_cut.h"
#include "tubemesh/synth/implicit_surface.h"

namespace tubemesh::synth::detail {

namespace {

std::vector<double> arc_lengths(const std::vector<Vec3>& polyline) {
  std::vector<double> s(polyline.size(), 0.0);
  for (std::size_t i = 1; i < polyline.size(); ++i) s[i] = s[i - 1] + (polyline[i] - polyline[i - 1]).norm();
  return s;
}

double polyline_length(const std::vector<Vec3>& polyline) {
  return arc_lengths(polyline).back();
}

int segments_for_spacing(const std::vector<Vec3>& polyline, double spacing) {
  return std::max(2, static_cast<int>(std::ceil(polyline_length(polyline) / spacing)));
}

}  // namespace

namespace {

// Point (and radius) at arc length `target` of a polyline with arc lengths `s`.
std::pair<Vec3, double> point_at(const std::vector<Vec3>& polyline, const std::vector<double>& radii,
                                 const std::vector<double>& s, double target, std::size_t& j) {
  while (j + 2 < s.size() && s[j + 1] < target) ++j;
  const double span = s[j + 1] - s[j];
  const double t = span > 0.0 ? std::clamp((target - s[j]) / span, 0.0, 1.0) : 0.0;
  return {(1.0 - t) * polyline[j] + t * polyline[j + 1], (1.0 - t) * radii[j] + t * radii[j + 1]};
}

// Centerline node count along a branch: spacing ~ r / 2 of its thinnest point.
int centerline_segments(const TubeBranch& branch) {
  return segments_for_spacing(branch.points, 0.5 * *std::min_element(branch.radii.begin(), branch.radii.end()));
}

}  // namespace

void resample_polyline(const std::vector<Vec3>& polyline, const std::vector<double>& radii, int segments,
                       std::vector<Vec3>& points_out, std::vector<double>& radii_out) {
  const std::vector<double> s = arc_lengths(polyline);
  points_out.clear();
  radii_out.clear();
  std::size_t j = 0;
  for (int i = 0; i <= segments; ++i) {
    const auto [p, r] = point_at(polyline, radii, s, s.back() * i / segments, j);
    points_out.push_back(p);
    radii_out.push_back(r);
  }
  // Exact end positions: the key nodes are shared with other branches.
  points_out.front() = polyline.front();
  points_out.back() = polyline.back();
}

TubeBranch curve_branch(const std::function<Vec3(double)>& curve, double r0, double r1, int from, int to) {
  // Oversample in t, then resample by arc length so the spacing follows the radius, not the parameter.
  constexpr int kOversample = 2000;
  std::vector<Vec3> fine;
  std::vector<double> fine_radii;
  for (int i = 0; i <= kOversample; ++i) {
    const double t = static_cast<double>(i) / kOversample;
    fine.push_back(curve(t));
    fine_radii.push_back(r0 + t * (r1 - r0));
  }
  TubeBranch branch;
  branch.from = from;
  branch.to = to;
  resample_polyline(fine, fine_radii, segments_for_spacing(fine, 0.25 * std::min(r0, r1)), branch.points, branch.radii);
  return branch;
}

Vec3 end_tangent(const TubeBranch& branch, int key) {
  // Along the centerline's end edge (same arithmetic as resample_polyline), so that the cut plane
  // is exactly normal to the true centerline where it ends.
  const std::vector<double> s = arc_lengths(branch.points);
  const int n = centerline_segments(branch);
  std::size_t j = 0;
  if (key == branch.to) {
    const Vec3 before = point_at(branch.points, branch.radii, s, s.back() * (n - 1) / n, j).first;
    return (branch.points.back() - before).normalized();
  }
  const Vec3 after = point_at(branch.points, branch.radii, s, s.back() * 1 / n, j).first;
  return (branch.points.front() - after).normalized();
}

CenterlineGraph true_centerline(const TubeTree& tree) {
  CenterlineGraph graph;
  for (const KeyNode& key : tree.key_nodes) graph.nodes.push_back({key.position, 0.0, key.type});
  for (int b = 0; b < static_cast<int>(tree.branches.size()); ++b) {
    const TubeBranch& branch = tree.branches[static_cast<std::size_t>(b)];
    // A key node's radius is the largest of its branches' (the parent's at a junction).
    for (auto [key, r] : {std::pair{branch.from, branch.radii.front()}, std::pair{branch.to, branch.radii.back()}}) {
      double& radius = graph.nodes[static_cast<std::size_t>(key)].radius;
      radius = std::max(radius, r);
    }
    std::vector<Vec3> points;
    std::vector<double> radii;
    resample_polyline(branch.points, branch.radii, centerline_segments(branch), points, radii);
    int previous = branch.from;
    for (std::size_t i = 1; i + 1 < points.size(); ++i) {
      graph.nodes.push_back({points[i], radii[i], NodeType::regular});
      const int node = static_cast<int>(graph.nodes.size()) - 1;
      graph.edges.push_back({previous, node});
      graph.edge_branch.push_back(b);
      previous = node;
    }
    graph.edges.push_back({previous, branch.to});
    graph.edge_branch.push_back(b);
  }
  return graph;
}

std::vector<EndPlane> end_planes(const TubeTree& tree) {
  std::vector<EndPlane> planes;
  for (const TubeBranch& branch : tree.branches) {
    for (int key : {branch.from, branch.to}) {
      if (tree.key_nodes[static_cast<std::size_t>(key)].type != NodeType::vessel_end) continue;
      const double radius = key == branch.to ? branch.radii.back() : branch.radii.front();
      planes.push_back({tree.key_nodes[static_cast<std::size_t>(key)].position, end_tangent(branch, key), radius});
    }
  }
  return planes;
}

Example build_example(const TubeTree& tree, const ExampleOptions& options) {
  Example example;
  const TubeField field(tree);
  example.surface = mesh_implicit_surface(field, options.density);
  if (enclosed_volume(example.surface) < 0.0)
    for (auto& t : example.surface.triangles) std::swap(t[1], t[2]);
  const std::vector<EndPlane> planes = end_planes(tree);
  cut_ends(example.surface, planes);
  if (options.capped) cap_ends(example.surface, planes, options.seed);
  example.centerline = true_centerline(tree);
  example.vessel_ends = node_count(example.centerline, NodeType::vessel_end);
  example.blind_ends = node_count(example.centerline, NodeType::blind_end);
  ensure(example.vessel_ends == static_cast<int>(planes.size()), "example", "vessel end count mismatch");
  return example;
}

}  // namespace tubemesh::synth::detail
