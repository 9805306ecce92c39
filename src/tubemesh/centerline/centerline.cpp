// SPDX-License-Identifier: GPL-3.0-or-later
// The raw mean-curvature-flow skeleton is close to the medial axis but its graph is wrong on real
// data: end branches are shortened or lost, dead-end twigs sprout in bulges and at junctions, and
// short branches between junctions survive as spurious junction pairs.  We know the vessel ends
// from repair, so the graph is made right here by attaching one end node per vessel end, pruning
// twigs and merging close junctions, keeping the map from every surface vertex to its node.
#include "tubemesh/centerline/centerline.h"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/extract_mean_curvature_flow_skeleton.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <map>
#include <set>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "centerline";

using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Skeletonization = CGAL::Mean_curvature_flow_skeletonization<SurfaceMesh>;

/// The skeleton while it is being corrected; nodes are removed by marking them dead.
struct WorkGraph {
  struct Node {
    Vec3 position;
    std::vector<int> vertices;  // surface vertices mapped to this node
    int vessel_end = -1;        // index into RepairResult::ends, or -1
    bool alive = true;
  };
  std::vector<Node> nodes;
  std::vector<std::set<int>> neighbours;

  int add(const Vec3& position) {
    nodes.push_back({position, {}, -1, true});
    neighbours.emplace_back();
    return static_cast<int>(nodes.size() - 1);
  }
  void connect(int a, int b) {
    if (a == b) return;
    neighbours[a].insert(b);
    neighbours[b].insert(a);
  }
  [[nodiscard]] int degree(int v) const { return static_cast<int>(neighbours[v].size()); }
  /// Moves `from`'s vertices into `into`, joins its other neighbours to `into`, deletes it.
  void absorb(int from, int into) {
    auto& target = nodes[into].vertices;
    target.insert(target.end(), nodes[from].vertices.begin(), nodes[from].vertices.end());
    nodes[from].vertices.clear();
    for (int n : std::vector<int>(neighbours[from].begin(), neighbours[from].end())) {
      neighbours[n].erase(from);
      connect(n, into);
    }
    neighbours[from].clear();
    nodes[from].alive = false;
  }
};

/// The repaired surface with each open end closed by a fan to its centre (the skeleton needs a
/// closed mesh); fan centres get vertex ids past the surface's.
SurfaceMesh closed_surface(const RepairResult& surface) {
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::Vertex_index> v;
  v.reserve(surface.mesh.points.size());
  for (const Vec3& p : surface.mesh.points) v.push_back(mesh.add_vertex({p.x(), p.y(), p.z()}));
  for (const auto& t : surface.mesh.triangles) mesh.add_face(v[t[0]], v[t[1]], v[t[2]]);
  for (const VesselEnd& end : surface.ends) {
    if (end.kind != VesselEnd::Kind::open) continue;
    const auto centre = mesh.add_vertex({end.centre.x(), end.centre.y(), end.centre.z()});
    // The rim runs along boundary half-edges, so the fan runs against it.
    for (std::size_t i = 0; i < end.rim.size(); ++i)
      mesh.add_face(v[end.rim[(i + 1) % end.rim.size()]], v[end.rim[i]], centre);
  }
  return mesh;
}

WorkGraph raw_skeleton(const RepairResult& surface, int& raw_ends) {
  const SurfaceMesh mesh = closed_surface(surface);
  if (!CGAL::is_closed(mesh))
    throw InternalError(kStage, "surface with its open ends fanned is not closed; cannot contract it");
  Skeletonization::Skeleton skeleton;
  CGAL::extract_mean_curvature_flow_skeleton(mesh, skeleton);
  WorkGraph graph;
  const std::size_t surface_vertices = surface.mesh.points.size();
  for (const auto s : CGAL::make_range(vertices(skeleton))) {
    const auto& p = skeleton[s].point;
    const int node = graph.add(Vec3(p.x(), p.y(), p.z()));
    for (const auto v : skeleton[s].vertices)
      if (static_cast<std::size_t>(v) < surface_vertices) graph.nodes[node].vertices.push_back(static_cast<int>(v));
  }
  for (const auto e : CGAL::make_range(edges(skeleton)))
    graph.connect(static_cast<int>(source(e, skeleton)), static_cast<int>(target(e, skeleton)));
  raw_ends = 0;
  for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v) raw_ends += graph.degree(v) == 1;
  if (graph.nodes.size() < 2)
    throw NotMeshableError(kStage,
                           "no tubular structure: the surface contracts to a point (a closed blob, not a tube)");
  return graph;
}

