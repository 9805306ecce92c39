// SPDX-License-Identifier: GPL-3.0-or-later
// Vessel ends are where a vessel leaves the model: an open boundary loop, or a flat cap that a
// segmentation tool put there.  A cap is recognised by its shape alone (planar disc bounded by a
// sharp crease, surrounded by wall), so no tool-specific face ids are needed.
#include "tubemesh/repair/vessel_ends.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace tubemesh {
namespace {

/// Ray shooting against the whole surface.
class RayCaster {
 public:
  explicit RayCaster(const TriangleMesh& mesh) {
    triangles_.reserve(mesh.triangles.size());
    auto point = [&](int v) { return Point(mesh.points[v].x(), mesh.points[v].y(), mesh.points[v].z()); };
    for (const auto& t : mesh.triangles) triangles_.emplace_back(point(t[0]), point(t[1]), point(t[2]));
    tree_.insert(triangles_.begin(), triangles_.end());
    tree_.build();
  }
  /// Distance to the first surface hit along `direction`, or infinity.
  double hit_distance(const Vec3& origin, const Vec3& direction) const {
    const Kernel::Ray_3 ray(Point(origin.x(), origin.y(), origin.z()),
                            Kernel::Vector_3(direction.x(), direction.y(), direction.z()));
    const auto hit = tree_.first_intersection(ray);
    if (!hit) return std::numeric_limits<double>::infinity();
    if (const Point* p = boost::get<Point>(&hit->first))
      return std::sqrt(CGAL::to_double(CGAL::squared_distance(*p, ray.source())));
    return 0.0;
  }

 private:
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Triangles = std::vector<Kernel::Triangle_3>;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
  Triangles triangles_;
  CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>> tree_;
};

/// How far the wall is, in radii, seen from a point half a radius behind an end's centre: the
/// longest of 12 rays in the end's plane before it meets the wall (infinity for one that never
/// does).  About 1 where the end closes a tube; a flattish patch or a hole on the side of a vessel
/// is far more: along the vessel's axis a ray runs free until the vessel turns or ends.
double wall_reach(const RayCaster& rays, const Vec3& centre, const Vec3& normal, double radius) {
  const Vec3 inside = centre - 0.5 * radius * normal;
  const Vec3 u = normal.unitOrthogonal();
  const Vec3 w = normal.cross(u);
  constexpr int kRays = 12;
  double reach = 0.0;
  for (int k = 0; k < kRays; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / kRays;
    reach = std::max(reach, rays.hit_distance(inside, std::cos(angle) * u + std::sin(angle) * w) / radius);
  }
  return reach;
}

/// True when the region closes a tube: the wall surrounds it on every side within two radii.
bool closes_a_tube(const RayCaster& rays, const Vec3& centre, const Vec3& normal, double radius) {
  return wall_reach(rays, centre, normal, radius) <= 2.0;
}

/// Centre, outward normal and equivalent radius of a closed vertex loop on the mesh.
VesselEnd open_end(const TriangleMesh& mesh, const std::vector<int>& loop, const Vec3& wall_point) {
  VesselEnd end;
  end.kind = VesselEnd::Kind::open;
  end.rim = loop;
  end.centre = loop_centroid(mesh, loop);
  Vec3 vector_area = Vec3::Zero();
  for (std::size_t i = 0; i < loop.size(); ++i)
    vector_area +=
        0.5 * (mesh.points[loop[i]] - end.centre).cross(mesh.points[loop[(i + 1) % loop.size()]] - end.centre);
  end.radius = std::sqrt(vector_area.norm() / std::numbers::pi);
  end.normal = vector_area.normalized();
  if ((wall_point - end.centre).dot(end.normal) > 0.0) end.normal = -end.normal;  // out of the vessel
  return end;
}

std::vector<VesselEnd> open_ends(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, const RayCaster& rays) {
  // The wall behind each loop: mean of the apexes of the triangles on its edges.
  std::unordered_map<int, Vec3> apex_of_start;
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    if (adjacency.opposite[h] != TriangleAdjacency::kBoundary) continue;
    apex_of_start[halfedge_vertices(mesh, h)[0]] = mesh.points[halfedge_vertices(mesh, TriangleAdjacency::next(h))[1]];
  }
  std::vector<VesselEnd> ends;
  for (const auto& loop : boundary_loops(mesh, adjacency)) {
    Vec3 wall = Vec3::Zero();
    for (int v : loop) wall += apex_of_start[v];
    VesselEnd end = open_end(mesh, loop, wall / static_cast<double>(loop.size()));
    end.wall_reach = wall_reach(rays, end.centre, end.normal, end.radius);
    ends.push_back(std::move(end));
  }
  return ends;
}

