// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/repair/repair.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "repair";
// Crossing triangles at most this many rings of faces apart are a local fold, not two parts of
// the vessel through each other; the far crossings counted up to kMostFarCrossings.
constexpr int kFoldRings = 3;
constexpr std::size_t kMostFarCrossings = 1000;

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

void check_coordinates(const PolygonSoup& soup) {
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    if (!soup.points[i].allFinite())
      throw InvalidInputError(
          kStage, "point " + std::to_string(i) + " has a non-finite coordinate " + format_position(soup.points[i]));
  }
}

void check_extent(const BoundingBox& box) {
  const double diagonal = box.diagonal();
  const double magnitude = std::max(box.min.cwiseAbs().maxCoeff(), box.max.cwiseAbs().maxCoeff());
  if (!(diagonal > 0.0)) throw InvalidInputError(kStage, "all points coincide at " + format_position(box.min));
  // Below this ratio double precision cannot tell the merge tolerance from rounding noise.
  if (diagonal < 1e-9 * magnitude)
    throw InvalidInputError(kStage, "bounding box diagonal " + std::to_string(diagonal) +
                                        " is too small for coordinates of magnitude " + std::to_string(magnitude) +
                                        " (precision lost); translate the model");
}

// A file whose coordinates are stored more coarsely than this fraction of the surface's median
// edge has normals and cut planes made of rounding: the carotid (0.5 mm edges) written as 32-bit
// floats 76 m from the origin (steps of 1 % of an edge) fails at the decomposition, and 760 m
// away (13 %) it is meshed with its volume 5 % off.
constexpr double kCoarsestResolution = 0.002;

/// Refuses coordinates that the file's number format resolved too coarsely for the surface.
void check_resolution(const PolygonSoup& soup) {
  if (!(soup.resolution > 0.0)) return;
  std::vector<double> edges;
  const std::size_t stride = std::max<std::size_t>(1, soup.polygons.size() / 100000);  // a sample will do
  for (std::size_t f = 0; f < soup.polygons.size(); f += stride) {
    const std::vector<int>& polygon = soup.polygons[f];
    for (std::size_t k = 0; k < polygon.size(); ++k) {
      const auto a = static_cast<std::size_t>(polygon[k]);
      const auto b = static_cast<std::size_t>(polygon[(k + 1) % polygon.size()]);
      if (a >= soup.points.size() || b >= soup.points.size()) continue;  // triangulate() says so
      if (const double length = (soup.points[a] - soup.points[b]).norm(); length > 0.0) edges.push_back(length);
    }
  }
  if (edges.empty()) return;  // no face: later checks say so
  const auto middle = edges.begin() + static_cast<std::ptrdiff_t>(edges.size() / 2);
  std::nth_element(edges.begin(), middle, edges.end());
  const double median_edge = *middle;
  if (soup.resolution <= kCoarsestResolution * median_edge) return;
  char message[400];
  std::snprintf(message, sizeof message,
                "the file resolves the coordinates only in steps of %.2g (its number format at the largest "
                "coordinate), %.2g %% of the surface's median edge %.2g (at most %.2g %%): it cannot hold this "
                "surface so far from the origin; write it nearer the origin, or with double precision (a VTP "
                "with Float64 points)",
                soup.resolution, 100.0 * soup.resolution / median_edge, median_edge, 100.0 * kCoarsestResolution);
  throw InvalidInputError(kStage, message);
}

