// SPDX-License-Identifier: GPL-3.0-or-later
// Decomposition in three cuts, each a split of the triangles along a label boundary: first the
// branches (labels from the centerline's vertex map, the junction regions decided by a random
// walk), then the vessel ends (trimmed by a plane), then the blind ends (a plane near the tip
// separates a disk cap).  Each cut keeps the parent triangle of every piece, so labels carry over.
#include "tubemesh/decomposition/decomposition.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numeric>
#include <string>

#include "tubemesh/core/error.h"
#include "tubemesh/decomposition/random_walk.h"
#include "tubemesh/decomposition/split_triangles.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "decomposition";
constexpr int kRemoved = 1;

/// A branch whose patch came out wrong; decompose() may merge its junctions, or hang a side
/// branch from it, and try again.
struct PatchError {
  int branch;
  std::string message;
  int side_branch = -1;         ///< a leaf whose whole opening is a hole in this patch, or -1
  Vec3 opening = Vec3::Zero();  ///< the centre of that hole
};

/// Per node, the branches whose polyline holds it (one for a regular node).
std::vector<std::vector<int>> branches_of_nodes(const CenterlineResult& centerline) {
  std::vector<std::vector<int>> of(centerline.graph.nodes.size());
  for (int b = 0; b < static_cast<int>(centerline.branches.size()); ++b)
    for (int n : centerline.branches[b].nodes)
      if (of[n].empty() || of[n].back() != b) of[n].push_back(b);
  return of;
}

/// Branch label per vertex from the vertex -> node map; -1 in the junction regions: the junction
/// node's vertices and those of the nodes within `reach` x its radius along every branch (at most
/// 40 % of the branch, so each keeps a ring of seeds).
std::vector<int> initial_labels(const CenterlineResult& centerline, double reach) {
  const CenterlineGraph& graph = centerline.graph;
  const auto of = branches_of_nodes(centerline);
  std::vector<bool> undecided(graph.nodes.size(), false);
  for (const CenterlineBranch& branch : centerline.branches) {
    for (const bool from_front : {true, false}) {
      const int end = from_front ? branch.nodes.front() : branch.nodes.back();
      if (graph.nodes[end].type != NodeType::junction) continue;
      undecided[end] = true;
      const double limit = std::min(reach * graph.nodes[end].radius, 0.4 * branch.length);
      double walked = 0.0;
      for (std::size_t i = 1; i + 1 < branch.nodes.size(); ++i) {
        const int n = from_front ? branch.nodes[i] : branch.nodes[branch.nodes.size() - 1 - i];
        const int previous = from_front ? branch.nodes[i - 1] : branch.nodes[branch.nodes.size() - i];
        walked += (graph.nodes[n].position - graph.nodes[previous].position).norm();
        if (walked > limit) break;
        undecided[n] = true;
      }
    }
  }
  std::vector<int> label(graph.vertex_to_node.size(), -1);
  for (std::size_t v = 0; v < label.size(); ++v) {
    const int n = graph.vertex_to_node[v];
    if (!undecided[n] && !of[n].empty()) label[v] = of[n].front();
  }
  return label;
}

/// Frees (-1) every seed vertex outside the largest connected region of its label: a vertex the
/// skeleton mapped to a far node would otherwise seed an island of that label.
void keep_largest_seed_regions(const std::vector<std::vector<int>>& neighbours, std::vector<int>& label) {
  const int n = static_cast<int>(label.size());
  std::vector<int> region(n, -1);
  std::vector<int> region_size;
  std::map<int, int> largest_of_label;  // label -> region
  for (int start = 0; start < n; ++start) {
    if (label[start] < 0 || region[start] >= 0) continue;
    const int id = static_cast<int>(region_size.size());
    region_size.push_back(0);
    std::vector<int> stack{start};
    region[start] = id;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      ++region_size[id];
      for (int w : neighbours[v])
        if (region[w] < 0 && label[w] == label[start]) {
          region[w] = id;
          stack.push_back(w);
        }
    }
    const auto it = largest_of_label.find(label[start]);
    if (it == largest_of_label.end() || region_size[it->second] < region_size[id]) largest_of_label[label[start]] = id;
  }
  for (int v = 0; v < n; ++v)
    if (label[v] >= 0 && largest_of_label[label[v]] != region[v]) label[v] = -1;
}

