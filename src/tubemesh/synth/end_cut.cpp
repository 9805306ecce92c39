// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/synth/end_cut.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <unordered_map>

#include "tubemesh/core/error.h"

namespace tubemesh::synth::detail {

namespace {

constexpr double kSnap = 0.15;        // snap to the plane within this fraction of an edge length
constexpr double kRegionRadii = 4.0;  // the tip beyond a cut lies within this many radii of its node
constexpr double kPlaneTolerance = 1e-9;

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

std::vector<double> shortest_incident_edge(const TriangleMesh& mesh) {
  std::vector<double> shortest(mesh.points.size(), std::numeric_limits<double>::infinity());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[static_cast<std::size_t>(k)];
      const int b = t[static_cast<std::size_t>((k + 1) % 3)];
      const double length =
          (mesh.points[static_cast<std::size_t>(a)] - mesh.points[static_cast<std::size_t>(b)]).norm();
      shortest[static_cast<std::size_t>(a)] = std::min(shortest[static_cast<std::size_t>(a)], length);
      shortest[static_cast<std::size_t>(b)] = std::min(shortest[static_cast<std::size_t>(b)], length);
    }
  }
  return shortest;
}

// Signed plane distance of every vertex near the end (others absent); near-plane vertices are
// moved onto the plane and get exactly 0, which is what keeps the split free of slivers.
std::unordered_map<int, double> snap_and_classify(TriangleMesh& mesh, const EndPlane& plane,
                                                  const std::vector<double>& shortest) {
  std::unordered_map<int, double> side;
  for (int v = 0; v < static_cast<int>(mesh.points.size()); ++v) {
    Vec3& p = mesh.points[static_cast<std::size_t>(v)];
    const double distance = (p - plane.centre).norm();
    if (distance > kRegionRadii * plane.radius) continue;
    double s = (p - plane.centre).dot(plane.normal);
    if (distance < 1.3 * plane.radius && std::abs(s) < kSnap * shortest[static_cast<std::size_t>(v)]) {
      p -= s * plane.normal;
      s = 0.0;
    }
    side.emplace(v, s);
  }
  return side;
}

// Flood from the triangle farthest beyond the plane over triangles with a vertex beyond it: the
// rounded tip plus the ring of crossing triangles, and nothing of the rest of the surface.
std::vector<int> tip_region(const TriangleMesh& mesh, const TriangleAdjacency& adjacency,
                            const std::unordered_map<int, double>& side, const EndPlane& plane) {
  auto beyond = [&](int f, bool& local) {
    bool any = false;
    local = true;
    for (int v : mesh.triangles[static_cast<std::size_t>(f)]) {
      const auto it = side.find(v);
      if (it == side.end())
        local = false;
      else
        any = any || it->second > 0.0;
    }
    return any;
  };
  // Start at the apex of the rounded tip (the extension's end, 1.5 r + r beyond the plane): other
  // branches may come closer to the end node than 4 r, but never that close to the apex.
  const Vec3 apex = plane.centre + 2.5 * plane.radius * plane.normal;
  int start = -1;
  double start_distance = std::numeric_limits<double>::infinity();
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) {
    bool local = true;
    Vec3 centroid = Vec3::Zero();
    for (int v : mesh.triangles[static_cast<std::size_t>(f)]) {
      local = local && side.count(v) > 0;
      centroid += mesh.points[static_cast<std::size_t>(v)] / 3.0;
    }
    if (local && (centroid - apex).norm() < start_distance) {
      start = f;
      start_distance = (centroid - apex).norm();
    }
  }
  bool start_local = true;
  if (start < 0 || !beyond(start, start_local))
    throw InternalError("example", "no surface beyond the end plane at " + format_position(plane.centre));
  std::vector<int> region{start};
  std::vector<bool> seen(mesh.triangles.size(), false);
  seen[static_cast<std::size_t>(start)] = true;
  for (std::size_t i = 0; i < region.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int o = adjacency.opposite[static_cast<std::size_t>(3 * region[i] + k)];
      if (o < 0 || seen[static_cast<std::size_t>(TriangleAdjacency::face(o))]) continue;
      const int g = TriangleAdjacency::face(o);
      bool local = true;
      if (!beyond(g, local)) continue;
      if (!local)
        throw InternalError("example", "the cut at " + format_position(plane.centre) + " is not local to its end");
      seen[static_cast<std::size_t>(g)] = true;
      region.push_back(g);
    }
  }
  return region;
}