/// Quads along their shorter diagonal, larger polygons by CGAL's minimal-area hole filling.
std::vector<std::array<int, 3>> triangulate(const PolygonSoup& soup, std::vector<RepairRecord>& repairs) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(soup.polygons.size());
  std::size_t split = 0;
  std::size_t dropped = 0;
  const int n_points = static_cast<int>(soup.points.size());
  for (std::size_t f = 0; f < soup.polygons.size(); ++f) {
    const auto& poly = soup.polygons[f];
    for (int v : poly) {
      if (v < 0 || v >= n_points)
        throw InvalidInputError(kStage, "polygon " + std::to_string(f) + " refers to point " + std::to_string(v) +
                                            " of " + std::to_string(n_points));
    }
    if (poly.size() < 3) {
      ++dropped;
      continue;
    }
    if (poly.size() == 3) {
      triangles.push_back({poly[0], poly[1], poly[2]});
      continue;
    }
    ++split;
    const auto& p = soup.points;
    if (poly.size() == 4) {
      if ((p[poly[0]] - p[poly[2]]).squaredNorm() <= (p[poly[1]] - p[poly[3]]).squaredNorm()) {
        triangles.push_back({poly[0], poly[1], poly[2]});
        triangles.push_back({poly[0], poly[2], poly[3]});
      } else {
        triangles.push_back({poly[0], poly[1], poly[3]});
        triangles.push_back({poly[1], poly[2], poly[3]});
      }
      continue;
    }
    std::vector<Point> outline;
    for (int v : poly) outline.emplace_back(p[v].x(), p[v].y(), p[v].z());
    std::vector<CGAL::Triple<int, int, int>> patch;
    CGAL::Polygon_mesh_processing::triangulate_hole_polyline(outline, std::back_inserter(patch));
    if (patch.size() + 2 != poly.size()) {  // CGAL found no triangulation: fall back to a fan
      patch.clear();
      for (std::size_t k = 1; k + 1 < poly.size(); ++k)
        patch.emplace_back(0, static_cast<int>(k), static_cast<int>(k + 1));
    }
    for (const auto& t : patch) triangles.push_back({poly[t.first], poly[t.second], poly[t.third]});
  }
  if (split > 0) repairs.push_back({"triangulate_polygons", split, "polygons with more than 3 corners split"});
  if (dropped > 0) repairs.push_back({"drop_degenerate_faces", dropped, "polygons with fewer than 3 corners"});
  return triangles;
}

/// Union of points closer than `tolerance`, found through a hash grid of that cell size.
std::vector<int> merge_points(const std::vector<Vec3>& points, double tolerance, std::size_t& merged) {
  UnionFind sets(points.size());
  struct CellHash {
    std::size_t operator()(const std::array<long long, 3>& c) const {
      return static_cast<std::size_t>(c[0] * 73856093LL ^ c[1] * 19349663LL ^ c[2] * 83492791LL);
    }
  };
  std::unordered_map<std::array<long long, 3>, std::vector<int>, CellHash> grid;
  grid.reserve(points.size());
  auto cell_of = [&](const Vec3& p) {
    return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / tolerance)),
                                    static_cast<long long>(std::floor(p.y() / tolerance)),
                                    static_cast<long long>(std::floor(p.z() / tolerance))};
  };
  const double tolerance2 = tolerance * tolerance;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const auto c = cell_of(points[i]);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((points[i] - points[j]).squaredNorm() <= tolerance2) sets.unite(i, j);
        }
    grid[c].push_back(i);
  }
  std::vector<int> representative(points.size());
  merged = 0;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    representative[i] = sets.find(i);
    if (representative[i] != i) ++merged;
  }
  return representative;
}

/// Appends triangle `t` (indices into `points`) to `out`, copying each point on its first use;
/// `new_index` maps indices into `points` to indices into `out.points` (-1 before first use).
void append_compacted(std::array<int, 3> t, const std::vector<Vec3>& points, std::vector<int>& new_index,
                      TriangleMesh& out) {
  for (int& v : t) {
    if (new_index[v] < 0) {
      new_index[v] = static_cast<int>(out.points.size());
      out.points.push_back(points[v]);
    }
    v = new_index[v];
  }
  out.triangles.push_back(t);
}

/// Applies the merge, drops faces that collapsed or repeat another, and drops unused points.
void weld(const PolygonSoup& soup, std::vector<std::array<int, 3>> triangles, double tolerance, TriangleMesh& mesh,
          std::vector<RepairRecord>& repairs) {
  std::size_t merged = 0;
  const std::vector<int> representative = merge_points(soup.points, tolerance, merged);
  if (merged > 0)
    repairs.push_back(
        {"merge_vertices", merged, "coincident vertices merged (tolerance " + std::to_string(tolerance) + ")"});
  std::size_t collapsed = 0;
  std::size_t duplicate = 0;
  std::set<std::array<int, 3>> seen;
  std::vector<int> new_index(soup.points.size(), -1);
  for (auto t : triangles) {
    for (int& v : t) v = representative[v];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++collapsed;
      continue;
    }
    auto key = t;
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) {
      ++duplicate;
      continue;
    }
    append_compacted(t, soup.points, new_index, mesh);
  }
  if (collapsed > 0) repairs.push_back({"drop_degenerate_faces", collapsed, "faces with a repeated vertex"});
  if (duplicate > 0) repairs.push_back({"drop_duplicate_faces", duplicate, "faces repeating another"});
  const std::size_t unused = soup.points.size() - merged - mesh.points.size();
  if (unused > 0) repairs.push_back({"drop_unused_points", unused, "points no face uses"});
}

