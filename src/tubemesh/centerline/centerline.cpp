// SPDX-License-Identifier: GPL-3.0-or-later
// The raw mean-curvature-flow skeleton is close to the medial axis but its graph is wrong on real
// data: end branches are shortened or lost, dead-end twigs sprout in bulges and at junctions, and
// short branches between junctions survive as spurious junction pairs.  We know the vessel ends
// from repair, so the graph is made right here by attaching one end node per vessel end, pruning
// twigs and merging close junctions, keeping the map from every surface vertex to its node.
#include "tubemesh/centerline/centerline.h"

// Before any CGAL header (it checks): the skeleton's Polyhedron_3 allocates in allocation order.
#include "tubemesh/centerline/allocation_order.h"
// (keep the line above before the CGAL headers)
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/extract_mean_curvature_flow_skeleton.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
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
  {
    // The contraction's internal mesh lives and dies in here (see allocation_order.h).
    const detail::AllocationOrderArena arena(std::size_t{16} << 30);
    CGAL::extract_mean_curvature_flow_skeleton(mesh, skeleton);
  }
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

/// Surface vertex -> the node whose vertex list holds it (the last one listed wins), -1 for none.
std::vector<int> node_of_each_vertex(const WorkGraph& graph, std::size_t vertex_count) {
  std::vector<int> node_of_vertex(vertex_count, -1);
  for (int n = 0; n < static_cast<int>(graph.nodes.size()); ++n)
    if (graph.nodes[n].alive)
      for (int v : graph.nodes[n].vertices) node_of_vertex[v] = n;
  return node_of_vertex;
}

/// Rebuilds every node's vertex list from a vertex -> node map.
void assign_vertices(WorkGraph& graph, const std::vector<int>& node_of_vertex) {
  for (auto& node : graph.nodes) node.vertices.clear();
  for (int v = 0; v < static_cast<int>(node_of_vertex.size()); ++v)
    if (node_of_vertex[v] >= 0) graph.nodes[node_of_vertex[v]].vertices.push_back(v);
}

/// Median length of the skeleton's edges.
double median_edge_length(const WorkGraph& graph) {
  std::vector<double> lengths;
  for (int a = 0; a < static_cast<int>(graph.nodes.size()); ++a)
    for (int b : graph.neighbours[a])
      if (a < b) lengths.push_back((graph.nodes[a].position - graph.nodes[b].position).norm());
  if (lengths.empty()) return 0.0;
  std::nth_element(lengths.begin(), lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2), lengths.end());
  return lengths[lengths.size() / 2];
}

/// Where the skeleton stops short of a vessel end (the flow shortened the end's branch or lost
/// it), the end's edge is long: fills it with nodes at the skeleton's `spacing` and gives each
/// the vertices alongside the edge that are nearer to it than to their own node.
void bridge_to_end(WorkGraph& graph, const RepairResult& surface, int end_node, double spacing,
                   std::vector<int>& node_of_vertex) {
  const int from = *graph.neighbours[end_node].begin();
  const Vec3 a = graph.nodes[from].position;
  const Vec3 edge = graph.nodes[end_node].position - a;
  const int steps = static_cast<int>(std::lround(edge.norm() / spacing));
  if (steps < 2) return;
  graph.neighbours[from].erase(end_node);
  graph.neighbours[end_node].erase(from);
  std::vector<int> chain;
  int previous = from;
  for (int i = 1; i < steps; ++i) {
    chain.push_back(graph.add(a + (static_cast<double>(i) / steps) * edge));
    graph.connect(previous, chain.back());
    previous = chain.back();
  }
  graph.connect(previous, end_node);
  chain.push_back(end_node);
  for (int v = 0; v < static_cast<int>(node_of_vertex.size()); ++v) {
    const Vec3& x = surface.mesh.points[v];
    const double t = (x - a).dot(edge) / edge.squaredNorm();
    if (t <= 0.0 || t > 1.0) continue;
    const int nearest = chain[std::min(static_cast<std::size_t>(t * steps), chain.size() - 1)];
    const int own = node_of_vertex[v];
    if (own < 0 || (graph.nodes[nearest].position - x).squaredNorm() < (graph.nodes[own].position - x).squaredNorm())
      node_of_vertex[v] = nearest;
  }
}