/// Gives every island of the walk's labels (a connected region without a seed of its own label,
/// which argmax over several likelihoods can leave near a junction) to the label it borders most,
/// so that every branch region is one piece around its seeds.
void absorb_islands(const std::vector<std::vector<int>>& neighbours, const std::vector<int>& seeds,
                    std::vector<int>& label) {
  const int n = static_cast<int>(label.size());
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<bool> seen(n, false);
    for (int start = 0; start < n; ++start) {
      if (seen[start]) continue;
      std::vector<int> region{start};
      seen[start] = true;
      bool seeded = false;
      std::map<int, int> border;  // neighbouring label -> edges to it
      for (std::size_t i = 0; i < region.size(); ++i) {
        const int v = region[i];
        seeded = seeded || seeds[v] == label[start];
        for (int w : neighbours[v]) {
          if (label[w] != label[start]) {
            ++border[label[w]];
          } else if (!seen[w]) {
            seen[w] = true;
            region.push_back(w);
          }
        }
      }
      if (seeded || border.empty()) continue;
      const int into = std::max_element(border.begin(), border.end(), [](const auto& a, const auto& b) {
                         return a.second < b.second;
                       })->first;
      for (int v : region) label[v] = into;
      changed = true;
    }
  }
}

/// Outward unit tangent of the branch at its end node `node`.
Vec3 outward_tangent(const CenterlineResult& centerline, int branch, int node) {
  const CenterlineBranch& b = centerline.branches[branch];
  return node == b.nodes.back() ? b.tangents.back() : Vec3(-b.tangents.front());
}

/// A surface with a branch and a cap flag per triangle.  Its points keep their indices through
/// every cut (cuts only append points), so the vessel ends' rims stay valid; unused points are
/// dropped once at the end.
struct Labelled {
  TriangleMesh mesh;
  std::vector<int> branch;
  std::vector<bool> cap;
};

/// The labels of `split`'s parents carried to its triangles; label kRemoved triangles are dropped
/// (`drop_removed`) or become cap.
Labelled carry(const LabelledSurface& split, const std::vector<int>& branch, const std::vector<bool>& cap,
               bool drop_removed) {
  Labelled out;
  out.mesh.points = split.mesh.points;
  for (int f = 0; f < static_cast<int>(split.mesh.triangles.size()); ++f) {
    const bool removed = split.triangle_label[f] == kRemoved;
    if (drop_removed && removed) continue;
    out.mesh.triangles.push_back(split.mesh.triangles[f]);
    out.branch.push_back(branch[split.parent_triangle[f]]);
    out.cap.push_back(cap[split.parent_triangle[f]] || removed);
  }
  return out;
}

/// Drops the points no triangle uses.
void compact_points(TriangleMesh& mesh) {
  std::vector<int> index(mesh.points.size(), -1);
  std::vector<Vec3> points;
  for (auto& t : mesh.triangles)
    for (int& v : t) {
      if (index[v] < 0) {
        index[v] = static_cast<int>(points.size());
        points.push_back(mesh.points[v]);
      }
      v = index[v];
    }
  mesh.points = std::move(points);
}

std::vector<int> identity(std::size_t n) {
  std::vector<int> ids(n);
  std::iota(ids.begin(), ids.end(), 0);
  return ids;
}

/// A plane cut near one end of a branch: the region beyond it (positive side, reached from
/// `start` through vertices of `branch`'s triangles) gets label 1.
struct PlaneCut {
  Vec3 point;
  Vec3 normal;
  double tolerance;  // a vertex this close to the plane stays (an end cut flat already keeps its rim)
  int branch;
  std::vector<int> start;
  std::string where;   // names the end in errors
  bool blind = false;  // a blind end's cap: a failure is the branch's (its dome is too small)
};

/// A vessel end's cut that reaches the junction region: its branch is too short to trim there.
struct CutReachesJunction : NotMeshableError {
  CutReachesJunction(int cut, const std::string& message) : NotMeshableError(kStage, message), cut(cut) {}
  int cut;  ///< index into the cuts
};

