// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/wall_layers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "tubemesh/core/error.h"
#include "tubemesh/quality/face_checks.h"

namespace tubemesh {

namespace {

constexpr const char* kStage = "hex";

// The layers take at most this share of a wall hex's edge; the rest stays one cell.
constexpr double kMostOfTheEdge = 0.8;
// The first layer is at least this many times as thick as its wall quads' warp.
constexpr double kWarpLayers = 1.25;
// A first layer is thickened to at most this many times the request.
constexpr double kMostThickening = 3.0;
// Passes that spread a thickened first layer to the wall points around.
constexpr int kThickeningPasses = 4;
// Thickness is measured along the wall's normal; an edge leaving the wall more obliquely than
// 60 degrees counts as at 60, so that the layers do not run far along it.
constexpr double kLeastCosine = 0.5;

/// Hexes behind a wall hex along which its inner end may move deeper.
constexpr int kChainHexes = 8;

/// Moves `inner`, the inner end of wall point w's edge, to arc length `depth` from w along the
/// chain of edges behind it (`deeper`), at most halfway along the chain; the chain's points
/// beyond it are mapped linearly onto what is left up to the chain's last point, which stays, so
/// that neighbouring chains of one length move alike.
void deepen(std::vector<Vec3>& points, const std::vector<int>& deeper, int w, int inner, double depth) {
  std::vector<int> chain{w, inner};
  std::vector<double> arc{0.0, (points[inner] - points[w]).norm()};
  for (int next = deeper[inner]; next >= 0 && static_cast<int>(chain.size()) <= kChainHexes + 1; next = deeper[next]) {
    if (std::find(chain.begin(), chain.end(), next) != chain.end()) break;
    arc.push_back(arc.back() + (points[next] - points[chain.back()]).norm());
    chain.push_back(next);
  }
  std::vector<Vec3> original;
  for (int v : chain) original.push_back(points[v]);
  const auto at_arc = [&](double s) {
    std::size_t i = 1;
    while (i + 1 < arc.size() && arc[i] < s) ++i;
    const double t = arc[i] > arc[i - 1] ? std::clamp((s - arc[i - 1]) / (arc[i] - arc[i - 1]), 0.0, 1.0) : 0.0;
    return Vec3(original[i - 1] + t * (original[i] - original[i - 1]));
  };
  depth = std::min(depth, 0.5 * arc.back());
  if (depth <= arc[1] || chain.size() < 3) return;
  const double end = arc.back();
  for (std::size_t i = 1; i + 1 < chain.size(); ++i)
    points[chain[i]] = at_arc(depth + (end - depth) * (arc[i] - arc[1]) / (end - arc[1]));
}

// Per face of kHexFaces, the corner opposite each of its four corners (the hex's edges that
// leave that face).
constexpr std::array<std::array<int, 4>, 6> kOpposite = {
    {{4, 7, 6, 5}, {0, 1, 2, 3}, {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 0, 4, 5}, {2, 1, 5, 6}}};

std::array<int, 4> sorted(std::array<int, 4> key) {
  std::sort(key.begin(), key.end());
  return key;
}

/// Area of a quad as the four triangles to its points' mean.
double quad_area(const std::array<Vec3, 4>& p) {
  const Vec3 mean = 0.25 * (p[0] + p[1] + p[2] + p[3]);
  double area = 0.0;
  for (int i = 0; i < 4; ++i) area += 0.5 * (p[i] - mean).cross(p[(i + 1) % 4] - mean).norm();
  return area;
}

/// Volume of a hex bounded by its faces' triangles to their points' means.
double hex_volume(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  Vec3 origin = Vec3::Zero();
  for (int v : hex) origin += points[v] / 8.0;
  double volume = 0.0;
  for (const auto& face : kHexFaces) {
    std::array<Vec3, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = points[hex[face[k]]] - origin;
    const Vec3 mean = 0.25 * (p[0] + p[1] + p[2] + p[3]);
    for (int i = 0; i < 4; ++i) volume += p[i].dot(p[(i + 1) % 4].cross(mean)) / 6.0;
  }
  return volume;
}

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  return values[middle];
}

/// The nearest centerline node's radius, among a branch's nodes off its junctions (whose
/// radius is the junction's inscribed sphere's).
class LocalRadius {
 public:
  explicit LocalRadius(const CenterlineGraph& graph) : graph_(graph) {
    for (std::size_t e = 0; e < graph.edges.size(); ++e) {
      const int b = graph.edge_branch[e];
      if (b < 0) continue;
      if (static_cast<std::size_t>(b) >= nodes_.size()) nodes_.resize(b + 1);
      for (int n : graph.edges[e])
        if (graph.nodes[n].type != NodeType::junction && graph.nodes[n].radius > 0.0) nodes_[b].push_back(n);
    }
    for (auto& list : nodes_) {
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
  }

  /// 0 when the branch has no such node.
  double at(const Vec3& p, int branch) const {
    if (branch < 0 || static_cast<std::size_t>(branch) >= nodes_.size()) return 0.0;
    double best = std::numeric_limits<double>::infinity(), radius = 0.0;
    for (int n : nodes_[branch]) {
      const double d = (graph_.nodes[n].position - p).squaredNorm();
      if (d < best) {
        best = d;
        radius = graph_.nodes[n].radius;
      }
    }
    return radius;
  }

 private:
  const CenterlineGraph& graph_;
  std::vector<std::vector<int>> nodes_;
};

}  // namespace

void check_wall_layer_options(const WallLayerOptions& options) {
  if (options.layers < 0 || options.layers > 100)
    throw InvalidInputError(kStage, "the wall layers must be between 0 and 100, not " + std::to_string(options.layers));
  if (!(options.growth >= 1.0 && options.growth <= 3.0))
    throw InvalidInputError(kStage,
                            "the wall layers' growth must be between 1 and 3, not " + std::to_string(options.growth));
  if (!(options.first_layer >= 0.0) || !std::isfinite(options.first_layer))
    throw InvalidInputError(kStage, "the first wall layer's thickness must be positive and finite, not " +
                                        std::to_string(options.first_layer));
  if (!(options.first_layer_radius >= 0.0 && options.first_layer_radius < 1.0))
    throw InvalidInputError(kStage, "the first wall layer's thickness must be below the local radius, not " +
                                        std::to_string(options.first_layer_radius) + " x it");
  if (options.first_layer > 0.0 && options.first_layer_radius > 0.0)
    throw InvalidInputError(kStage, "the first wall layer's thickness is given both absolutely and by the radius");
}

WallLayersResult add_wall_layers(SubdividedMesh& mesh, const CenterlineGraph& centerline,
                                 const WallLayerOptions& options) {
  check_wall_layer_options(options);
  WallLayersResult result;
  result.layers = options.layers;
  if (options.layers == 0) return result;
  const int N = options.layers;
  const double G = options.growth;
  auto& points = mesh.points;
  auto& hexes = mesh.hexes;
  const std::size_t original_hexes = hexes.size();

  // The wall's quads, found by their sorted corners.
  std::vector<std::pair<std::array<int, 4>, int>> wall_keys;
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q)
    if (mesh.boundary_patch[q] == 0) wall_keys.emplace_back(sorted(mesh.boundary.quads[q]), static_cast<int>(q));
  std::sort(wall_keys.begin(), wall_keys.end());
  auto wall_quad_of = [&](const std::array<int, 4>& key) {
    const auto it = std::lower_bound(wall_keys.begin(), wall_keys.end(), std::pair{key, -1});
    return it != wall_keys.end() && it->first == key ? it->second : -1;
  };