/// Mean distance from a node to its surface vertices; 0 when it has none.
double node_radius(const WorkGraph& graph, const RepairResult& surface, int v) {
  const auto& vertices = graph.nodes[v].vertices;
  if (vertices.empty()) return 0.0;
  double sum = 0.0;
  for (int s : vertices) sum += (surface.mesh.points[s] - graph.nodes[v].position).norm();
  return sum / static_cast<double>(vertices.size());
}

/// One end node per vessel end, at its centre, joined to the nearest skeleton node among those
/// that the end's rim (and cap) vertices map to.
void attach_vessel_ends(WorkGraph& graph, const RepairResult& surface) {
  std::vector<int> node_of_vertex(surface.mesh.points.size(), -1);
  for (int n = 0; n < static_cast<int>(graph.nodes.size()); ++n)
    for (int v : graph.nodes[n].vertices) node_of_vertex[v] = n;
  const int skeleton_nodes = static_cast<int>(graph.nodes.size());
  for (int k = 0; k < static_cast<int>(surface.ends.size()); ++k) {
    const VesselEnd& end = surface.ends[k];
    std::set<int> candidates;
    for (int v : end.rim) candidates.insert(node_of_vertex[v]);
    for (int f : end.cap_triangles)
      for (int v : surface.mesh.triangles[f]) candidates.insert(node_of_vertex[v]);
    candidates.erase(-1);
    int nearest = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int n = 0; n < skeleton_nodes; ++n) {
      if (!candidates.empty() && !candidates.count(n)) continue;
      const double d = (graph.nodes[n].position - end.centre).squaredNorm();
      if (d < best) {
        best = d;
        nearest = n;
      }
    }
    const int node = graph.add(end.centre);
    graph.nodes[node].vessel_end = k;
    // The cap faces and the rim belong to the end: their vertices map to the end node.
    for (int f : end.cap_triangles)
      for (int v : surface.mesh.triangles[f]) graph.nodes[node].vertices.push_back(v);
    graph.connect(node, nearest);
  }
}

/// Nodes from a dead end `leaf` up to (not including) the first node that is a junction or a
/// vessel end; `length` is the twig's length including the last edge.
std::vector<int> twig_from(const WorkGraph& graph, int leaf, int& stop, double& length) {
  std::vector<int> twig{leaf};
  length = 0.0;
  int previous = -1;
  int current = leaf;
  stop = -1;
  while (true) {
    int next = -1;
    for (int n : graph.neighbours[current])
      if (n != previous) next = n;
    if (next < 0) return twig;  // the whole component is this chain
    length += (graph.nodes[next].position - graph.nodes[current].position).norm();
    if (graph.degree(next) >= 3 || graph.nodes[next].vessel_end >= 0 || graph.degree(next) == 1) {
      stop = next;
      return twig;
    }
    twig.push_back(next);
    previous = current;
    current = next;
  }
}

/// Removes, shortest first, the dead ends that are not vessel ends and shorter than
/// `factor` x the radius where they join; the longer ones remain as blind ends.
void prune_twigs(WorkGraph& graph, const RepairResult& surface, double factor) {
  while (true) {
    int best_leaf = -1;
    int best_stop = -1;
    double best_length = std::numeric_limits<double>::infinity();
    for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v) {
      if (!graph.nodes[v].alive || graph.degree(v) != 1 || graph.nodes[v].vessel_end >= 0) continue;
      int stop = -1;
      double length = 0.0;
      (void)twig_from(graph, v, stop, length);
      if (stop < 0 || graph.degree(stop) < 3) continue;  // reaches a vessel end without a junction: keep
      const double radius = std::max(node_radius(graph, surface, stop), 1e-300);
      if (length < factor * radius && length < best_length) {
        best_length = length;
        best_leaf = v;
        best_stop = stop;
      }
    }
    if (best_leaf < 0) return;
    int stop = -1;
    double length = 0.0;
    for (int n : twig_from(graph, best_leaf, stop, length)) graph.absorb(n, best_stop);
  }
}