/// Splits along every cut; `drop` removes the far side, otherwise it becomes cap.
Labelled cut_by_planes(const Labelled& in, const std::vector<PlaneCut>& cuts, bool drop, double snap) {
  if (cuts.empty()) return in;  // most trees have no blind end: no split, no copy of the surface
  const int n = static_cast<int>(in.mesh.points.size());
  std::vector<int> label(n, 0);
  std::vector<int> cut_of(n, -1);
  std::vector<bool> in_branch_only(n, true);  // every triangle at the vertex belongs to the cut's branch
  std::vector<int> branch_at(n, -2);
  for (int f = 0; f < static_cast<int>(in.mesh.triangles.size()); ++f)
    for (int v : in.mesh.triangles[f]) {
      if (branch_at[v] == -2) branch_at[v] = in.branch[f];
      if (branch_at[v] != in.branch[f]) in_branch_only[v] = false;
    }
  const auto neighbours = vertex_neighbours(in.mesh.points.size(), in.mesh.triangles);
  for (int c = 0; c < static_cast<int>(cuts.size()); ++c) {
    const PlaneCut& cut = cuts[c];
    auto side = [&](int v) { return (in.mesh.points[v] - cut.point).dot(cut.normal) - cut.tolerance; };
    std::deque<int> queue;
    for (int v : cut.start)
      if (v >= 0 && v < n && side(v) > 0.0 && cut_of[v] < 0) {
        cut_of[v] = c;
        queue.push_back(v);
      }
    while (!queue.empty()) {
      const int v = queue.front();
      queue.pop_front();
      if (!in_branch_only[v] || branch_at[v] != cut.branch) {
        const std::string message = cut.where + ": the cut plane through " + format_position(cut.point) +
                                    " reaches the junction region at " + format_position(in.mesh.points[v]) +
                                    " (the branch is too short to trim)";
        if (cut.blind) throw PatchError{cut.branch, message};
        throw CutReachesJunction(c, message);
      }
      label[v] = kRemoved;
      for (int w : neighbours[v]) {
        if (cut_of[w] >= 0 || side(w) <= 0.0) {
          if (cut_of[w] >= 0 && cut_of[w] != c)
            throw NotMeshableError(
                kStage, cut.where + ": its cut meets another end's cut at " + format_position(in.mesh.points[w]));
          continue;
        }
        cut_of[w] = c;
        queue.push_back(w);
      }
    }
  }
  const EdgeCrossing crossing = [&](int a, int b) {
    const PlaneCut& cut = cuts[cut_of[a] >= 0 ? cut_of[a] : cut_of[b]];
    const double sa = (in.mesh.points[a] - cut.point).dot(cut.normal) - cut.tolerance;
    const double sb = (in.mesh.points[b] - cut.point).dot(cut.normal) - cut.tolerance;
    return sa == sb ? 0.5 : sa / (sa - sb);
  };
  return carry(split_triangles(in.mesh, label, crossing, snap), in.branch, in.cap, drop);
}

/// Direction of the branch over its last `span` of arc length towards its end node `node`: the
/// centerline's own tangent at an end is as noisy as the skeleton there.
Vec3 end_direction(const CenterlineResult& centerline, int branch, int node, double span) {
  std::vector<int> nodes = centerline.branches[branch].nodes;
  if (nodes.back() != node) std::reverse(nodes.begin(), nodes.end());
  const auto& graph = centerline.graph;
  double walked = 0.0;
  std::size_t i = nodes.size() - 1;
  while (i > 0 && walked < span) {
    walked += (graph.nodes[nodes[i]].position - graph.nodes[nodes[i - 1]].position).norm();
    --i;
  }
  const Vec3 chord = graph.nodes[node].position - graph.nodes[nodes[i]].position;
  return chord.norm() > 0.0 ? Vec3(chord.normalized()) : outward_tangent(centerline, branch, node);
}

/// Sine of the steepest tilt of the wall from the cut's normal where the plane through `point`
/// crosses `branch` within `reach` of it (among `near`, the triangles it may cross): 0 where the
/// wall runs along the normal, 1 where it lies in the plane (the rolled lip of a capped or clipped
/// end). Negative when the plane crosses another branch there: it has reached the junction.
double wall_tilt(const Labelled& in, const std::vector<int>& near, int branch, const Vec3& point, const Vec3& normal,
                 double reach) {
  double steepest = 0.0;
  for (int f : near) {
    const auto& t = in.mesh.triangles[f];
    const Vec3 &a = in.mesh.points[t[0]], &b = in.mesh.points[t[1]], &c = in.mesh.points[t[2]];
    const double sa = (a - point).dot(normal), sb = (b - point).dot(normal), sc = (c - point).dot(normal);
    if (std::min({sa, sb, sc}) > 0.0 || std::max({sa, sb, sc}) < 0.0) continue;
    if (((a + b + c) / 3.0 - point).norm() > reach) continue;
    if (in.branch[f] != branch) return -1.0;
    const Vec3 area_normal = (b - a).cross(c - a);
    if (area_normal.norm() > 0.0) steepest = std::max(steepest, std::abs(area_normal.normalized().dot(normal)));
  }
  return steepest;
}