  // Each wall hex's wall face, and every wall point's partner across the hex's edge leaving it.
  std::vector<int> wall_face(original_hexes, -1);
  std::vector<int> quad_hex(mesh.boundary.quads.size(), -1);
  std::vector<int> partner(points.size(), -1);
  std::vector<int> point_branch(points.size(), -1);
  for (std::size_t h = 0; h < original_hexes; ++h)
    for (int f = 0; f < 6; ++f) {
      std::array<int, 4> face;
      for (int k = 0; k < 4; ++k) face[k] = hexes[h][kHexFaces[f][k]];
      const int q = wall_quad_of(sorted(face));
      if (q < 0) continue;
      if (wall_face[h] >= 0)
        throw NotMeshableError(kStage, "wall layers: hex " + std::to_string(h) + " has two faces on the wall, at " +
                                           format_position(points[face[0]]) + "; its sheet cannot be split");
      wall_face[h] = f;
      quad_hex[q] = static_cast<int>(h);
      for (int k = 0; k < 4; ++k) {
        const int w = hexes[h][kHexFaces[f][k]], inner = hexes[h][kOpposite[f][k]];
        if (partner[w] >= 0 && partner[w] != inner)
          throw NotMeshableError(kStage, "wall layers: wall point " + std::to_string(w) + " at " +
                                             format_position(points[w]) + " leaves the wall along two hex edges");
        partner[w] = inner;
        point_branch[w] = mesh.hex_branch[h];
      }
    }
  for (std::size_t q = 0; q < quad_hex.size(); ++q)
    ensure(mesh.boundary_patch[q] != 0 || quad_hex[q] >= 0, kStage,
           "wall layers: wall quad " + std::to_string(q) + " bounds no hex");
  for (int w = 0; w < static_cast<int>(points.size()); ++w)
    if (partner[w] >= 0 && partner[partner[w]] >= 0)
      throw NotMeshableError(kStage, "wall layers: the wall hex at " + format_position(points[w]) +
                                         " reaches the wall again across the vessel; its sheet cannot be split");
  auto leaves_wall = [&](int a, int b) { return partner[a] == b || partner[b] == a; };
  for (std::size_t h = 0; h < original_hexes; ++h)
    for (const auto& [i, j] : kHexEdges) {
      const int a = hexes[h][i], b = hexes[h][j];
      if (!leaves_wall(a, b)) continue;
      bool own = false;
      if (wall_face[h] >= 0)
        for (int k = 0; k < 4; ++k) {
          const int w = hexes[h][kHexFaces[wall_face[h]][k]], inner = hexes[h][kOpposite[wall_face[h]][k]];
          own = own || (a == w && b == inner) || (b == w && a == inner);
        }
      if (!own)
        throw NotMeshableError(kStage, "wall layers: hex " + std::to_string(h) + " at " + format_position(points[a]) +
                                           " holds an edge leaving the wall but is not on the wall there");
    }