/// Contracts chains between two junctions shorter than `factor` x the larger junction radius,
/// so two junctions too close to separate become one n-furcation.
void merge_close_junctions(WorkGraph& graph, const RepairResult& surface, double factor) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (int a = 0; a < static_cast<int>(graph.nodes.size()) && !merged; ++a) {
      if (!graph.nodes[a].alive || graph.degree(a) < 3 || graph.nodes[a].vessel_end >= 0) continue;
      for (int first : std::vector<int>(graph.neighbours[a].begin(), graph.neighbours[a].end())) {
        std::vector<int> chain;
        double length = (graph.nodes[first].position - graph.nodes[a].position).norm();
        int previous = a;
        int current = first;
        while (graph.degree(current) == 2 && graph.nodes[current].vessel_end < 0) {
          chain.push_back(current);
          const int next = *graph.neighbours[current].begin() == previous ? *graph.neighbours[current].rbegin()
                                                                          : *graph.neighbours[current].begin();
          length += (graph.nodes[next].position - graph.nodes[current].position).norm();
          previous = current;
          current = next;
        }
        const int b = current;
        if (graph.degree(b) < 3 || graph.nodes[b].vessel_end >= 0) continue;
        const double radius = std::max(node_radius(graph, surface, a), node_radius(graph, surface, b));
        if (length >= factor * radius) continue;
        const Vec3 middle = 0.5 * (graph.nodes[a].position + graph.nodes[b].position);
        for (int n : chain) graph.absorb(n, a);
        if (b != a) graph.absorb(b, a);
        graph.nodes[a].position = middle;
        merged = true;
        break;
      }
    }
  }
}

/// Chains of edges between non-regular nodes, each a branch; a cycle without any non-regular
/// node (a ring) is one branch too.
std::vector<CenterlineBranch> trace_branches(const CenterlineGraph& graph,
                                             const std::vector<std::vector<int>>& adjacent) {
  std::set<std::pair<int, int>> used;
  std::vector<CenterlineBranch> branches;
  auto regular = [&](int v) { return graph.nodes[v].type == NodeType::regular; };
  auto walk = [&](int start, int first) {
    CenterlineBranch branch;
    branch.nodes = {start};
    int previous = start;
    int current = first;
    used.insert({std::min(start, first), std::max(start, first)});
    while (true) {
      branch.nodes.push_back(current);
      if (!regular(current) || current == start) break;
      const int next = adjacent[current][0] == previous ? adjacent[current][1] : adjacent[current][0];
      used.insert({std::min(current, next), std::max(current, next)});
      previous = current;
      current = next;
    }
    branches.push_back(std::move(branch));
  };
  for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v) {
    if (regular(v)) continue;
    for (int n : adjacent[v])
      if (!used.count({std::min(v, n), std::max(v, n)})) walk(v, n);
  }
  for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v)
    for (int n : adjacent[v])
      if (!used.count({std::min(v, n), std::max(v, n)})) walk(v, n);
  for (CenterlineBranch& branch : branches) {
    const auto& nodes = branch.nodes;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Vec3& before = graph.nodes[nodes[i == 0 ? 0 : i - 1]].position;
      const Vec3& after = graph.nodes[nodes[i + 1 == nodes.size() ? i : i + 1]].position;
      branch.tangents.push_back((after - before).normalized());
      if (i > 0) branch.length += (graph.nodes[nodes[i]].position - graph.nodes[nodes[i - 1]].position).norm();
    }
  }
  return branches;
}