// Keeps the part of triangle f on the near side (s <= 0), Sutherland-Hodgman style; crossing
// edges get one new vertex shared with the neighbour through `crossings`.
void clip_triangle(TriangleMesh& mesh, int f, const std::unordered_map<int, double>& side, const EndPlane& plane,
                   std::unordered_map<std::uint64_t, int>& crossings, std::vector<std::array<int, 3>>& out) {
  const auto t = mesh.triangles[static_cast<std::size_t>(f)];
  std::vector<int> polygon;
  for (int k = 0; k < 3; ++k) {
    const int a = t[static_cast<std::size_t>(k)];
    const int b = t[static_cast<std::size_t>((k + 1) % 3)];
    const double sa = side.at(a);
    const double sb = side.at(b);
    if (sa <= 0.0) polygon.push_back(a);
    if ((sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0)) {
      auto [it, inserted] = crossings.emplace(edge_key(a, b), static_cast<int>(mesh.points.size()));
      if (inserted) {
        const double w = sa / (sa - sb);
        Vec3 p = (1.0 - w) * mesh.points[static_cast<std::size_t>(a)] + w * mesh.points[static_cast<std::size_t>(b)];
        p -= (p - plane.centre).dot(plane.normal) * plane.normal;  // exactly planar loop
        mesh.points.push_back(p);
      }
      polygon.push_back(it->second);
    }
  }
  if (polygon.size() == 3) out.push_back({polygon[0], polygon[1], polygon[2]});
  if (polygon.size() != 4) return;
  // Of the two diagonals of the quad take the shorter: it avoids the flatter pair of triangles.
  auto at = [&](int i) { return mesh.points[static_cast<std::size_t>(polygon[static_cast<std::size_t>(i)])]; };
  const int d = (at(0) - at(2)).norm() <= (at(1) - at(3)).norm() ? 0 : 1;
  out.push_back({polygon[static_cast<std::size_t>(d)], polygon[static_cast<std::size_t>(d + 1)],
                 polygon[static_cast<std::size_t>(d + 2)]});
  out.push_back({polygon[static_cast<std::size_t>(d)], polygon[static_cast<std::size_t>(d + 2)],
                 polygon[static_cast<std::size_t>((d + 3) % 4)]});
}

void remove_unused_points(TriangleMesh& mesh) {
  std::vector<int> remap(mesh.points.size(), -1);
  std::vector<Vec3> points;
  for (auto& t : mesh.triangles) {
    for (int& v : t) {
      int& target = remap[static_cast<std::size_t>(v)];
      if (target < 0) {
        target = static_cast<int>(points.size());
        points.push_back(mesh.points[static_cast<std::size_t>(v)]);
      }
      v = target;
    }
  }
  mesh.points = std::move(points);
}

}  // namespace

void cut_ends(TriangleMesh& mesh, const std::vector<EndPlane>& planes) {
  if (planes.empty()) return;
  const std::vector<double> shortest = shortest_incident_edge(mesh);
  std::vector<std::unordered_map<int, double>> sides;
  for (const EndPlane& plane : planes) sides.push_back(snap_and_classify(mesh, plane, shortest));
  const TriangleAdjacency adjacency = triangle_adjacency(mesh);
  std::vector<int> end_of_triangle(mesh.triangles.size(), -1);
  for (std::size_t e = 0; e < planes.size(); ++e) {
    for (int f : tip_region(mesh, adjacency, sides[e], planes[e])) {
      int& owner = end_of_triangle[static_cast<std::size_t>(f)];
      if (owner >= 0) throw InternalError("example", "two end cuts overlap at " + format_position(planes[e].centre));
      owner = static_cast<int>(e);
    }
  }
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(mesh.triangles.size());
  std::unordered_map<std::uint64_t, int> crossings;
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) {
    const int e = end_of_triangle[static_cast<std::size_t>(f)];
    if (e < 0)
      triangles.push_back(mesh.triangles[static_cast<std::size_t>(f)]);
    else
      clip_triangle(mesh, f, sides[static_cast<std::size_t>(e)], planes[static_cast<std::size_t>(e)], crossings,
                    triangles);
  }
  mesh.triangles = std::move(triangles);
  remove_unused_points(mesh);
}

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point2 = Kernel::Point_2;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