  // Where the layers do not fit in a wall hex's edge, its inner end moves deeper along the chain
  // of hex edges behind it (the O-grid ring's radial line), the points behind it spreading out:
  // each point's next point inward, walked through up to kChainHexes hexes behind the wall's.
  std::vector<int> deeper(points.size(), -1);
  {
    // kHexFaces' opposite faces: 0 and 1, 2 and 4, 3 and 5.
    constexpr std::array<int, 6> kOppositeFace = {1, 0, 4, 5, 2, 3};
    const std::vector<int> across = faces_across(hexes, points.size());
    for (std::size_t h = 0; h < original_hexes; ++h) {
      if (wall_face[h] < 0) continue;
      int use = across[6 * h + kOppositeFace[wall_face[h]]];
      for (int step = 0; step < kChainHexes && use >= 0; ++step) {
        const int g = use / 6, f = use % 6;
        if (wall_face[g] >= 0) break;  // across the vessel to the wall: nothing to move there
        for (int k = 0; k < 4; ++k) {
          const int v = hexes[g][kHexFaces[f][k]], next = hexes[g][kOpposite[f][k]];
          deeper[v] = deeper[v] == -1 || deeper[v] == next ? next : -2;  // -2: ambiguous, stays
        }
        use = across[6 * g + kOppositeFace[f]];
      }
    }
  }