/// Vessel-end cuts: through the end node, normal to the centerline there (or to the end's own
/// plane when that is within 15 degrees of it, so an end cut flat already stays as it is), moved
/// inward far enough that the whole rim lies on or beyond it (the new end is planar), and then
/// `margin` x the end's radius further, or as much further (up to one radius, short of the
/// junction) as it takes to pass a lip: where the wall at the cut tilts more than 40 degrees from
/// the normal, the end's rim hexes would be wedges. `depths` receives each cut's distance inside
/// the rim, x the end's radius.
std::vector<PlaneCut> vessel_end_cuts(const RepairResult& surface, const Labelled& labelled,
                                      const CenterlineResult& centerline, const std::vector<std::vector<int>>& rims,
                                      double margin, std::vector<double>& depths) {
  constexpr double kLipStep = 0.05;  // x radius
  constexpr double kLipDeepest = 1.0;
  const double steepest_tilt = std::sin(40.0 * M_PI / 180.0);
  const auto of = branches_of_nodes(centerline);
  std::vector<PlaneCut> cuts;
  depths.clear();
  for (int k = 0; k < static_cast<int>(surface.ends.size()); ++k) {
    const VesselEnd& end = surface.ends[k];
    const int node = centerline.end_node_of_vessel_end[k];
    PlaneCut cut;
    cut.branch = of[node].front();
    cut.normal = end_direction(centerline, cut.branch, node, 1.5 * end.radius);
    const Vec3 rim_normal = end.normal.dot(cut.normal) < 0.0 ? Vec3(-end.normal) : end.normal;
    if (rim_normal.dot(cut.normal) > std::cos(15.0 * M_PI / 180.0)) cut.normal = rim_normal;
    cut.point = centerline.graph.nodes[node].position;
    double inward = 0.0;
    for (int v : rims[k]) inward = std::max(inward, -(surface.mesh.points[v] - cut.point).dot(cut.normal));
    cut.point -= inward * cut.normal;
    double depth = margin;
    if (margin > 0.0) {
      const double reach = 2.0 * end.radius;
      std::vector<int> near;  // every triangle a cut up to the deepest can cross within reach
      for (std::size_t f = 0; f < labelled.mesh.triangles.size(); ++f) {
        const Vec3 to = labelled.mesh.points[labelled.mesh.triangles[f][0]] - cut.point;
        if (to.norm() <= reach + (kLipDeepest + 1.0) * end.radius) near.push_back(static_cast<int>(f));
      }
      double least_tilt = std::numeric_limits<double>::infinity();
      for (double t = margin; t <= kLipDeepest + 1e-9; t += kLipStep) {
        const double tilt =
            wall_tilt(labelled, near, cut.branch, cut.point - t * end.radius * cut.normal, cut.normal, reach);
        if (tilt < 0.0) break;
        if (tilt < least_tilt) {
          least_tilt = tilt;
          depth = t;
        }
        if (tilt <= steepest_tilt) break;
      }
    }
    cut.point -= depth * end.radius * cut.normal;
    depths.push_back(depth);
    cut.tolerance = 1e-6 * end.radius;
    cut.start = rims[k];
    cut.where = "vessel end " + std::to_string(k) + " at " + format_position(end.centre);
    cuts.push_back(std::move(cut));
  }
  return cuts;
}