/// One end node per vessel end, at its centre, joined to the nearest skeleton node among those
/// that the end's rim (and cap) vertices map to; a long join is bridged by nodes.
void attach_vessel_ends(WorkGraph& graph, const RepairResult& surface) {
  std::vector<int> node_of_vertex = node_of_each_vertex(graph, surface.mesh.points.size());
  const double spacing = median_edge_length(graph);
  const int skeleton_nodes = static_cast<int>(graph.nodes.size());
  std::vector<int> end_nodes;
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
    graph.connect(node, nearest);
    end_nodes.push_back(node);
  }
  if (spacing > 0.0)
    for (int node : end_nodes) bridge_to_end(graph, surface, node, spacing, node_of_vertex);
  // The cap faces belong to their end: their vertices map to the end node.
  for (int node : end_nodes)
    for (int f : surface.ends[graph.nodes[node].vessel_end].cap_triangles)
      for (int v : surface.mesh.triangles[f]) node_of_vertex[v] = node;
  assign_vertices(graph, node_of_vertex);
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

struct Line {
  Vec3 point;
  Vec3 direction;  // unit
};

/// The least-squares line through `points`: their centroid and principal direction; none when
/// they span no direction.
std::optional<Line> principal_line(const std::vector<Vec3>& points) {
  if (points.size() < 2) return std::nullopt;
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(scatter);
  const Vec3 direction = principal.eigenvectors().col(2);
  if (!direction.allFinite() || principal.eigenvalues()(2) <= 0.0) return std::nullopt;
  return Line{centroid, direction};
}

/// The vessel a twig leaves at `stop`: its radius (the median radius of the nodes one to three
/// stop radii away along the graph, not entering the twig; the stop's own radius overstates it
/// when a dome's vertices map to the stop) and its axis (the principal line of those nodes).
struct Vessel {
  double radius = 0.0;
  Vec3 axis = Vec3::Zero();  // unit, or zero when the nodes give no direction

  /// The distance from the axis (through the node it was found at) of a point `offset` from that node.
  [[nodiscard]] double off_axis(const Vec3& offset) const { return (offset - offset.dot(axis) * axis).norm(); }
};

Vessel vessel_at(const WorkGraph& graph, const RepairResult& surface, int stop, const std::vector<int>& twig) {
  const double stop_radius = node_radius(graph, surface, stop);
  std::map<int, double> distance{{stop, 0.0}};
  for (int n : twig) distance[n] = -1.0;  // never entered
  std::set<std::pair<double, int>> queue{{0.0, stop}};
  std::vector<double> radii;
  std::vector<Vec3> points;
  while (!queue.empty()) {
    const auto [d, v] = *queue.begin();
    queue.erase(queue.begin());
    points.push_back(graph.nodes[v].position);
    if (d >= stop_radius) radii.push_back(node_radius(graph, surface, v));
    for (int n : graph.neighbours[v]) {
      const double through = d + (graph.nodes[n].position - graph.nodes[v].position).norm();
      const auto it = distance.find(n);
      if (through > 3.0 * stop_radius || (it != distance.end() && (it->second < 0.0 || it->second <= through)))
        continue;
      if (it != distance.end()) queue.erase({it->second, n});
      distance[n] = through;
      queue.insert({through, n});
    }
  }
  Vessel vessel;
  vessel.radius = stop_radius;
  if (!radii.empty()) {
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
    vessel.radius = radii[radii.size() / 2];
  }
  if (const auto axis = principal_line(points)) vessel.axis = axis->direction;
  return vessel;
}