  const std::vector<Vec3> normal = wall_normals(mesh);
  // Each wall point's thinnest sound first layer: a solver splits a face between two layer cells
  // along a diagonal (OpenFOAM's face tets), which the face's warp (its diagonals' distance
  // apart) lifts by half of it toward the thinner cell, whose centre is half its thickness away:
  // past a warp of the thickness the split fails.
  std::vector<double> least(points.size(), 0.0);
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q) {
    if (mesh.boundary_patch[q] != 0) continue;
    const auto [a, b, c, d] = mesh.boundary.quads[q];
    const Vec3 across = (points[c] - points[a]).cross(points[d] - points[b]);
    if (!(across.norm() > 0.0)) continue;
    const double warp = std::abs(across.normalized().dot(0.5 * (points[a] + points[c] - points[b] - points[d])));
    for (int v : mesh.boundary.quads[q]) least[v] = std::max(least[v], kWarpLayers * warp);
  }

  // Cumulative thickness of the first k layers in units of the first: 1, 1 + G, ...
  std::vector<double> cumulative(N + 2, 0.0);
  for (int k = 1; k <= N + 1; ++k) cumulative[k] = cumulative[k - 1] + std::pow(G, k - 1);
  const LocalRadius radius(centerline);

  // Per wall point the first layer asked for, and the one built: at least `least`, the
  // thickening spread to the points around so that the layers' faces do not buckle where it
  // starts.
  std::vector<double> requested(points.size(), 0.0), thickness(points.size(), 0.0);
  for (int w = 0; w < static_cast<int>(partner.size()); ++w) {
    if (partner[w] < 0) continue;
    const Vec3 edge = points[partner[w]] - points[w];
    ensure(edge.norm() > 0.0 && std::isfinite(normal[w].squaredNorm()), kStage,
           "wall layers: a degenerate wall hex at " + format_position(points[w]));
    double first = options.first_layer;
    if (first == 0.0 && options.first_layer_radius > 0.0) {
      const double r = radius.at(points[w], point_branch[w]);
      if (!(r > 0.0))
        throw NotMeshableError(kStage, "wall layers: branch " + std::to_string(point_branch[w]) +
                                           " has no centerline node with a radius, for --first-layer as a fraction "
                                           "of it; give the thickness in the input's units instead");
      first = options.first_layer_radius * r;
    }
    // By default the layers and the rest of the hex's edge grow by G throughout.
    if (first == 0.0)
      first = edge.norm() * std::max(edge.normalized().dot(-normal[w]), kLeastCosine) / cumulative[N + 1];
    requested[w] = first;
    thickness[w] = std::clamp(least[w], first, kMostThickening * first);
  }
  {
    std::vector<std::vector<int>> around(points.size());
    for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q)
      if (mesh.boundary_patch[q] == 0)
        for (int j = 0; j < 4; ++j) around[mesh.boundary.quads[q][j]].push_back(mesh.boundary.quads[q][(j + 1) % 4]);
    for (int pass = 0; pass < kThickeningPasses; ++pass) {
      std::vector<double> spread = thickness;
      for (int w = 0; w < static_cast<int>(partner.size()); ++w) {
        if (partner[w] < 0 || around[w].empty()) continue;
        double mean = 0.0;  // of the neighbours' thickening, as a ratio to their requests
        for (int v : around[w]) mean += thickness[v] / requested[v] / static_cast<double>(around[w].size());
        spread[w] = std::clamp(mean * requested[w], thickness[w], kMostThickening * requested[w]);
      }
      thickness = std::move(spread);
    }
  }

  // The layers' points: layer k of wall point w is point first_new[w] + k - 1.
  std::vector<int> first_new(points.size(), -1);
  for (int w = 0; w < static_cast<int>(partner.size()); ++w) {
    if (partner[w] < 0) continue;
    Vec3 edge = points[partner[w]] - points[w];
    double length = edge.norm();
    Vec3 along = edge / length;
    const double cosine = std::max(along.dot(-normal[w]), kLeastCosine);
    if (thickness[w] > 1.01 * requested[w]) ++result.thickened_points;
    double scale = thickness[w] / cosine;  // along the edge, per unit of the first layer
    if (scale * cumulative[N] > kMostOfTheEdge * length && deeper[partner[w]] >= 0) {
      // A hundredth more than needed, so that rounding does not count the point as squeezed.
      const double depth = 1.01 * scale * cumulative[N] / kMostOfTheEdge;
      deepen(points, deeper, w, partner[w], depth);
      ++result.deepened_points;
      edge = points[partner[w]] - points[w];
      length = edge.norm();
      along = edge / length;
    }
    if (scale * cumulative[N] > kMostOfTheEdge * length) {
      scale = kMostOfTheEdge * length / cumulative[N];
      ++result.squeezed_points;
    }
    first_new[w] = static_cast<int>(points.size());
    for (int k = 1; k <= N; ++k) {
      points.push_back(points[w] + scale * cumulative[k] * along);
      mesh.point_label.push_back(mesh.point_label[w] == kRimPoint ? mesh.point_label[partner[w]] : kInteriorPoint);
    }
  }
  // Level k (0 the wall, N + 1 the hex's inner end) of the edge leaving wall point w.
  auto level = [&](int w, int k) { return k == 0 ? w : k == N + 1 ? partner[w] : first_new[w] + k - 1; };

  // Every wall hex becomes N + 1 hexes in the same node order: child k between levels k, k + 1.
  std::vector<int> child_of(original_hexes, -1);  // the index of its child k = 1; k = 0 keeps its own
  for (std::size_t h = 0; h < original_hexes; ++h) {
    const int f = wall_face[h];
    if (f < 0) continue;
    const std::array<int, 8> parent = hexes[h];
    child_of[h] = static_cast<int>(hexes.size());
    for (int k = 0; k <= N; ++k) {
      std::array<int, 8> child = parent;
      for (int j = 0; j < 4; ++j) {
        const int w = parent[kHexFaces[f][j]];
        child[kHexFaces[f][j]] = level(w, k);
        child[kOpposite[f][j]] = level(w, k + 1);
      }
      if (k == 0) {
        hexes[h] = child;
      } else {
        hexes.push_back(child);
        mesh.hex_branch.push_back(mesh.hex_branch[h]);
        if (!mesh.hex_parent.empty()) mesh.hex_parent.push_back(mesh.hex_parent[h]);
      }
    }
    ++result.split_hexes;
  }

  // Boundary quads across the layers (a vessel end's patch at its rim) split into strips.
  const std::size_t original_quads = mesh.boundary.quads.size();
  for (std::size_t q = 0; q < original_quads; ++q) {
    const std::array<int, 4> c = mesh.boundary.quads[q];
    int crossing = 0;
    for (int i = 0; i < 4; ++i) crossing += leaves_wall(c[i], c[(i + 1) % 4]) ? 1 : 0;
    if (crossing == 0) continue;
    int r = -1;  // the quad rotated by r has its edges d0-d1 and d2-d3 leaving the wall
    for (int i = 0; i < 2; ++i)
      if (crossing == 2 && leaves_wall(c[i], c[(i + 1) % 4]) && leaves_wall(c[(i + 2) % 4], c[(i + 3) % 4])) r = i;
    if (r < 0)
      throw NotMeshableError(kStage, "wall layers: boundary quad " + std::to_string(q) + " at " +
                                         format_position(points[c[0]]) + " crosses the wall's sheet unevenly");
    const std::array<int, 4> d = {c[r], c[(r + 1) % 4], c[(r + 2) % 4], c[(r + 3) % 4]};
    const bool outer_first = partner[d[0]] == d[1];  // d0 and d3 on the wall, else d1 and d2
    ensure(outer_first ? partner[d[3]] == d[2] : (partner[d[1]] == d[0] && partner[d[2]] == d[3]), kStage,
           "wall layers: boundary quad " + std::to_string(q) + " leaves the wall in two senses");
    for (int k = 0; k <= N; ++k) {
      const std::array<int, 4> strip =
          outer_first ? std::array{level(d[0], k), level(d[0], k + 1), level(d[3], k + 1), level(d[3], k)}
                      : std::array{level(d[1], k + 1), level(d[1], k), level(d[2], k), level(d[2], k + 1)};
      if (k == 0) {
        mesh.boundary.quads[q] = strip;
      } else {
        mesh.boundary.quads.push_back(strip);
        mesh.boundary_patch.push_back(mesh.boundary_patch[q]);
      }
    }
  }

  // What the measurement needs of every wall quad.
  for (std::size_t q = 0; q < original_quads; ++q) {
    if (mesh.boundary_patch[q] != 0) continue;
    const int h = quad_hex[q];
    LayeredQuad quad;
    quad.first_hex = h;
    quad.second_hex = N >= 2 ? child_of[h] : -1;
    quad.branch = mesh.hex_branch[h];
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 4; ++j) quad.levels[k][j] = level(mesh.boundary.quads[q][j], std::min(k, N + 1));
    for (int w : mesh.boundary.quads[q]) quad.requested += requested[w] / 4.0;
    result.quads.push_back(quad);
  }
  measure_wall_layers(points, hexes, result);
  return result;
}