/// Blind-end cuts: a plane through the blind end node (the dome's centre), normal to the branch;
/// what lies beyond, around the branch's farthest vertex, is the disk cap.
std::vector<PlaneCut> blind_end_cuts(const Labelled& in, const CenterlineResult& centerline) {
  const auto of = branches_of_nodes(centerline);
  std::vector<PlaneCut> cuts;
  for (int n = 0; n < static_cast<int>(centerline.graph.nodes.size()); ++n) {
    if (centerline.graph.nodes[n].type != NodeType::blind_end) continue;
    PlaneCut cut;
    cut.branch = of[n].front();
    cut.normal = outward_tangent(centerline, cut.branch, n);
    cut.point = centerline.graph.nodes[n].position;
    cut.tolerance = 0.0;
    int farthest = -1;
    double best = 0.0;
    for (int f = 0; f < static_cast<int>(in.mesh.triangles.size()); ++f) {
      if (in.branch[f] != cut.branch) continue;
      for (int v : in.mesh.triangles[f]) {
        const double s = (in.mesh.points[v] - cut.point).dot(cut.normal);
        if (s > best) {
          best = s;
          farthest = v;
        }
      }
    }
    if (farthest < 0)
      throw NotMeshableError(kStage, "blind end at " + format_position(cut.point) +
                                         ": no wall of its branch beyond its centre, so no dome to close it; if the "
                                         "vessel ends in a flat cap there, repair did not find it (uneven or noisy; "
                                         "--stop-after repair lists the caps found in report.json's input.ends)");
    cut.start = {farthest};
    cut.where = "blind end at " + format_position(cut.point);
    cut.blind = true;
    cuts.push_back(std::move(cut));
  }
  return cuts;
}

/// Total turning of a closed polyline, in radians.
double turning_angle(const TriangleMesh& mesh, const std::vector<int>& loop) {
  double total = 0.0;
  const std::size_t n = loop.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 a = mesh.points[loop[i]] - mesh.points[loop[(i + n - 1) % n]];
    const Vec3 b = mesh.points[loop[(i + 1) % n]] - mesh.points[loop[i]];
    if (a.norm() > 0.0 && b.norm() > 0.0) total += std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
  }
  return total;
}

/// The patch of `branch` (its cap or its cylinder), checked for its topology, with its contours.
struct PatchShape {
  int components = 0;
  int euler = 0;
  std::vector<std::vector<int>> loops;            // vertex loops
  std::vector<std::vector<int>> loop_neighbours;  // per loop edge: BranchId across, -1 open, -2 cap
};

PatchShape patch_shape(const Labelled& all, const TriangleAdjacency& adjacency, const std::vector<int>& triangles,
                       int branch, bool cap) {
  PatchShape shape;
  TriangleMesh patch;
  patch.points = all.mesh.points;
  for (int f : triangles) patch.triangles.push_back(all.mesh.triangles[f]);
  const TriangleAdjacency patch_adjacency = triangle_adjacency(patch);
  std::vector<int> component;
  shape.components = triangle_components(patch, patch_adjacency, component);
  std::vector<bool> used(patch.points.size(), false);
  int edges2 = 0;
  std::vector<int> boundary_out(patch.points.size(), 0);
  for (int h = 0; h < static_cast<int>(patch_adjacency.opposite.size()); ++h) {
    for (int v : halfedge_vertices(patch, h)) used[v] = true;
    edges2 += patch_adjacency.opposite[h] >= 0 ? 1 : 2;
    if (patch_adjacency.opposite[h] == TriangleAdjacency::kBoundary) ++boundary_out[halfedge_vertices(patch, h)[0]];
  }
  const int vertices = static_cast<int>(std::count(used.begin(), used.end(), true));
  shape.euler = vertices - edges2 / 2 + static_cast<int>(patch.triangles.size());
  for (std::size_t v = 0; v < boundary_out.size(); ++v)
    if (boundary_out[v] > 1)
      throw PatchError{branch, std::string(cap ? "cap" : "patch") + " of branch " + std::to_string(branch) +
                                   " pinches at " + format_position(patch.points[v]) + " (two boundary loops touch)"};
  shape.loops = boundary_loops(patch, patch_adjacency);
  // Across each boundary edge, the full surface's neighbour triangle says what lies there.
  std::map<std::pair<int, int>, int> neighbour_of_edge;
  for (std::size_t i = 0; i < triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const int h = static_cast<int>(3 * i) + k;
      if (patch_adjacency.opposite[h] != TriangleAdjacency::kBoundary) continue;
      const int full = adjacency.opposite[3 * triangles[i] + k];
      const int across = full < 0 ? -1 : TriangleAdjacency::face(full);
      const auto [a, b] = halfedge_vertices(patch, h);
      neighbour_of_edge[{a, b}] = across < 0 ? -1 : (all.branch[across] == branch ? -2 : all.branch[across]);
    }
  for (const auto& loop : shape.loops) {
    std::vector<int> neighbours;
    for (std::size_t i = 0; i < loop.size(); ++i)
      neighbours.push_back(neighbour_of_edge[{loop[i], loop[(i + 1) % loop.size()]}]);
    shape.loop_neighbours.push_back(std::move(neighbours));
  }
  return shape;
}