void check_edge_manifold(const TriangleMesh& mesh, const TriangleAdjacency& adjacency) {
  if (adjacency.non_manifold_edge_count == 0) return;
  const auto [a, b] = halfedge_vertices(mesh, adjacency.first_non_manifold_halfedge);
  throw InvalidInputError(kStage, std::to_string(adjacency.non_manifold_edge_count) +
                                      " non-manifold edge(s) (shared by more than two faces); first between vertices " +
                                      std::to_string(a) + " and " + std::to_string(b) + " at " +
                                      format_position(0.5 * (mesh.points[a] + mesh.points[b])));
}

/// Flips faces so that neighbours agree, breadth-first from one face per component.
std::size_t orient_consistently(TriangleMesh& mesh, const TriangleAdjacency& adjacency) {
  const int n = static_cast<int>(mesh.triangles.size());
  std::vector<signed char> flip(n, -1);
  std::vector<int> queue;
  for (int seed = 0; seed < n; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    queue.assign(1, seed);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int f = queue[q];
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * f + k;
        const int o = adjacency.opposite[h];
        if (o < 0) continue;
        const int g = TriangleAdjacency::face(o);
        // Consistent neighbours traverse their shared edge in opposite directions.
        const bool same_direction = halfedge_vertices(mesh, h)[0] == halfedge_vertices(mesh, o)[0];
        const signed char wanted = static_cast<signed char>(flip[f] ^ (same_direction ? 1 : 0));
        if (flip[g] < 0) {
          flip[g] = wanted;
          queue.push_back(g);
        } else if (flip[g] != wanted) {
          const auto [a, b] = halfedge_vertices(mesh, h);
          throw InvalidInputError(kStage,
                                  "surface is not orientable (Moebius-like); conflict at the edge between vertices " +
                                      std::to_string(a) + " and " + std::to_string(b) + " at " +
                                      format_position(0.5 * (mesh.points[a] + mesh.points[b])));
        }
      }
    }
  }
  std::size_t flipped = 0;
  for (int f = 0; f < n; ++f) {
    if (flip[f] == 1) {
      std::swap(mesh.triangles[f][1], mesh.triangles[f][2]);
      ++flipped;
    }
  }
  return flipped;
}

/// A vertex is manifold when its triangles form one fan across shared edges.
void check_vertex_manifold(const TriangleMesh& mesh, const TriangleAdjacency& adjacency) {
  UnionFind corners(3 * mesh.triangles.size());  // corner 3f+k = vertex triangles[f][k] in f
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    const int o = adjacency.opposite[h];
    if (o < h) continue;
    // h runs a->b in face f, o runs b->a in face g: the corners of a and of b are joined.
    corners.unite(h, TriangleAdjacency::next(o));
    corners.unite(TriangleAdjacency::next(h), o);
  }
  std::vector<int> fan_of_vertex(mesh.points.size(), -1);
  int bad = 0;
  int first = -1;
  for (int c = 0; c < static_cast<int>(3 * mesh.triangles.size()); ++c) {
    const int v = mesh.triangles[c / 3][c % 3];
    const int fan = corners.find(c);
    if (fan_of_vertex[v] < 0)
      fan_of_vertex[v] = fan;
    else if (fan_of_vertex[v] != fan && fan_of_vertex[v] != -2) {
      fan_of_vertex[v] = -2;
      if (first < 0) first = v;
      ++bad;
    }
  }
  if (bad > 0)
    throw InvalidInputError(kStage, std::to_string(bad) +
                                        " non-manifold vertex(es) (faces meeting only at a point); first is vertex " +
                                        std::to_string(first) + " at " + format_position(mesh.points[first]));
}

/// Keeps only the triangles of component `keep` and the points they use.
void keep_component(TriangleMesh& mesh, const std::vector<int>& component, int keep) {
  TriangleMesh kept;
  std::vector<int> new_index(mesh.points.size(), -1);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (component[f] != keep) continue;
    append_compacted(mesh.triangles[f], mesh.points, new_index, kept);
  }
  mesh = std::move(kept);
}