/// How far the twig's surface reaches out from the axis of the vessel it leaves, in radii of that
/// vessel: about 1 for a skeleton artefact (its vertices lie on the vessel wall, even when the twig
/// runs along the vessel into the corner of an end), 2 and more for a dome that bulges out.
double protrusion(const WorkGraph& graph, const RepairResult& surface, int stop, const std::vector<int>& twig) {
  const Vessel vessel = vessel_at(graph, surface, stop, twig);
  const Vec3& origin = graph.nodes[stop].position;
  double reach = 0.0;
  for (int n : twig)
    for (int s : graph.nodes[n].vertices) reach = std::max(reach, vessel.off_axis(surface.mesh.points[s] - origin));
  return reach / std::max(vessel.radius, 1e-300);
}

/// Whether dead end `leaf` lies within one and a half radii of a vessel end's centre: a prong of
/// the fork the skeleton makes towards the rim of a flat end, however long.
bool forks_an_end(const WorkGraph& graph, const RepairResult& surface, int leaf) {
  for (const VesselEnd& end : surface.ends)
    if ((graph.nodes[leaf].position - end.centre).norm() < 1.5 * end.radius) return true;
  return false;
}

/// Removes, shortest first, the dead ends that are not vessel ends, are shorter than
/// `options.twig_length` x the radius of the vessel they leave (or fork a vessel end) and do not
/// reach into a dome; the others remain as blind ends.
void prune_twigs(WorkGraph& graph, const RepairResult& surface, const CenterlineOptions& options) {
  std::set<int> kept;  // leaves already found to be blind ends
  while (true) {
    int best_leaf = -1;
    int best_stop = -1;
    double best_length = std::numeric_limits<double>::infinity();
    for (int v = 0; v < static_cast<int>(graph.nodes.size()); ++v) {
      if (!graph.nodes[v].alive || graph.degree(v) != 1 || graph.nodes[v].vessel_end >= 0 || kept.count(v)) continue;
      int stop = -1;
      double length = 0.0;
      const std::vector<int> twig = twig_from(graph, v, stop, length);
      if (stop < 0 || graph.degree(stop) < 3) continue;  // reaches a vessel end without a junction: keep
      // The vessel's radius, not the stop's own (a fork node near a flat cap has few vertices).
      const double radius = std::max(vessel_at(graph, surface, stop, twig).radius, 1e-300);
      if ((length < options.twig_length * radius || forks_an_end(graph, surface, v)) && length < best_length) {
        best_length = length;
        best_leaf = v;
        best_stop = stop;
      }
    }
    if (best_leaf < 0) return;
    int stop = -1;
    double length = 0.0;
    const std::vector<int> twig = twig_from(graph, best_leaf, stop, length);
    if (protrusion(graph, surface, best_stop, twig) >= options.dome_protrusion) {
      kept.insert(best_leaf);
      continue;
    }
    for (int n : twig) graph.absorb(n, best_stop);
  }
}

/// Distance from `p` to the nearest surface vertex (the surfaces are fine enough for this to
/// stand for the distance to the surface).
double clearance(const RepairResult& surface, const Vec3& p) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Vec3& q : surface.mesh.points) nearest = std::min(nearest, (q - p).squaredNorm());
  return std::sqrt(nearest);
}

// Points tried for a missed dome's centre; no candidate node that close to a vessel end's centre
// (in the end's radii), where the cut's rim reaches out of the axis the few nodes there give
// (at 3, a random tree's thin end branch, 3.1 end radii long, got a false dome).
constexpr int kDomeSamples = 16;
constexpr double kDomeClearOfEnd = 4.0;