/// Splits a loop into runs of edges with the same neighbour.
std::vector<ContourSegment> segments_of(const TriangleMesh& mesh, const std::vector<int>& loop,
                                        const std::vector<int>& neighbours, int branch) {
  const std::size_t n = loop.size();
  std::size_t start = 0;
  while (start < n && neighbours[start] == neighbours[(start + n - 1) % n]) ++start;
  std::vector<ContourSegment> segments;
  if (start == n) start = 0;  // one neighbour all round: a single closed segment
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t e = (start + i) % n;
    if (i == 0 || neighbours[e] != neighbours[(e + n - 1) % n]) {
      segments.emplace_back();
      segments.back().neighbour = neighbours[e] == -2 ? branch : neighbours[e];
      segments.back().points.push_back(loop[e]);
    }
    ContourSegment& s = segments.back();
    s.points.push_back(loop[(e + 1) % n]);
    s.length += (mesh.points[loop[(e + 1) % n]] - mesh.points[loop[e]]).norm();
  }
  return segments;
}

/// A patch with one loop too many whose extra loop borders a single leaf branch all round: that
/// branch opens out of this one, not at the junction the centerline joined it to.
void find_side_branch(const TriangleMesh& mesh, const CenterlineResult& centerline, const PatchShape& shape,
                      PatchError& error) {
  const auto is_junction = [&](int node) { return centerline.graph.nodes[node].type == NodeType::junction; };
  for (std::size_t i = 0; i < shape.loops.size(); ++i) {
    const auto& across = shape.loop_neighbours[i];
    const int side = across.front();
    if (side < 0 || side == error.branch || std::any_of(across.begin(), across.end(), [&](int x) { return x != side; }))
      continue;
    const auto& nodes = centerline.branches[side].nodes;
    if (is_junction(nodes.front()) == is_junction(nodes.back())) continue;  // not a leaf
    Vec3 centre = Vec3::Zero();
    for (int v : shape.loops[i]) centre += mesh.points[v];
    error.side_branch = side;
    error.opening = centre / static_cast<double>(shape.loops[i].size());
    return;
  }
}