void enforce_single_component(TriangleMesh& mesh, const TriangleAdjacency& adjacency, bool keep_largest,
                              std::vector<RepairRecord>& repairs) {
  std::vector<int> component;
  const int count = triangle_components(mesh, adjacency, component);
  if (count <= 1) return;
  std::vector<std::size_t> size(count, 0);
  for (int c : component) ++size[c];
  const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  if (!keep_largest)
    throw InvalidInputError(
        kStage, std::to_string(count) + " connected components (largest " + std::to_string(size[largest]) + " of " +
                    std::to_string(mesh.triangles.size()) +
                    " triangles); a vessel tree is one surface: union them, or pass --largest-component");
  repairs.push_back({"keep_largest_component", static_cast<std::size_t>(count - 1),
                     "components dropped, " + std::to_string(mesh.triangles.size() - size[largest]) + " triangles"});
  keep_component(mesh, component, largest);
}

int genus_of(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, std::size_t open_loops) {
  std::size_t halfedges_interior = 0;
  std::size_t halfedges_boundary = 0;
  for (int o : adjacency.opposite) (o >= 0 ? halfedges_interior : halfedges_boundary)++;
  const long long edges = static_cast<long long>(halfedges_interior / 2 + halfedges_boundary);
  const long long euler =
      static_cast<long long>(mesh.points.size()) - edges + static_cast<long long>(mesh.triangles.size());
  return static_cast<int>((2 - euler - static_cast<long long>(open_loops)) / 2);
}

}  // namespace

/// Whether faces `f` and `g` of `mesh` lie within `rings` rings of faces sharing a vertex.
bool within_rings(const TriangleMesh& mesh, const std::vector<std::vector<int>>& vertex_faces, int f, int g,
                  int rings) {
  std::vector<int> frontier{f}, seen{f};
  for (int ring = 0; ring < rings && !frontier.empty(); ++ring) {
    std::vector<int> next;
    for (int face : frontier)
      for (int v : mesh.triangles[static_cast<std::size_t>(face)])
        for (int h : vertex_faces[static_cast<std::size_t>(v)]) {
          if (h == g) return true;
          if (std::find(seen.begin(), seen.end(), h) != seen.end()) continue;
          seen.push_back(h);
          next.push_back(h);
        }
    frontier = std::move(next);
  }
  return false;
}

/// Refuses a surface that crosses itself (two vessels overlapping, a tube bent through itself):
/// no vessel tree does, and the stages after would mesh both sides into one volume.  Crossings
/// only of triangles a few rings apart are a local fold of the triangulation, which the fit
/// smooths over: they are recorded, not refused.
void check_self_intersections(const TriangleMesh& mesh, std::vector<RepairRecord>& repairs) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  Mesh surface;
  std::vector<Mesh::Vertex_index> vertex;
  vertex.reserve(mesh.points.size());
  for (const Vec3& p : mesh.points) vertex.push_back(surface.add_vertex({p.x(), p.y(), p.z()}));
  for (const auto& [a, b, c] : mesh.triangles)
    if (surface.add_face(vertex[a], vertex[b], vertex[c]) == Mesh::null_face())
      throw InternalError(kStage, "a repaired triangle cannot be added to CGAL's surface mesh");
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(faces(surface), surface,
                                                                                     std::back_inserter(pairs));
  if (pairs.empty()) return;
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::vector<int>> vertex_faces(mesh.points.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int v : mesh.triangles[f]) vertex_faces[static_cast<std::size_t>(v)].push_back(static_cast<int>(f));
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> far;
  for (const auto& pair : pairs) {
    if (far.size() >= kMostFarCrossings) break;
    if (!within_rings(mesh, vertex_faces, static_cast<int>(pair.first), static_cast<int>(pair.second), kFoldRings))
      far.push_back(pair);
  }
  const auto centre = [&](Mesh::Face_index f) {
    const auto& t = mesh.triangles[static_cast<std::size_t>(f)];
    return Vec3((mesh.points[t[0]] + mesh.points[t[1]] + mesh.points[t[2]]) / 3.0);
  };
  const auto places = [&](const auto& list) {
    std::string where;
    for (std::size_t k = 0; k < std::min<std::size_t>(3, list.size()); ++k)
      where += (k > 0 ? ", " : "") + format_position(0.5 * (centre(list[k].first) + centre(list[k].second)));
    return where;
  };
  if (far.empty()) {
    repairs.push_back({"local_self_intersections", pairs.size(),
                       "pairs of triangles within " + std::to_string(kFoldRings) +
                           " rings of each other cross (a fold of the triangulation, smoothed over by the fit), "
                           "near " +
                           places(pairs)});
    return;
  }
  throw InvalidInputError(kStage, "the surface intersects itself: " + std::to_string(pairs.size()) +
                                      " pair(s) of triangles cross, " +
                                      (far.size() >= kMostFarCrossings ? "many" : std::to_string(far.size())) +
                                      " of them far apart on the surface (two vessels overlapping, or a tube "
                                      "through itself), near " +
                                      places(far));
}