/// Unit direction from junction `v` along the branch through its neighbour `n`: to the first
/// node at least `length` away, or the branch's last node before another junction or an end.
Vec3 branch_direction(const WorkGraph& graph, int v, int n, double length) {
  int previous = v, at = n;
  while ((graph.nodes[at].position - graph.nodes[v].position).norm() < length && graph.degree(at) == 2) {
    const int next =
        *graph.neighbours[at].begin() == previous ? *graph.neighbours[at].rbegin() : *graph.neighbours[at].begin();
    previous = at;
    at = next;
  }
  return (graph.nodes[at].position - graph.nodes[v].position).normalized();
}

/// The distance of a point `offset` from a junction to the nearest of the rays from it along
/// `directions` (to the junction itself when it lies behind all of them).
double off_rays(const std::vector<Vec3>& directions, const Vec3& offset) {
  double nearest = offset.norm();
  for (const Vec3& d : directions)
    if (const double t = offset.dot(d); t > 0.0) nearest = std::min(nearest, (offset - t * d).norm());
  return nearest;
}

/// A new leaf of `stop` for a dome's vertices, where the dome is widest on the way from the stop
/// to their centroid (which lies near the dome's far wall).
void add_dome_leaf(WorkGraph& graph, const RepairResult& surface, int stop, std::vector<int> dome) {
  Vec3 centroid = Vec3::Zero();
  for (int s : dome) centroid += surface.mesh.points[s];
  centroid /= static_cast<double>(dome.size());
  const Vec3 from = graph.nodes[stop].position;
  Vec3 centre = centroid;
  double widest = 0.0;
  for (int i = 0; i <= kDomeSamples; ++i) {
    const Vec3 p = from + (0.3 + 0.7 * i / kDomeSamples) * (centroid - from);
    const double c = clearance(surface, p);
    if (c > widest) widest = c, centre = p;
  }
  const int leaf = graph.add(centre);
  graph.nodes[leaf].vertices = std::move(dome);
  graph.connect(stop, leaf);
}

/// Gives a twig to a sac over a junction that the flow contracted into the junction's node (one
/// tree of the 200 of the sweep, seed 76: its fitted surface folded there): the node's vertices
/// reach `options.dome_protrusion` radii of the vessels around it from the rays along its
/// branches, where a bare junction's stay within 1.8 (every real model; no other tree of the
/// sweep reaches 2.4).  Those beyond twice the radius take the new leaf as their node;
/// extend_into_dome() then keeps it or drops it.
void add_missing_junction_domes(WorkGraph& graph, const RepairResult& surface, const CenterlineOptions& options) {
  const int count = static_cast<int>(graph.nodes.size());
  for (int v = 0; v < count; ++v) {
    if (!graph.nodes[v].alive || graph.degree(v) < 3 || graph.nodes[v].vertices.empty()) continue;
    const double radius = vessel_at(graph, surface, v, {}).radius;
    if (!(radius > 0.0)) continue;
    std::vector<Vec3> directions;
    for (int n : graph.neighbours[v]) directions.push_back(branch_direction(graph, v, n, 2.0 * radius));
    double reach = 0.0;
    std::vector<int> dome, kept;
    for (int s : graph.nodes[v].vertices) {
      const double off = off_rays(directions, surface.mesh.points[s] - graph.nodes[v].position);
      reach = std::max(reach, off / radius);
      (off > 2.0 * radius ? dome : kept).push_back(s);
    }
    if (reach < options.dome_protrusion || dome.empty()) continue;
    graph.nodes[v].vertices = std::move(kept);
    add_dome_leaf(graph, surface, v, std::move(dome));
  }
}