bool inside_polygon(const std::vector<Point2>& polygon, const Point2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

double distance_to_polygon(const std::vector<Point2>& polygon, const Point2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++)
    best = std::min(best, std::sqrt(CGAL::squared_distance(p, Kernel::Segment_2(polygon[j], polygon[i]))));
  return best;
}

// Interior cap points: a jittered hexagonal lattice at the loop's edge length, kept clear of the
// loop so the triangles next to it are not slivers.
std::vector<Point2> lattice_points(const std::vector<Point2>& polygon, double spacing, std::mt19937& rng) {
  auto jitter = [&] { return spacing * 0.12 * (2.0 * (rng() / 4294967296.0) - 1.0); };
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const Point2& p : polygon) {
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  std::vector<Point2> points;
  const double row = spacing * std::sqrt(3.0) / 2.0;
  for (int j = 0; y0 + j * row <= y1; ++j) {
    for (int i = 0; x0 + i * spacing <= x1; ++i) {
      const Point2 p(x0 + (i + 0.5 * (j % 2)) * spacing + jitter(), y0 + j * row + jitter());
      if (inside_polygon(polygon, p) && distance_to_polygon(polygon, p) > 0.6 * spacing) points.push_back(p);
    }
  }
  return points;
}

void cap_loop(TriangleMesh& mesh, const std::vector<int>& loop, const EndPlane& plane, std::mt19937& rng) {
  // (e1, e2, normal) right-handed: counter-clockwise 2-D triangles face along the outward normal.
  const Vec3 helper = std::abs(plane.normal.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = plane.normal.cross(helper).normalized();
  const Vec3 e2 = plane.normal.cross(e1);
  std::vector<Point2> polygon;
  double perimeter = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec3 d = mesh.points[static_cast<std::size_t>(loop[i])] - plane.centre;
    polygon.emplace_back(d.dot(e1), d.dot(e2));
    perimeter += (mesh.points[static_cast<std::size_t>(loop[i])] -
                  mesh.points[static_cast<std::size_t>(loop[(i + 1) % loop.size()])])
                     .norm();
  }
  Cdt cdt;
  std::vector<Cdt::Vertex_handle> handles;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    handles.push_back(cdt.insert(polygon[i]));
    handles.back()->info() = loop[i];
  }
  for (std::size_t i = 0; i < loop.size(); ++i) cdt.insert_constraint(handles[i], handles[(i + 1) % loop.size()]);
  const std::vector<Point2> interior = lattice_points(polygon, perimeter / static_cast<double>(loop.size()), rng);
  for (const Point2& p : interior) {
    const auto v = cdt.insert(p);
    v->info() = static_cast<int>(mesh.points.size());
    mesh.points.push_back(plane.centre + p.x() * e1 + p.y() * e2);
  }
  // A self-crossing loop would make the CDT add intersection vertices that the wall does not have.
  ensure(cdt.number_of_vertices() == loop.size() + interior.size(), "example",
         "cap loop at " + format_position(plane.centre) + " is not a simple polygon");
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    const Point2 centroid = CGAL::centroid(f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point());
    if (!inside_polygon(polygon, centroid)) continue;
    mesh.triangles.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  }
}

}  // namespace

void cap_ends(TriangleMesh& mesh, const std::vector<EndPlane>& planes, unsigned seed) {
  const auto loops = boundary_loops(mesh, triangle_adjacency(mesh));
  std::mt19937 rng(seed);
  for (const EndPlane& plane : planes) {
    const std::vector<int>* match = nullptr;
    for (const auto& loop : loops) {
      Vec3 centre = Vec3::Zero();
      for (int v : loop) centre += mesh.points[static_cast<std::size_t>(v)];
      centre /= static_cast<double>(loop.size());
      if ((centre - plane.centre).norm() < 0.5 * plane.radius) match = &loop;
    }
    if (match == nullptr)
      throw InternalError("example", "no open end loop at " + format_position(plane.centre) + " to cap");
    for (int v : *match) {
      const double s = (mesh.points[static_cast<std::size_t>(v)] - plane.centre).dot(plane.normal);
      ensure(std::abs(s) < kPlaneTolerance * (1.0 + plane.centre.norm()), "example", "end loop is not planar");
    }
    cap_loop(mesh, *match, plane, rng);
  }
}

}  // namespace tubemesh::synth::detail