// An open end whose wall reaches farther than this, in its own radii, from half a radius behind it
// is a hole in the side of a vessel, not a cut across it: across a tube every ray meets the wall
// within about one radius (0.98 to 1.30 at the real models' open ends, 1.7 behind an end rolled in
// to half the tube's radius); along the vessel behind a hole a ray runs free.
constexpr double kHoleReach = 3.0;

/// Refuses open boundary loops that are holes in a wall rather than vessel ends.
void check_holes(const std::vector<VesselEnd>& ends) {
  std::vector<const VesselEnd*> holes;
  double smallest_end = std::numeric_limits<double>::infinity();
  for (const VesselEnd& end : ends) {
    if (end.kind != VesselEnd::Kind::open) continue;
    if (end.wall_reach > kHoleReach)
      holes.push_back(&end);
    else
      smallest_end = std::min(smallest_end, end.radius);
  }
  if (holes.empty()) return;
  std::string where;
  for (std::size_t k = 0; k < holes.size() && k < 3; ++k) {
    char text[200];
    std::snprintf(text, sizeof text, "%s%zu edges, radius %.3g, at ", k > 0 ? "; " : "", holes[k]->rim.size(),
                  holes[k]->radius);
    where += text + format_position(holes[k]->centre);
  }
  char figures[240];
  if (std::isfinite(smallest_end))
    std::snprintf(figures, sizeof figures, " (the smallest vessel end has radius %.3g)", smallest_end);
  else
    figures[0] = '\0';
  throw InvalidInputError(kStage, std::to_string(holes.size()) +
                                      " hole(s) in the wall: open boundary loop(s) with the vessel's wall "
                                      "going on around them for more than " +
                                      std::to_string(static_cast<int>(kHoleReach)) +
                                      " of their radii, not cut across a vessel: " + where + figures +
                                      "; fill them (a vessel end is a cut across the whole vessel)");
}

RepairResult repair_surface(const PolygonSoup& soup, const RepairOptions& options) {
  RepairResult result;
  result.input_points = soup.points.size();
  result.input_polygons = soup.polygons.size();
  if (soup.ignored_cells > 0)
    result.repairs.push_back({"ignore_non_surface_cells", soup.ignored_cells, "vertex and line cells ignored"});
  check_coordinates(soup);
  const BoundingBox box = bounding_box(soup.points);
  check_extent(box);
  check_resolution(soup);
  result.bbox_diagonal = box.diagonal();

  TriangleMesh& mesh = result.mesh;
  weld(soup, triangulate(soup, result.repairs), options.merge_tolerance * result.bbox_diagonal, mesh, result.repairs);
  if (mesh.triangles.size() < options.minimum_triangles)
    throw InvalidInputError(kStage, "only " + std::to_string(mesh.triangles.size()) +
                                        " valid triangle(s) after repair; a tubular surface needs at least " +
                                        std::to_string(options.minimum_triangles));
  TriangleAdjacency adjacency = triangle_adjacency(mesh);
  check_edge_manifold(mesh, adjacency);
  if (const std::size_t flipped = orient_consistently(mesh, adjacency); flipped > 0) {
    result.repairs.push_back({"orient_faces", flipped, "faces flipped to agree with their neighbours"});
    adjacency = triangle_adjacency(mesh);
  }
  check_vertex_manifold(mesh, adjacency);
  const std::size_t before = mesh.triangles.size();
  enforce_single_component(mesh, adjacency, options.largest_component, result.repairs);
  if (mesh.triangles.size() != before) {
    adjacency = triangle_adjacency(mesh);
    if (mesh.triangles.size() < options.minimum_triangles)
      throw InvalidInputError(kStage,
                              "largest component has only " + std::to_string(mesh.triangles.size()) + " triangles");
  }
  if (enclosed_volume(mesh) < 0.0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
    result.repairs.push_back({"orient_outward", mesh.triangles.size(), "all faces flipped so normals point outward"});
    adjacency = triangle_adjacency(mesh);
  }
  check_self_intersections(mesh, result.repairs);
  result.genus = genus_of(mesh, adjacency, boundary_loops(mesh, adjacency).size());
  result.ends = vessel_ends(mesh, options.ends);
  check_holes(result.ends);
  return result;
}

}  // namespace tubemesh