/// Gives a twig to every dome on a vessel's side the skeleton has none for: a sac that the flow
/// contracted into the vessel's own axis, its vertices mapped to the vessel's nodes (half the
/// random trees' side aneurysms).  A node of two neighbours whose vertices reach
/// `options.dome_protrusion` vessel radii from the vessel's axis, or the farthest of a run of such
/// nodes, gets a new leaf (add_dome_leaf), and the run's vertices beyond twice the radius take it
/// as their node; extend_into_dome() then keeps it or drops it.
void add_missing_domes(WorkGraph& graph, const RepairResult& surface, const CenterlineOptions& options) {
  const int count = static_cast<int>(graph.nodes.size());
  std::vector<double> reach(count, 0.0);  // in vessel radii; 0 when not a candidate
  std::vector<Vessel> vessel(count);
  for (int v = 0; v < count; ++v) {
    if (!graph.nodes[v].alive || graph.degree(v) != 2 || graph.nodes[v].vertices.empty()) continue;
    if (std::any_of(surface.ends.begin(), surface.ends.end(), [&](const VesselEnd& end) {
          return (graph.nodes[v].position - end.centre).norm() < kDomeClearOfEnd * end.radius;
        }))
      continue;
    vessel[v] = vessel_at(graph, surface, v, {});
    if (vessel[v].axis.isZero() || !(vessel[v].radius > 0.0)) continue;
    for (int s : graph.nodes[v].vertices)
      reach[v] =
          std::max(reach[v], vessel[v].off_axis(surface.mesh.points[s] - graph.nodes[v].position) / vessel[v].radius);
    if (reach[v] < options.dome_protrusion) reach[v] = 0.0;
  }
  std::vector<bool> done(count, false);
  for (int seed = 0; seed < count; ++seed) {
    if (reach[seed] == 0.0 || done[seed]) continue;
    // The run of candidate nodes joined along the graph, and the one reaching farthest.
    std::vector<int> run{seed};
    done[seed] = true;
    for (std::size_t i = 0; i < run.size(); ++i)
      for (int n : graph.neighbours[run[i]])
        if (n < count && reach[n] > 0.0 && !done[n]) {
          done[n] = true;
          run.push_back(n);
        }
    const int stop = *std::max_element(run.begin(), run.end(), [&](int a, int b) { return reach[a] < reach[b]; });
    const Vessel& at = vessel[stop];
    std::vector<int> dome;
    for (int n : run) {
      std::vector<int> kept;
      for (int s : graph.nodes[n].vertices)
        (at.off_axis(surface.mesh.points[s] - graph.nodes[stop].position) > 2.0 * at.radius ? dome : kept).push_back(s);
      graph.nodes[n].vertices = std::move(kept);
    }
    add_dome_leaf(graph, surface, stop, std::move(dome));
  }
}