struct Region {
  std::vector<int> triangles;
  double area = 0.0;
  Vec3 area_normal = Vec3::Zero();
  bool touches_open_boundary = false;
};

/// Mean normal of a face's one-ring (faces sharing a vertex) and the largest angle cosine
/// between the face and that ring: flat cap interiors have the smallest spread.
void ring_normals(const TriangleMesh& mesh, const std::vector<Vec3>& normals, std::vector<Vec3>& smooth,
                  std::vector<double>& spread) {
  std::vector<std::vector<int>> faces_of_vertex(mesh.points.size());
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f)
    for (int v : mesh.triangles[f]) faces_of_vertex[v].push_back(f);
  smooth.assign(mesh.triangles.size(), Vec3::Zero());
  spread.assign(mesh.triangles.size(), 1.0);
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) {
    for (int v : mesh.triangles[f])
      for (int g : faces_of_vertex[v]) {
        smooth[f] += triangle_area_normal(mesh, g);
        spread[f] = std::min(spread[f], normals[f].dot(normals[g]));
      }
    smooth[f].normalize();
  }
}

/// Nearly planar regions, grown breadth-first across manifold edges from seeds taken flattest
/// first: a face joins while its normal stays within `flat_cos` of the seed's ring normal (fixed,
/// so a region cannot drift round a curved wall) and it does not cross a crease.  Real
/// caps are only roughly flat (smoothed, decimated) and their crease with the wall is often
/// blunted by a row of slivers, so neither an exact plane nor a flood fill bounded by sharp
/// edges finds them.
std::vector<Region> planar_regions(const TriangleMesh& mesh, const TriangleAdjacency& adjacency,
                                   const std::vector<Vec3>& normals, double flat_cos, double crease_cos,
                                   std::vector<int>& region_of) {
  const int n = static_cast<int>(mesh.triangles.size());
  std::vector<Vec3> smooth;
  std::vector<double> spread;
  ring_normals(mesh, normals, smooth, spread);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return spread[a] > spread[b]; });
  region_of.assign(n, -1);
  std::vector<Region> regions;
  std::vector<int> queue;
  for (int seed : order) {
    if (region_of[seed] >= 0) continue;
    const int id = static_cast<int>(regions.size());
    const Vec3 normal = smooth[seed];
    Region region;
    region_of[seed] = id;
    queue.assign(1, seed);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int f = queue[q];
      region.triangles.push_back(f);
      const Vec3 an = triangle_area_normal(mesh, f);
      region.area += 0.5 * an.norm();
      region.area_normal += 0.5 * an;
      for (int k = 0; k < 3; ++k) {
        const int o = adjacency.opposite[3 * f + k];
        if (o < 0) {
          region.touches_open_boundary = true;
          continue;
        }
        const int g = TriangleAdjacency::face(o);
        if (region_of[g] >= 0 || normals[g].dot(normal) < flat_cos || normals[g].dot(normals[f]) < crease_cos) continue;
        region_of[g] = id;
        queue.push_back(g);
      }
    }
    regions.push_back(std::move(region));
  }
  return regions;
}

/// Length-weighted mean angle (degrees) between the region's normal and the faces just outside
/// its border: about 90 where a cap meets a tube wall, far less on a flattish patch of wall.
double border_turning_angle(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, const Region& region,
                            const std::vector<int>& region_of, int id, const std::vector<Vec3>& normals) {
  const Vec3 normal = region.area_normal.normalized();
  double turning = 0.0;
  double total = 0.0;
  for (int f : region.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int o = adjacency.opposite[3 * f + k];
      if (o < 0 || region_of[TriangleAdjacency::face(o)] == id) continue;
      const auto [a, b] = halfedge_vertices(mesh, 3 * f + k);
      const double length = (mesh.points[a] - mesh.points[b]).norm();
      total += length;
      turning += length * std::acos(std::clamp(normal.dot(normals[TriangleAdjacency::face(o)]), -1.0, 1.0));
    }
  }
  return total > 0.0 ? turning / total * 180.0 / std::numbers::pi : 0.0;
}

/// Perimeter squared over 4 pi area of the rim: 1 for a circle, large for a strip.
double rim_elongation(const TriangleMesh& mesh, const Region& region, const std::vector<int>& rim) {
  double perimeter = 0.0;
  for (std::size_t i = 0; i < rim.size(); ++i)
    perimeter += (mesh.points[rim[i]] - mesh.points[rim[(i + 1) % rim.size()]]).norm();
  return perimeter * perimeter / (4.0 * std::numbers::pi * region.area);
}