/// Compacts the live nodes into the result graph: types, radii, vertex map, branches.
void build_result(const WorkGraph& work, const RepairResult& surface, CenterlineResult& result) {
  std::vector<int> index(work.nodes.size(), -1);
  CenterlineGraph& graph = result.graph;
  for (int v = 0; v < static_cast<int>(work.nodes.size()); ++v) {
    if (!work.nodes[v].alive) continue;
    index[v] = static_cast<int>(graph.nodes.size());
    CenterlineNode node;
    node.position = work.nodes[v].position;
    node.radius = node_radius(work, surface, v);
    const int degree = work.degree(v);
    node.type = work.nodes[v].vessel_end >= 0 ? NodeType::vessel_end
                : degree >= 3                 ? NodeType::junction
                : degree <= 1                 ? NodeType::blind_end
                                              : NodeType::regular;
    graph.nodes.push_back(node);
  }
  std::vector<std::vector<int>> adjacent(graph.nodes.size());
  for (int v = 0; v < static_cast<int>(work.nodes.size()); ++v)
    for (int n : work.neighbours[v])
      if (index[v] >= 0 && index[n] >= 0) adjacent[index[v]].push_back(index[n]);
  result.end_node_of_vessel_end.assign(surface.ends.size(), -1);
  graph.vertex_to_node.assign(surface.mesh.points.size(), -1);
  for (int v = 0; v < static_cast<int>(work.nodes.size()); ++v) {
    if (index[v] < 0) continue;
    if (work.nodes[v].vessel_end >= 0) {
      result.end_node_of_vessel_end[work.nodes[v].vessel_end] = index[v];
      graph.nodes[index[v]].radius = surface.ends[work.nodes[v].vessel_end].radius;
    }
    for (int s : work.nodes[v].vertices) graph.vertex_to_node[s] = index[v];
  }
  for (std::size_t s = 0; s < graph.vertex_to_node.size(); ++s)
    ensure(graph.vertex_to_node[s] >= 0, kStage, "surface vertex " + std::to_string(s) + " maps to no centerline node");
  // Nodes left without vertices (end nodes of open ends) take their neighbours' radius.
  for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v) {
    if (graph.nodes[v].radius > 0.0 || adjacent[v].empty()) continue;
    double sum = 0.0;
    for (int n : adjacent[v]) sum += graph.nodes[n].radius;
    graph.nodes[v].radius = sum / static_cast<double>(adjacent[v].size());
  }
  result.branches = trace_branches(graph, adjacent);
  std::map<std::pair<int, int>, int> branch_of_edge;
  for (int b = 0; b < static_cast<int>(result.branches.size()); ++b) {
    const auto& nodes = result.branches[b].nodes;
    for (std::size_t i = 0; i + 1 < nodes.size(); ++i) {
      graph.edges.push_back({nodes[i], nodes[i + 1]});
      graph.edge_branch.push_back(b);
    }
  }
  for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v)
    if (graph.nodes[v].type == NodeType::junction) ++result.junction_valences[static_cast<int>(adjacent[v].size())];
}

/// Point at arc length `distance` from the start of `nodes` (clamped to the last node).
Vec3 point_along(const CenterlineGraph& graph, const std::vector<int>& nodes, double distance) {
  double walked = 0.0;
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    const Vec3& a = graph.nodes[nodes[i - 1]].position;
    const Vec3& b = graph.nodes[nodes[i]].position;
    const double step = (b - a).norm();
    if (walked + step >= distance && step > 0.0) return a + (distance - walked) / step * (b - a);
    walked += step;
  }
  return graph.nodes[nodes.back()].position;
}

/// Moves each junction to where its branches' axes meet (least squares over the lines through
/// each branch at one to two and a half radii out): the skeleton's own junction sits where the
/// blended surface is widest, downstream of the branch point that the vessels' axes define.
void place_junctions_at_axis_crossings(CenterlineResult& result) {
  CenterlineGraph& graph = result.graph;
  for (int j = 0; j < static_cast<int>(graph.nodes.size()); ++j) {
    if (graph.nodes[j].type != NodeType::junction) continue;
    const double radius = graph.nodes[j].radius;
    Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
    Vec3 rhs = Vec3::Zero();
    int lines = 0;
    for (const CenterlineBranch& branch : result.branches) {
      for (const bool from_front : {true, false}) {
        if ((from_front ? branch.nodes.front() : branch.nodes.back()) != j) continue;
        std::vector<int> nodes = branch.nodes;
        if (!from_front) std::reverse(nodes.begin(), nodes.end());
        if (branch.length < 2.0 * radius) continue;  // too short to have an axis of its own
        const Vec3 near = point_along(graph, nodes, 1.0 * radius);
        const Vec3 far = point_along(graph, nodes, 2.5 * radius);
        if ((near - far).norm() <= 0.0) continue;
        const Vec3 d = (near - far).normalized();
        const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
        normal_matrix += projector;
        rhs += projector * far;
        ++lines;
      }
    }
    if (lines < 2) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normal_matrix);
    if (eigen.eigenvalues().minCoeff() < 0.05 * lines) continue;  // nearly parallel axes: no crossing
    const Vec3 crossing = normal_matrix.ldlt().solve(rhs);
    if ((crossing - graph.nodes[j].position).norm() < 1.5 * radius) graph.nodes[j].position = crossing;
  }
}

}  // namespace

CenterlineResult extract_centerline(const RepairResult& surface, const CenterlineOptions& options) {
  if (surface.ends.empty()) throw NotMeshableError(kStage, "no tubular structure: the surface has no vessel end");
  CenterlineResult result;
  WorkGraph graph = raw_skeleton(surface, result.raw_skeleton_ends);
  attach_vessel_ends(graph, surface);
  prune_twigs(graph, surface, options.twig_length);
  merge_close_junctions(graph, surface, options.junction_merge);
  build_result(graph, surface, result);
  place_junctions_at_axis_crossings(result);
  return result;
}

}  // namespace tubemesh