/// Carries a blind end on to the centre of its dome: the skeleton stops short of it, where the
/// flow lost its speed.  Walks on along the twig's last direction while the clearance to the surface
/// still grows, stops at its maximum (the last point within 3 % of it, so a stub's hemispherical
/// tip gives the centre of the hemisphere), adds nodes along the way and maps each vertex of the
/// twig to its nearest twig node.  A short twig whose dome centre lies next to its junction is
/// pruned instead.
void extend_into_dome(WorkGraph& graph, const RepairResult& surface, int leaf, const CenterlineOptions& options) {
  int stop = -1;
  double length = 0.0;
  std::vector<int> twig = twig_from(graph, leaf, stop, length);
  if (stop < 0) return;
  const double leaf_clearance = clearance(surface, graph.nodes[leaf].position);
  // The skeleton's spacing, but never finer than 1/50 of the clearance (at most 200 samples).
  const double step = std::max(length / static_cast<double>(twig.size()), 0.02 * leaf_clearance);
  // The direction over the last radius of the twig (or from the stop when the twig is shorter).
  Vec3 back = graph.nodes[stop].position;
  for (int n : twig)
    if ((graph.nodes[n].position - graph.nodes[leaf].position).norm() >= leaf_clearance) {
      back = graph.nodes[n].position;
      break;
    }
  const Vec3 direction = (graph.nodes[leaf].position - back).normalized();
  if (!direction.allFinite() || !(step > 0.0)) return;
  double best = leaf_clearance;
  double best_t = 0.0;
  std::vector<std::pair<double, double>> samples;  // (t, clearance)
  for (double t = step; t <= 4.0 * leaf_clearance; t += step) {
    const double c = clearance(surface, graph.nodes[leaf].position + t * direction);
    if (c < 0.5 * best) break;
    samples.emplace_back(t, c);
    if (c > best) best = c;
  }
  for (const auto& [t, c] : samples)
    if (c >= 0.97 * best) best_t = t;
  // A dome whose centre lies within half its radius of the junction it hangs from is no dome but
  // the junction's own bulge.
  // Nor is one with no wall of its own beyond its centre: a dome's cap reaches about its radius
  // beyond it.  Only a twig as short as a skeleton artefact (in its own radii) is such a bulge: a
  // longer one is a vessel, whatever its end looks like (a flat cap that noise hid from repair
  // has its rim's vertices on other nodes), and pruning it would drop the vessel.
  const Vec3 tip = graph.nodes[leaf].position + best_t * direction;
  double beyond = 0.0;
  for (int n : twig)
    for (int s : graph.nodes[n].vertices) beyond = std::max(beyond, (surface.mesh.points[s] - tip).dot(direction));
  if (graph.degree(stop) >= 3 && length < options.twig_length * best &&
      ((tip - graph.nodes[stop].position).norm() < 0.5 * best || beyond < 0.5 * best)) {
    for (int n : twig) graph.absorb(n, stop);
    return;
  }
  if (best_t < step) return;
  int previous = leaf;
  const Vec3 from = graph.nodes[leaf].position;
  const int added = static_cast<int>(std::ceil(best_t / step));
  for (int i = 1; i <= added; ++i) {
    const int node = graph.add(from + (best_t * i / added) * direction);
    graph.connect(previous, node);
    twig.push_back(node);
    previous = node;
  }
  std::vector<int> vertices;
  for (int n : twig) {
    vertices.insert(vertices.end(), graph.nodes[n].vertices.begin(), graph.nodes[n].vertices.end());
    graph.nodes[n].vertices.clear();
  }
  for (int s : vertices) {
    int nearest = twig.front();
    for (int n : twig)
      if ((graph.nodes[n].position - surface.mesh.points[s]).squaredNorm() <
          (graph.nodes[nearest].position - surface.mesh.points[s]).squaredNorm())
        nearest = n;
    graph.nodes[nearest].vertices.push_back(s);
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

/// The axis of a branch next to the junction its `nodes` start at: the principal line of its nodes
/// between arc lengths `from` and `to`.
std::optional<Line> branch_axis(const CenterlineGraph& graph, const std::vector<int>& nodes, double from, double to) {
  std::vector<Vec3> points;
  double walked = 0.0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (i > 0) walked += (graph.nodes[nodes[i]].position - graph.nodes[nodes[i - 1]].position).norm();
    if (walked >= from && walked <= to) points.push_back(graph.nodes[nodes[i]].position);
  }
  return principal_line(points);
}

/// Branches that start or end at node `j`, each as its node list starting at `j`, with its length.
std::vector<std::pair<std::vector<int>, double>> branches_at(const CenterlineResult& result, int j) {
  std::vector<std::pair<std::vector<int>, double>> found;
  for (const CenterlineBranch& branch : result.branches) {
    if (branch.nodes.front() == j) found.emplace_back(branch.nodes, branch.length);
    if (branch.nodes.back() == j)
      found.emplace_back(std::vector<int>(branch.nodes.rbegin(), branch.nodes.rend()), branch.length);
  }
  return found;
}

/// Moves each junction to where its branches' axes meet (least squares over the lines through
/// each branch from one and a half to three and a half radii out, clear of the junction's blend):
/// the skeleton's own junction sits where the blended surface is widest, downstream of the branch
/// point that the vessels' axes define, and a dome pulls it towards itself.
void place_junctions_at_axis_crossings(CenterlineResult& result) {
  CenterlineGraph& graph = result.graph;
  for (int j = 0; j < static_cast<int>(graph.nodes.size()); ++j) {
    if (graph.nodes[j].type != NodeType::junction) continue;
    const double radius = graph.nodes[j].radius;
    const auto incident = branches_at(result, j);
    // A dome of radius R pulls the skeleton of the vessel it sits on over about R beyond the wall.
    double dome = 0.0;
    for (const auto& [nodes, length] : incident)
      if (graph.nodes[nodes.back()].type == NodeType::blind_end)
        dome = std::max(dome, graph.nodes[nodes.back()].radius);
    const double clear_of_blend = std::max(1.5 * radius, radius + dome);
    Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
    Vec3 rhs = Vec3::Zero();
    int lines = 0;
    for (const auto& [nodes, length] : incident) {
      // A short branch has no axis of its own, except a stub into a dome, whose axis runs from
      // the dome's centre to the vessel it sits on.
      const bool into_dome = graph.nodes[nodes.back()].type == NodeType::blind_end;
      if (length < 2.0 * radius && !into_dome) continue;
      const double from = into_dome ? 0.5 * length : std::min(clear_of_blend, 0.5 * length);
      const std::optional<Line> axis = branch_axis(graph, nodes, from, std::min(from + 2.0 * radius, length));
      if (!axis) continue;
      const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - axis->direction * axis->direction.transpose();
      normal_matrix += projector;
      rhs += projector * axis->point;
      ++lines;
    }
    if (lines < 2) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normal_matrix);
    if (eigen.eigenvalues().minCoeff() < 0.05 * lines) continue;  // nearly parallel axes: no crossing
    const Vec3 crossing = normal_matrix.ldlt().solve(rhs);
    if ((crossing - graph.nodes[j].position).norm() < 1.5 * radius) graph.nodes[j].position = crossing;
  }
}