/// Builds the patches and contours, and refuses any patch that is not a cylinder (or a disk cap).
void build_patches(const Labelled& all, const CenterlineResult& centerline, DecompositionResult& result) {
  const int branch_count = static_cast<int>(centerline.branches.size());
  const auto of = branches_of_nodes(centerline);
  result.branches.assign(branch_count, {});
  for (int f = 0; f < static_cast<int>(all.mesh.triangles.size()); ++f) {
    BranchPatch& patch = result.branches[all.branch[f]];
    (all.cap[f] ? patch.cap_triangles : patch.triangles).push_back(f);
    const double area = 0.5 * triangle_area_normal(all.mesh, f).norm();
    patch.area += area;
  }
  const TriangleAdjacency adjacency = triangle_adjacency(all.mesh);
  for (int b = 0; b < branch_count; ++b) {
    BranchPatch& patch = result.branches[b];
    const auto& nodes = centerline.branches[b].nodes;
    if (patch.triangles.empty())
      throw PatchError{b, describe_branch(centerline, b) + " got no surface: the random walk gave it away"};
    const PatchShape shape = patch_shape(all, adjacency, patch.triangles, b, false);
    if (shape.components != 1 || shape.euler != 0 || shape.loops.size() != 2) {
      PatchError error{b, describe_branch(centerline, b) + " is not a cylinder: " + std::to_string(shape.components) +
                              " component(s), Euler characteristic " + std::to_string(shape.euler) + ", " +
                              std::to_string(shape.loops.size()) + " boundary loop(s)"};
      if (shape.components == 1 && shape.loops.size() == 3) find_side_branch(all.mesh, centerline, shape, error);
      throw error;
    }
    if (!patch.cap_triangles.empty()) {
      const PatchShape cap = patch_shape(all, adjacency, patch.cap_triangles, b, true);
      if (cap.components != 1 || cap.euler != 1 || cap.loops.size() != 1)
        throw PatchError{b, "cap of " + describe_branch(centerline, b) +
                                " is not a disk: " + std::to_string(cap.components) +
                                " component(s), Euler characteristic " + std::to_string(cap.euler) + ", " +
                                std::to_string(cap.loops.size()) + " boundary loop(s)"};
    }
    std::array<Contour, 2> contours;
    for (std::size_t i = 0; i < 2; ++i) {
      Contour c;
      c.loop = shape.loops[i];
      c.segments = segments_of(all.mesh, c.loop, shape.loop_neighbours[i], b);
      for (const ContourSegment& s : c.segments) c.length += s.length;
      c.turning_angle = turning_angle(all.mesh, c.loop);
      const auto& across = shape.loop_neighbours[i];
      const bool open = std::all_of(across.begin(), across.end(), [](int x) { return x == -1; });
      const bool capped = std::all_of(across.begin(), across.end(), [](int x) { return x == -2; });
      c.kind = open ? ContourKind::vessel_end : capped ? ContourKind::blind_cap : ContourKind::junction;
      if (!open && !capped && std::any_of(across.begin(), across.end(), [](int x) { return x < 0; }))
        throw NotMeshableError(
            kStage, describe_branch(centerline, b) + ": a junction contour meets an end (the branch is too short)");
      contours[i] = std::move(c);
    }
    // Which loop is at the branch's first node: an end's loop at the end node, a junction's loop
    // at the node whose branches lie across it; only where that does not tell (a tube from end
    // to end, a branch between junctions with the same neighbours at both) the one whose
    // centroid is nearer.  (By the centroid alone, gmsh_aorta2's wide, short root took its
    // vessel end for its junction.)
    auto fits = [&](const Contour& contour, int node) {
      const NodeType type = centerline.graph.nodes[node].type;
      if (contour.kind != ContourKind::junction) return type == NodeType::junction ? 0 : 1;
      if (type != NodeType::junction) return 0;
      int across = 0;
      for (const ContourSegment& segment : contour.segments)
        across += std::count(of[node].begin(), of[node].end(), segment.neighbour) > 0 ? 1 : 0;
      return across;
    };
    const int kept = fits(contours[0], nodes.front()) + fits(contours[1], nodes.back());
    const int swapped = fits(contours[1], nodes.front()) + fits(contours[0], nodes.back());
    Vec3 centroid0 = Vec3::Zero();
    for (int v : contours[0].loop) centroid0 += all.mesh.points[v];
    centroid0 /= static_cast<double>(contours[0].loop.size());
    const Vec3& first = centerline.graph.nodes[nodes.front()].position;
    const Vec3& last = centerline.graph.nodes[nodes.back()].position;
    if (swapped > kept || (swapped == kept && (centroid0 - first).squaredNorm() > (centroid0 - last).squaredNorm()))
      std::swap(contours[0], contours[1]);
    contours[0].node = nodes.front();
    contours[1].node = nodes.back();
    patch.contours = std::move(contours);
  }
}

}  // namespace