void measure_wall_layers(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                         WallLayersResult& layers) {
  int branch_count = 0;
  for (const LayeredQuad& quad : layers.quads) branch_count = std::max(branch_count, quad.branch + 1);
  std::vector<std::vector<double>> first(branch_count), ratio(branch_count), growth(branch_count);
  auto area = [&](const std::array<int, 4>& corners) {
    std::array<Vec3, 4> p;
    for (int j = 0; j < 4; ++j) p[j] = points[corners[j]];
    return quad_area(p);
  };
  // Each layer's thickness: its hex's volume over the mean of its two faces' areas.
  layers.wall_quads = static_cast<int>(layers.quads.size());
  layers.within_tenth = 0;
  for (const LayeredQuad& quad : layers.quads) {
    const double t1 = hex_volume(points, hexes[quad.first_hex]) / (0.5 * (area(quad.levels[0]) + area(quad.levels[1])));
    first[quad.branch].push_back(t1);
    ratio[quad.branch].push_back(t1 / quad.requested);
    if (std::abs(t1 / quad.requested - 1.0) <= 0.1) ++layers.within_tenth;
    if (quad.second_hex >= 0) {
      const double t2 =
          hex_volume(points, hexes[quad.second_hex]) / (0.5 * (area(quad.levels[1]) + area(quad.levels[2])));
      growth[quad.branch].push_back(t2 / t1);
    }
  }
  layers.branches.clear();
  for (int b = 0; b < branch_count; ++b) {
    if (first[b].empty()) continue;
    BranchLayers branch;
    branch.branch = b;
    branch.wall_quads = static_cast<int>(first[b].size());
    const auto [first_min, first_max] = std::minmax_element(first[b].begin(), first[b].end());
    const auto [ratio_min, ratio_max] = std::minmax_element(ratio[b].begin(), ratio[b].end());
    branch.first_min = *first_min;
    branch.first_max = *first_max;
    branch.first_median = median_of(first[b]);
    branch.ratio_min = *ratio_min;
    branch.ratio_max = *ratio_max;
    branch.ratio_median = median_of(ratio[b]);
    branch.within_tenth = static_cast<int>(
        std::count_if(ratio[b].begin(), ratio[b].end(), [](double r) { return std::abs(r - 1.0) <= 0.1; }));
    if (!growth[b].empty()) {
      const auto [growth_min, growth_max] = std::minmax_element(growth[b].begin(), growth[b].end());
      branch.growth_min = *growth_min;
      branch.growth_max = *growth_max;
      branch.growth_median = median_of(growth[b]);
    }
    layers.branches.push_back(branch);
  }
}

}  // namespace tubemesh