/// The editable graph of a finished centerline (nodes, edges, vertex lists, vessel ends).
WorkGraph work_graph_of(const CenterlineResult& centerline) {
  const CenterlineGraph& graph = centerline.graph;
  WorkGraph work;
  for (const CenterlineNode& node : graph.nodes) work.add(node.position);
  for (const auto& [p, q] : graph.edges) work.connect(p, q);
  for (int v = 0; v < static_cast<int>(graph.vertex_to_node.size()); ++v)
    work.nodes[graph.vertex_to_node[v]].vertices.push_back(v);
  for (int k = 0; k < static_cast<int>(centerline.end_node_of_vessel_end.size()); ++k)
    work.nodes[centerline.end_node_of_vessel_end[k]].vessel_end = k;
  return work;
}

/// The centerline of an edited graph: branches, radii and tangents recomputed, junctions placed.
CenterlineResult rebuilt(const WorkGraph& work, const RepairResult& surface, const CenterlineResult& original) {
  CenterlineResult result;
  result.raw_skeleton_ends = original.raw_skeleton_ends;
  build_result(work, surface, result);
  place_junctions_at_axis_crossings(result);
  return result;
}

}  // namespace

std::string describe_branch(const CenterlineResult& centerline, int branch) {
  const auto& nodes = centerline.branches.at(static_cast<std::size_t>(branch)).nodes;
  return "branch " + std::to_string(branch) + " (from " +
         format_position(centerline.graph.nodes[nodes.front()].position) + " to " +
         format_position(centerline.graph.nodes[nodes.back()].position) + ")";
}