static DecompositionResult decompose_once(const RepairResult& surface, const CenterlineResult& centerline,
                                          const DecompositionOptions& options) {
  ensure(centerline.graph.vertex_to_node.size() == surface.mesh.points.size(), kStage,
         "the centerline maps " + std::to_string(centerline.graph.vertex_to_node.size()) +
             " vertices, the surface has " + std::to_string(surface.mesh.points.size()));
  // 1. Branches: seeds from the vertex map, junction regions by the random walk.
  std::vector<int> seeds = initial_labels(centerline, options.junction_reach);
  const auto neighbours = vertex_neighbours(surface.mesh.points.size(), surface.mesh.triangles);
  keep_largest_seed_regions(neighbours, seeds);
  RandomWalkLabels walk = random_walk_labels(surface.mesh, seeds, options.crease_sigma);
  absorb_islands(neighbours, seeds, walk.label);
  const EdgeCrossing equal_likelihood = [&](int a, int b) {
    const int la = walk.label[a], lb = walk.label[b];
    const double da = walk.likelihood(a, la) - walk.likelihood(a, lb);
    const double db = walk.likelihood(b, la) - walk.likelihood(b, lb);
    return da == db ? 0.5 : da / (da - db);
  };
  LabelledSurface by_branch = split_triangles(surface.mesh, walk.label, equal_likelihood, options.snap);
  // Snapping can make a region touch itself at a vertex; cut exactly around such vertices.
  std::vector<bool> pinched = pinched_vertices(by_branch);
  pinched.resize(surface.mesh.points.size());  // only input vertices are snap targets
  if (std::find(pinched.begin(), pinched.end(), true) != pinched.end())
    by_branch = split_triangles(surface.mesh, walk.label, equal_likelihood, options.snap, pinched);
  Labelled labelled;
  labelled.mesh = by_branch.mesh;
  labelled.branch = by_branch.triangle_label;
  labelled.cap.assign(labelled.branch.size(), false);

  // 2. Vessel ends: flat caps removed, then every end trimmed flat.
  DecompositionResult result;
  const double before_trim = surface_area(labelled.mesh);
  std::vector<bool> on_cap(surface.mesh.triangles.size(), false);
  std::vector<std::vector<int>> rims;  // the boundary of each end once its cap is gone
  for (const VesselEnd& end : surface.ends) {
    rims.push_back(end.rim);
    for (int f : end.cap_triangles) on_cap[f] = true;
  }
  std::vector<int> drop(labelled.branch.size(), 0);
  for (std::size_t f = 0; f < drop.size(); ++f) drop[f] = on_cap[by_branch.parent_triangle[f]] ? kRemoved : 0;
  labelled = carry({labelled.mesh, drop, identity(drop.size())}, labelled.branch, labelled.cap, true);
  std::vector<PlaneCut> end_cuts =
      vessel_end_cuts(surface, labelled, centerline, rims, options.end_margin, result.end_depths);
  for (;;) {
    try {
      labelled = cut_by_planes(labelled, end_cuts, true, options.snap);
      break;
    } catch (const CutReachesJunction& e) {
      // A branch too short for its end's cut: back to the margin, then to the rim (the error
      // stands if even that reaches the junction). Each end goes back at most twice.
      double& depth = result.end_depths[e.cut];
      if (depth == 0.0) throw;
      const double shallower = depth > options.end_margin ? options.end_margin : 0.0;
      end_cuts[e.cut].point += (depth - shallower) * surface.ends[e.cut].radius * end_cuts[e.cut].normal;
      depth = shallower;
    }
  }

  result.trimmed_area = surface_area(labelled.mesh);
  result.removed_area = before_trim - result.trimmed_area;

  // 3. Blind ends: a disk cap beyond the dome's centre.
  labelled = cut_by_planes(labelled, blind_end_cuts(labelled, centerline), false, options.snap);

  compact_points(labelled.mesh);
  build_patches(labelled, centerline, result);
  result.mesh = std::move(labelled.mesh);
  result.triangle_branch = std::move(labelled.branch);
  result.triangle_is_cap = std::move(labelled.cap);
  return result;
}

DecompositionResult decompose(const RepairResult& surface, const CenterlineResult& centerline,
                              const DecompositionOptions& options) {
  if (!(options.end_margin >= 0.0) || !(options.end_margin <= 1.0))
    throw InvalidInputError(
        kStage, "the end margin must be between 0 and 1 end radius, not " + std::to_string(options.end_margin));
  CenterlineResult current = centerline;
  const int most_reattached = static_cast<int>(centerline.branches.size());
  for (int merged = 0, reattached = 0;;) {
    try {
      DecompositionResult result = decompose_once(surface, current, options);
      result.centerline = std::move(current);
      result.merged_junctions = merged;
      result.reattached_branches = reattached;
      return result;
    } catch (const PatchError& error) {
      // A side branch that opens wholly out of this branch hangs from it, not from the junction.
      // Each such move is bounded (at most one per original branch), so this ends.
      if (error.side_branch >= 0 && reattached < most_reattached) {
        current = reattach_branch(current, surface, error.side_branch, error.branch, error.opening);
        ++reattached;
        continue;
      }
      // A branch between two junctions that will not come out a cylinder is too short to
      // separate them: the two become one n-furcation.  A dome too small to cut apart from its
      // junction goes back into it.  Each merge removes a branch, so this ends.
      const auto& nodes = current.branches[error.branch].nodes;
      const auto& graph = current.graph;
      const NodeType front = graph.nodes[nodes.front()].type, back = graph.nodes[nodes.back()].type;
      const bool contractible =
          nodes.front() != nodes.back() && ((front == NodeType::junction && back == NodeType::junction) ||
                                            (front == NodeType::junction && back == NodeType::blind_end) ||
                                            (front == NodeType::blind_end && back == NodeType::junction));
      if (!contractible)
        throw NotMeshableError(
            kStage,
            error.message + "; near the junction at " +
                format_position(graph.nodes[front == NodeType::junction ? nodes.front() : nodes.back()].position));
      current = merge_junctions_along(current, surface, error.branch);
      ++merged;
    }
  }
}

}  // namespace tubemesh