/// Adds to the region the small pockets of faces it encloses (noisy faces inside a rough cap that
/// missed the normal test).  A pocket is a component of the other faces, reached across the
/// region's border, smaller than the region; the rest of the surface is far larger.
/// `mark` (one per triangle, kept between calls) records the faces searched: a search that
/// reaches a face already searched from this region's border is in the same component, which
/// was found too large or open, so it stops there (without it, every border edge searched the
/// whole rest of the surface again, up to the region's size each time).
void fill_pockets(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, Region& region,
                  std::vector<int>& region_of, int id, std::vector<int>& mark) {
  const std::size_t limit = region.triangles.size();
  std::vector<int> pocket;
  const int failed = -(3 * id + 1), searching = -(3 * id + 2);  // marks of this region's searches
  for (std::size_t i = 0; i < region.triangles.size() && i < limit; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int o = adjacency.opposite[3 * region.triangles[i] + k];
      if (o < 0 || region_of[TriangleAdjacency::face(o)] == id || mark[TriangleAdjacency::face(o)] == failed) continue;
      // Breadth-first over faces outside the region, giving up once the pocket is too large.
      pocket.assign(1, TriangleAdjacency::face(o));
      mark[pocket.front()] = searching;
      bool enclosed = true;
      for (std::size_t q = 0; q < pocket.size() && enclosed; ++q) {
        for (int j = 0; j < 3; ++j) {
          const int p = adjacency.opposite[3 * pocket[q] + j];
          if (p < 0) {
            enclosed = false;
            break;
          }
          const int g = TriangleAdjacency::face(p);
          if (region_of[g] == id || mark[g] == searching) continue;
          if (mark[g] == failed || pocket.size() >= limit) {
            enclosed = false;
            break;
          }
          mark[g] = searching;
          pocket.push_back(g);
        }
      }
      for (int g : pocket) mark[g] = enclosed ? 0 : failed;
      if (!enclosed) continue;
      for (int g : pocket) {
        region_of[g] = id;
        region.triangles.push_back(g);
        const Vec3 an = triangle_area_normal(mesh, g);
        region.area += 0.5 * an.norm();
        region.area_normal += 0.5 * an;
      }
    }
  }
}

/// The single rim loop of a region, or empty when its border is not one simple loop.
std::vector<int> single_rim(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, const Region& region,
                            const std::vector<int>& region_of, int id) {
  std::unordered_map<int, int> next_vertex;
  for (int f : region.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int o = adjacency.opposite[3 * f + k];
      if (o >= 0 && region_of[TriangleAdjacency::face(o)] == id) continue;
      const auto [a, b] = halfedge_vertices(mesh, 3 * f + k);
      if (!next_vertex.emplace(a, b).second) return {};  // region pinched at vertex a
    }
  }
  if (next_vertex.empty()) return {};
  std::vector<int> loop;
  int v = next_vertex.begin()->first;
  do {
    loop.push_back(v);
    const auto it = next_vertex.find(v);
    if (it == next_vertex.end() || loop.size() > next_vertex.size()) return {};
    v = it->second;
  } while (v != loop.front());
  return loop.size() == next_vertex.size() ? loop : std::vector<int>{};
}

/// Why a region is not a flat disc, or empty when it is one.
std::string flat_disc_defect(const TriangleMesh& mesh, const Region& region, const std::vector<Vec3>& normals,
                             const std::vector<int>& rim, const VesselEndOptions& options) {
  const Vec3 normal = region.area_normal.normalized();
  const double flat_cos = std::cos(options.flatness_angle * std::numbers::pi / 180.0);
  double tilted_area = 0.0;
  Vec3 centre = Vec3::Zero();
  for (int f : region.triangles) {
    const double area = 0.5 * triangle_area_normal(mesh, f).norm();
    if (normals[f].dot(normal) < flat_cos) tilted_area += area;
    const auto& t = mesh.triangles[f];
    centre += area * (mesh.points[t[0]] + mesh.points[t[1]] + mesh.points[t[2]]) / 3.0;
  }
  centre /= region.area;
  // Rough caps have a few tilted faces; a curved wall patch has many.
  if (tilted_area > 0.1 * region.area) return "tilted";
  // Disc: V - E + F = 1, with E = (3F + rim edges) / 2.
  std::unordered_set<int> vertices;
  for (int f : region.triangles)
    for (int v : mesh.triangles[f]) vertices.insert(v);
  const long long faces = static_cast<long long>(region.triangles.size());
  const long long edges = (3 * faces + static_cast<long long>(rim.size())) / 2;
  if (static_cast<long long>(vertices.size()) - edges + faces != 1) return "not a disc";
  const double diameter = 2.0 * std::sqrt(region.area / std::numbers::pi);
  double height = 0.0;
  for (int v : vertices) height = std::max(height, std::abs((mesh.points[v] - centre).dot(normal)));
  if (height > options.flatness * diameter)
    return "not flat (" + std::to_string(height / diameter) + " of its diameter)";
  return {};
}