CenterlineResult extract_centerline(const RepairResult& surface, const CenterlineOptions& options) {
  if (surface.ends.empty()) throw NotMeshableError(kStage, "no tubular structure: the surface has no vessel end");
  CenterlineResult result;
  WorkGraph graph = raw_skeleton(surface, result.raw_skeleton_ends);
  attach_vessel_ends(graph, surface);
  prune_twigs(graph, surface, options);
  add_missing_junction_domes(graph, surface, options);
  add_missing_domes(graph, surface, options);
  const int pruned_nodes = static_cast<int>(graph.nodes.size());  // extensions add leaves: not these again
  for (int v = 0; v < pruned_nodes; ++v)
    if (graph.nodes[v].alive && graph.degree(v) == 1 && graph.nodes[v].vessel_end < 0)
      extend_into_dome(graph, surface, v, options);
  merge_close_junctions(graph, surface, options.junction_merge);
  build_result(graph, surface, result);
  place_junctions_at_axis_crossings(result);
  return result;
}

CenterlineResult merge_junctions_along(const CenterlineResult& centerline, const RepairResult& surface, int branch) {
  const CenterlineGraph& graph = centerline.graph;
  const std::vector<int>& chain = centerline.branches.at(static_cast<std::size_t>(branch)).nodes;
  int a = chain.front();
  int b = chain.back();
  if (graph.nodes[a].type == NodeType::blind_end) std::swap(a, b);
  const bool two_junctions = graph.nodes[b].type == NodeType::junction;
  ensure(a != b && graph.nodes[a].type == NodeType::junction &&
             (two_junctions || graph.nodes[b].type == NodeType::blind_end),
         kStage,
         "branch " + std::to_string(branch) + " joins no junction to a junction or blind end; nothing to merge");
  WorkGraph work = work_graph_of(centerline);
  // Two junctions meet in the middle; a stub into a blind end goes back into its junction.
  const Vec3 merged_at =
      two_junctions ? Vec3(0.5 * (graph.nodes[a].position + graph.nodes[b].position)) : graph.nodes[a].position;
  for (int n : chain)
    if (n != a) work.absorb(n, a);
  work.nodes[a].position = merged_at;
  return rebuilt(work, surface, centerline);
}

CenterlineResult reattach_branch(const CenterlineResult& centerline, const RepairResult& surface, int branch, int onto,
                                 const Vec3& opening) {
  const CenterlineGraph& graph = centerline.graph;
  const auto count = static_cast<int>(centerline.branches.size());
  ensure(branch >= 0 && branch < count && onto >= 0 && onto < count && branch != onto, kStage,
         "cannot hang branch " + std::to_string(branch) + " from branch " + std::to_string(onto) + " of " +
             std::to_string(count));
  std::vector<int> chain = centerline.branches[branch].nodes;
  if (graph.nodes[chain.front()].type != NodeType::junction) std::reverse(chain.begin(), chain.end());
  const std::vector<int>& host = centerline.branches[onto].nodes;
  ensure(graph.nodes[chain.front()].type == NodeType::junction &&
             graph.nodes[chain.back()].type != NodeType::junction && host.size() >= 3,
         kStage,
         "branch " + std::to_string(branch) + " is no leaf, or branch " + std::to_string(onto) +
             " has no inner node to hang it from");
  auto nearest_to_opening = [&](auto first, auto last) {
    return *std::min_element(first, last, [&](int p, int q) {
      return (graph.nodes[p].position - opening).squaredNorm() < (graph.nodes[q].position - opening).squaredNorm();
    });
  };
  // The new junction: the host's inner node nearest the opening.  The leaf now starts at its own
  // node nearest the opening; the part of it from the old junction to there goes into that junction.
  const int junction = nearest_to_opening(host.begin() + 1, host.end() - 1);
  const auto start = std::find(chain.begin(), chain.end(), nearest_to_opening(chain.begin() + 1, chain.end()));
  WorkGraph work = work_graph_of(centerline);
  work.neighbours[*(start - 1)].erase(*start);
  work.neighbours[*start].erase(*(start - 1));
  for (auto it = chain.begin() + 1; it != start; ++it) work.absorb(*it, chain.front());
  work.connect(junction, *start);
  return rebuilt(work, surface, centerline);
}

}  // namespace tubemesh
