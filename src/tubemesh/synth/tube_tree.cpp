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

double polyline_length(const std::vector<Vec3>& polyline) { return arc_lengths(polyline).back(); }

int segments_for_spacing(const std::vector<Vec3>& polyline, double spacing) {
  return std::max(2, static_cast<int>(std::ceil(polyline_length(polyline) / spacing)));
}

}  // namespace

void resample_polyline(const std::vector<Vec3>& polyline, const std::vector<double>& radii, int segments,
                       std::vector<Vec3>& points_out, std::vector<double>& radii_out) {
  const std::vector<double> s = arc_lengths(polyline);
  points_out.clear();
  radii_out.clear();
  std::size_t j = 0;
  for (int i = 0; i <= segments; ++i) {
    const double target = s.back() * i / segments;
    while (j + 2 < s.size() && s[j + 1] < target) ++j;
    const double span = s[j + 1] - s[j];
    const double t = span > 0.0 ? std::clamp((target - s[j]) / span, 0.0, 1.0) : 0.0;
    points_out.push_back((1.0 - t) * polyline[j] + t * polyline[j + 1]);
    radii_out.push_back((1.0 - t) * radii[j] + t * radii[j + 1]);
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
  resample_polyline(fine, fine_radii, segments_for_spacing(fine, 0.25 * std::min(r0, r1)), branch.points,
                    branch.radii);
  return branch;
}

Vec3 end_tangent(const TubeBranch& branch, int key) {
  const auto& p = branch.points;
  if (key == branch.to) return (p[p.size() - 1] - p[p.size() - 2]).normalized();
  return (p[0] - p[1]).normalized();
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
    const double r_min = *std::min_element(branch.radii.begin(), branch.radii.end());
    std::vector<Vec3> points;
    std::vector<double> radii;
    resample_polyline(branch.points, branch.radii, segments_for_spacing(branch.points, 0.5 * r_min), points,
                      radii);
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