VesselEnd cap_end(const TriangleMesh& mesh, const Region& region, std::vector<int> rim) {
  VesselEnd end;
  end.kind = VesselEnd::Kind::cap;
  for (int f : region.triangles) {
    const auto& t = mesh.triangles[f];
    const double area = 0.5 * triangle_area_normal(mesh, f).norm();
    end.centre += area * (mesh.points[t[0]] + mesh.points[t[1]] + mesh.points[t[2]]) / 3.0;
  }
  end.centre /= region.area;
  end.normal = region.area_normal.normalized();  // faces point outward, so does the cap
  end.radius = std::sqrt(region.area / std::numbers::pi);
  end.rim = std::move(rim);
  end.cap_triangles = region.triangles;
  return end;
}

std::vector<VesselEnd> flat_caps(const TriangleMesh& mesh, const TriangleAdjacency& adjacency, const RayCaster& rays,
                                 const VesselEndOptions& options) {
  std::vector<Vec3> normals(mesh.triangles.size());
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f)
    normals[f] = triangle_area_normal(mesh, f).normalized();
  std::vector<int> region_of;
  const double crease_cos = std::cos(options.crease_angle * std::numbers::pi / 180.0);
  const double flat_cos = std::cos(options.flatness_angle * std::numbers::pi / 180.0);
  std::vector<Region> regions = planar_regions(mesh, adjacency, normals, flat_cos, crease_cos, region_of);
  const double total_area = surface_area(mesh);

  std::vector<std::vector<int>> rims(regions.size());
  std::vector<bool> candidate(regions.size(), false);
  std::vector<VesselEnd> ends(regions.size());
  std::vector<int> pocket_mark(mesh.triangles.size(), 0);
  for (int r = 0; r < static_cast<int>(regions.size()); ++r) {
    Region& region = regions[r];
    if (region.touches_open_boundary || region.area > options.max_area_fraction * total_area) continue;
    if (region.triangles.size() >= 4) fill_pockets(mesh, adjacency, region, region_of, r, pocket_mark);
    rims[r] = single_rim(mesh, adjacency, region, region_of, r);
    // A cross-section has at least six rim edges; fewer is a CAD facet, not a vessel end.
    candidate[r] = rims[r].size() >= 6 && flat_disc_defect(mesh, region, normals, rims[r], options).empty() &&
                   border_turning_angle(mesh, adjacency, region, region_of, r, normals) >= options.rim_turning_angle &&
                   rim_elongation(mesh, region, rims[r]) <= options.max_elongation;
    if (candidate[r]) {
      ends[r] = cap_end(mesh, region, rims[r]);
      candidate[r] = closes_a_tube(rays, ends[r].centre, ends[r].normal, ends[r].radius);
    }
  }
  std::vector<VesselEnd> caps;
  for (int r = 0; r < static_cast<int>(regions.size()); ++r) {
    if (!candidate[r]) continue;
    // A cap is surrounded by wall; flat faces that border each other are a polyhedron's.
    bool next_to_other_candidate = false;
    for (int f : regions[r].triangles)
      for (int k = 0; k < 3; ++k) {
        const int o = adjacency.opposite[3 * f + k];
        if (o >= 0 && region_of[TriangleAdjacency::face(o)] != r && candidate[region_of[TriangleAdjacency::face(o)]])
          next_to_other_candidate = true;
      }
    if (!next_to_other_candidate) caps.push_back(std::move(ends[r]));
  }
  return caps;
}

}  // namespace

std::vector<VesselEnd> vessel_ends(const TriangleMesh& mesh, const VesselEndOptions& options) {
  const TriangleAdjacency adjacency = triangle_adjacency(mesh);
  const RayCaster rays(mesh);
  std::vector<VesselEnd> ends = open_ends(mesh, adjacency, rays);
  for (VesselEnd& cap : flat_caps(mesh, adjacency, rays, options)) ends.push_back(std::move(cap));
  return ends;
}

}  // namespace tubemesh
