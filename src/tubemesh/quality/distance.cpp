// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quality/distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/spatial_sort.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
using Node = CGAL::AABB_node<CGAL::AABB_traits<Kernel, Primitive>>;

// Finer than this many segments per triangle edge is never useful (and keeps counts in range).
constexpr int kMaxSubdivisions = 1 << 15;

Point to_point(const Vec3& p) {
  return {p.x(), p.y(), p.z()};
}

Vec3 to_vec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}

// The point of segment [a, b] nearest to q (a when the segment is a point).
Vec3 nearest_on_segment(const Vec3& a, const Vec3& b, const Vec3& q) {
  const Vec3 ab = b - a;
  const double length2 = ab.squaredNorm();
  return length2 > 0.0 ? Vec3(a + std::clamp((q - a).dot(ab) / length2, 0.0, 1.0) * ab) : a;
}

// The point of triangle abc nearest to q, by the region test of Ericson (Real-Time Collision
// Detection, 5.1.5): a few dot products, where CGAL's generic projection builds planes and
// orientation tests (it was the largest cost of every closest-point query, and it misses the
// nearest point of a flat triangle). On a flat or nearly flat triangle the region test's
// weights are rounding noise: there the nearest of its edges' points and its (on-triangle)
// face point is taken.
Vec3 nearest_on_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& q) {
  const Vec3 ab = b - a, ac = c - a, ap = q - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = q - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const Vec3 cp = q - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  const double area2 = va + vb + vc;  // |ab x ac|^2, up to rounding
  if (area2 > 1e-10 * ab.squaredNorm() * ac.squaredNorm()) {
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
    if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    return a + (vb / area2) * ab + (vc / area2) * ac;
  }
  Vec3 nearest = nearest_on_segment(a, b, q);
  for (const Vec3& candidate : {nearest_on_segment(b, c, q), nearest_on_segment(c, a, q)})
    if ((candidate - q).squaredNorm() < (nearest - q).squaredNorm()) nearest = candidate;
  if (va > 0.0 && vb > 0.0 && vc > 0.0) {
    const Vec3 face = a + (vb / area2) * ab + (vc / area2) * ac;
    if ((face - q).squaredNorm() < (nearest - q).squaredNorm()) nearest = face;
  }
  return nearest;
}

double squared_distance_to_box(const Point& p, const CGAL::Bbox_3& box) {
  double distance2 = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    const double outside = std::max({box.min(axis) - p[axis], p[axis] - box.max(axis), 0.0});
    distance2 += outside * outside;
  }
  return distance2;
}

// The nearest point of the tree's triangles to a query, searched nearest box first, for the
// tree's `traversal_with_priority`. CGAL 5.5's own closest-point search visits the two children
// of a node in a fixed order and tests every box against a sphere it constructs anew; descending
// into the nearer box first shrinks the search radius sooner, so far fewer boxes are opened.
class NearestFirstSearch {
 public:
  using Priority = double;  // higher first: the negated squared distance to the box

  NearestFirstSearch(const Point& query, const Point& hint, std::vector<Triangle>::const_iterator hint_triangle)
      : nearest_(hint), triangle_(hint_triangle), distance2_(CGAL::squared_distance(query, hint)) {}

  [[nodiscard]] bool go_further() const { return true; }
  void intersection(const Point& query, const Primitive& primitive) {
    const Triangle& t = primitive.datum();
    const Vec3 q = to_vec(query);
    const Vec3 candidate = nearest_on_triangle(to_vec(t[0]), to_vec(t[1]), to_vec(t[2]), q);
    const double distance2 = (candidate - q).squaredNorm();
    if (distance2 < distance2_) {
      distance2_ = distance2;
      nearest_ = to_point(candidate);
      triangle_ = primitive.id();
    }
  }
  [[nodiscard]] bool do_intersect(const Point& query, const Node& node) const {
    return squared_distance_to_box(query, node.bbox()) < distance2_;
  }
  [[nodiscard]] std::pair<bool, Priority> do_intersect_with_priority(const Point& query, const Node& node) const {
    const double distance2 = squared_distance_to_box(query, node.bbox());
    return {distance2 < distance2_, -distance2};
  }

  [[nodiscard]] const Point& nearest() const { return nearest_; }
  [[nodiscard]] std::vector<Triangle>::const_iterator triangle() const { return triangle_; }

 private:
  Point nearest_;
  std::vector<Triangle>::const_iterator triangle_;
  double distance2_;
};

void check_surface(const TriangleMesh& mesh, const char* role) {
  if (mesh.points.empty() || mesh.triangles.empty()) {
    throw InvalidInputError("quality", std::string("symmetric_hausdorff: the ") + role + " is empty (" +
                                           std::to_string(mesh.points.size()) + " points, " +
                                           std::to_string(mesh.triangles.size()) + " triangles)");
  }
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    if (!mesh.points[i].allFinite()) {
      throw InvalidInputError("quality", std::string("symmetric_hausdorff: point ") + std::to_string(i) + " of the " +
                                             role + " is not finite " + format_position(mesh.points[i]));
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int v : mesh.triangles[t]) {
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.points.size()) {
        throw InvalidInputError("quality", std::string("symmetric_hausdorff: triangle ") + std::to_string(t) +
                                               " of the " + role + " refers to point " + std::to_string(v) +
                                               ", but it has " + std::to_string(mesh.points.size()) + " points");
      }
    }
  }
}

std::array<Vec3, 3> corners(const TriangleMesh& mesh, std::size_t t) {
  const auto& tri = mesh.triangles[t];
  return {mesh.points[static_cast<std::size_t>(tri[0])], mesh.points[static_cast<std::size_t>(tri[1])],
          mesh.points[static_cast<std::size_t>(tri[2])]};
}

// Where `mesh` is sampled for a spacing: every vertex, every edge at `edge_segments` equal steps
// (an even number, once longer than the spacing) and every triangle on a barycentric grid of
// `triangle_segments` steps per edge (plus its centroid). Vertices and edge points are shared by
// the triangles around them, so they are measured once: on a mesh finer than the spacing, only
// its vertices are.
struct SamplePlan {
  std::vector<int> vertices;              // referenced by a triangle, each once
  std::vector<int> vertex_triangle;       // per vertex of the mesh: a triangle around it
  std::vector<std::array<int, 3>> edges;  // each once: lower index, higher, a triangle of it
  std::vector<int> edge_segments;         // per edge
  std::vector<int> triangle_segments;     // per triangle: by its longest edge (1: no inner sample)
  std::uint64_t samples = 0;
};

int segments_for(double length, double spacing) {
  const double segments = std::ceil(length / spacing);
  return segments >= kMaxSubdivisions ? kMaxSubdivisions : std::max(1, static_cast<int>(segments));
}

// Whether a triangle of n segments per edge gets its centroid as an extra sample: when it is
// larger than the spacing and the centroid is not already a grid point (n a multiple of 3).
bool extra_centroid(int n) {
  return n > 1 && n % 3 != 0;
}

// Inner grid points of a triangle of n segments per edge, and its extra centroid.
std::uint64_t inner_samples(int n) {
  const auto m = static_cast<std::uint64_t>(n);
  return (n <= 1 ? 0 : (m - 1) * (m - 2) / 2) + (extra_centroid(n) ? 1 : 0);
}

SamplePlan sample_plan(const TriangleMesh& mesh, double spacing, std::size_t max_samples) {
  SamplePlan plan;
  plan.vertex_triangle.assign(mesh.points.size(), -1);
  plan.edges.reserve(3 * mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      plan.vertex_triangle[static_cast<std::size_t>(tri[k])] = static_cast<int>(t);
      plan.edges.push_back(
          {std::min(tri[k], tri[(k + 1) % 3]), std::max(tri[k], tri[(k + 1) % 3]), static_cast<int>(t)});
    }
  }
  for (std::size_t v = 0; v < plan.vertex_triangle.size(); ++v)
    if (plan.vertex_triangle[v] >= 0) plan.vertices.push_back(static_cast<int>(v));
  tbb::parallel_sort(plan.edges.begin(), plan.edges.end());
  plan.edges.erase(std::unique(plan.edges.begin(), plan.edges.end(),
                               [](const auto& x, const auto& y) { return x[0] == y[0] && x[1] == y[1]; }),
                   plan.edges.end());
  std::vector<double> length(plan.edges.size());
  for (std::size_t e = 0; e < plan.edges.size(); ++e)
    length[e] = (mesh.points[static_cast<std::size_t>(plan.edges[e][0])] -
                 mesh.points[static_cast<std::size_t>(plan.edges[e][1])])
                    .norm();
  std::vector<double> longest(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto [a, b, c] = corners(mesh, t);
    longest[t] = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  }
  plan.edge_segments.resize(plan.edges.size());
  plan.triangle_segments.resize(mesh.triangles.size());
  for (int attempt = 0; attempt < 64; ++attempt) {
    plan.samples = plan.vertices.size();
    bool all_coarsest = true;
    for (std::size_t e = 0; e < length.size(); ++e) {
      // An even count puts a sample at the midpoint (where a chord is farthest from an arc).
      const int m = segments_for(length[e], spacing);
      plan.edge_segments[e] = m > 1 && m % 2 == 1 && m < kMaxSubdivisions ? m + 1 : m;
      plan.samples += static_cast<std::uint64_t>(plan.edge_segments[e] - 1);
      all_coarsest = all_coarsest && plan.edge_segments[e] == 1;
    }
    for (std::size_t t = 0; t < longest.size(); ++t) {
      plan.triangle_segments[t] = segments_for(longest[t], spacing);
      plan.samples += inner_samples(plan.triangle_segments[t]);
    }
    if (plan.samples <= max_samples || all_coarsest) break;
    spacing *= std::max(1.05, 1.01 * std::sqrt(static_cast<double>(plan.samples) / static_cast<double>(max_samples)));
  }
  return plan;
}

// The largest of `values`, 0 for none.
double max_of(const std::vector<double>& values) {
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

// The triangles of `mesh` with an AABB tree over them, ready for concurrent queries.
class SurfaceIndex {
 public:
  explicit SurfaceIndex(const TriangleMesh& mesh) {
    triangles_.reserve(mesh.triangles.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto [a, b, c] = corners(mesh, t);
      triangles_.emplace_back(to_point(a), to_point(b), to_point(c));
    }
    tree_.insert(triangles_.cbegin(), triangles_.cend());
    tree_.build();
    // The hints' kd-tree on the triangles' centroids, not on CGAL's default of each one's first
    // corner: those repeat (every vertex is the first corner of several triangles), which made
    // the build of a triangulated quad mesh's tree take three times as long.
    std::vector<Tree::Point_and_primitive_id> centroids;
    centroids.reserve(triangles_.size());
    for (auto t = triangles_.cbegin(); t != triangles_.cend(); ++t)
      centroids.emplace_back(CGAL::centroid((*t)[0], (*t)[1], (*t)[2]), t);
    tree_.accelerate_distance_queries(centroids.begin(), centroids.end());
    std::vector<double> edge2;
    edge2.reserve(triangles_.size());
    for (const Triangle& t : triangles_) edge2.push_back(CGAL::squared_distance(t[0], t[1]));
    std::nth_element(edge2.begin(), edge2.begin() + static_cast<std::ptrdiff_t>(edge2.size() / 2), edge2.end());
    hint_reach2_ = edge2[edge2.size() / 2];
  }
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  /// The nearest point to `query`, searched from a point of the surface and its triangle.
  [[nodiscard]] SurfacePoint nearest(const Point& query, const Point& hint,
                                     std::vector<Triangle>::const_iterator hint_triangle) const {
    NearestFirstSearch search(query, hint, hint_triangle);
    tree_.traversal_with_priority(query, search);
    return {to_vec(search.nearest()), triangle_index(search.triangle())};
  }
  [[nodiscard]] SurfacePoint nearest(const Point& query, const SurfacePoint& hint) const {
    return nearest(query, to_point(hint.point), primitive(hint.triangle));
  }
  /// The nearest point to `query`, searched from the kd-tree's hint.
  [[nodiscard]] SurfacePoint nearest(const Point& query) const {
    const auto [hint, triangle] = tree_.best_hint(query);
    return nearest(query, hint, triangle);
  }
  /// Squared median edge: a query this close to the last one takes its answer as the hint.
  [[nodiscard]] double hint_reach2() const { return hint_reach2_; }
  [[nodiscard]] int triangle_index(std::vector<Triangle>::const_iterator primitive) const {
    return static_cast<int>(primitive - triangles_.cbegin());
  }
  [[nodiscard]] int triangle_count() const { return static_cast<int>(triangles_.size()); }
  [[nodiscard]] std::vector<Triangle>::const_iterator primitive(int triangle) const {
    return triangles_.cbegin() + triangle;
  }

 private:
  std::vector<Triangle> triangles_;  // the tree points into this vector
  Tree tree_;
  double hint_reach2_ = 0.0;
};

// The indices of `points` in Hilbert order (CGAL's spatial sort): neighbours in the list are
// neighbours in space.
std::vector<std::size_t> spatial_order(const std::vector<Vec3>& points) {
  std::vector<Point> as_points;
  as_points.reserve(points.size());
  for (const Vec3& p : points) as_points.push_back(to_point(p));
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  using Traits = CGAL::Spatial_sort_traits_adapter_3<Kernel, CGAL::Pointer_property_map<Point>::type>;
  CGAL::spatial_sort(order.begin(), order.end(), Traits(CGAL::make_property_map(as_points)));
  return order;
}

}  // namespace

DistanceResult symmetric_hausdorff(const TriangleMesh& mesh, const TriangleMesh& reference,
                                   const DistanceOptions& options) {
  check_surface(mesh, "mesh");
  return symmetric_hausdorff(mesh, reference, SurfaceLocator(reference), options);
}

DistanceResult symmetric_hausdorff(const TriangleMesh& mesh, const TriangleMesh& reference,
                                   const SurfaceLocator& reference_locator, const DistanceOptions& options) {
  check_surface(mesh, "mesh");
  check_surface(reference, "reference");
  reference_locator.require_indexes(reference, "quality", "symmetric_hausdorff: the reference");
  if (!(options.relative_spacing > 0.0) || !std::isfinite(options.relative_spacing) || options.max_samples == 0) {
    throw InvalidInputError("quality",
                            "symmetric_hausdorff: relative_spacing must be positive "
                            "and finite and max_samples at least 1 (got " +
                                std::to_string(options.relative_spacing) + ", " + std::to_string(options.max_samples) +
                                ")");
  }
  const double diagonal = bounding_box(reference.points).diagonal();
  if (!(diagonal > 0.0)) {
    throw InvalidInputError("quality",
                            "symmetric_hausdorff: the reference's bounding box has a "
                            "zero diagonal (all its points coincide)");
  }
  const double spacing = options.relative_spacing * diagonal;

  DistanceResult result;
  const std::vector<Vec3> mesh_samples = sample_surface(mesh, spacing, options.max_samples).points;
  const std::vector<double> forward = reference_locator.distances(mesh_samples);
  result.forward = max_of(forward);
  {
    const SurfaceLocator to_mesh(mesh);
    const std::vector<Vec3> reference_samples = sample_surface(reference, spacing, options.max_samples).points;
    const std::vector<double> backward = to_mesh.distances(reference_samples);
    result.backward = max_of(backward);
    const bool forward_wins = result.forward >= result.backward;
    const auto& distances = forward_wins ? forward : backward;
    const auto& samples = forward_wins ? mesh_samples : reference_samples;
    if (!distances.empty())
      result.farthest = samples[std::max_element(distances.begin(), distances.end()) - distances.begin()];
  }
  result.hausdorff = std::max(result.forward, result.backward);
  result.relative = result.hausdorff / diagonal;
  return result;
}

SurfaceSamples sample_surface(const TriangleMesh& mesh, double spacing, std::size_t max_samples, bool with_vertices) {
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw InvalidInputError("quality",
                            "sample_surface: the spacing must be positive and finite, not " + std::to_string(spacing));
  const SamplePlan plan = sample_plan(mesh, spacing, max_samples);
  SurfaceSamples samples;
  samples.points.reserve(plan.samples);
  samples.triangle.reserve(plan.samples);
  const auto add = [&](const Vec3& p, int triangle) {
    samples.points.push_back(p);
    samples.triangle.push_back(triangle);
  };
  if (with_vertices)
    for (int v : plan.vertices)
      add(mesh.points[static_cast<std::size_t>(v)], plan.vertex_triangle[static_cast<std::size_t>(v)]);
  for (std::size_t e = 0; e < plan.edges.size(); ++e) {
    const int m = plan.edge_segments[e];
    const Vec3& a = mesh.points[static_cast<std::size_t>(plan.edges[e][0])];
    const Vec3 step = (mesh.points[static_cast<std::size_t>(plan.edges[e][1])] - a) / m;
    for (int k = 1; k < m; ++k) add(a + k * step, plan.edges[e][2]);
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int m = plan.triangle_segments[t];
    if (m <= 1) continue;
    const auto [a, b, c] = corners(mesh, t);
    const Vec3 u = (b - a) / m, v = (c - a) / m;
    if (extra_centroid(m)) add((a + b + c) / 3.0, static_cast<int>(t));
    for (int i = 1; i < m; ++i)
      for (int j = 1; i + j < m; ++j) add(a + i * u + j * v, static_cast<int>(t));
  }
  return samples;
}

struct SurfaceLocator::Index : SurfaceIndex {
  using SurfaceIndex::SurfaceIndex;
};

SurfaceLocator::SurfaceLocator(const TriangleMesh& surface) {
  check_surface(surface, "reference");
  index_ = std::make_unique<Index>(surface);
}

SurfaceLocator::~SurfaceLocator() = default;

void SurfaceLocator::require_indexes(const TriangleMesh& mesh, const std::string& stage,
                                     const std::string& role) const {
  if (static_cast<std::size_t>(index_->triangle_count()) != mesh.triangles.size())
    throw InvalidInputError(stage, role + "'s locator indexes " + std::to_string(index_->triangle_count()) +
                                       " triangles, but it has " + std::to_string(mesh.triangles.size()));
}

std::vector<SurfacePoint> SurfaceLocator::nearest(const std::vector<Vec3>& points,
                                                  const std::vector<SurfacePoint>* near) const {
  if (near && near->size() != points.size())
    throw InvalidInputError("quality", "nearest: " + std::to_string(near->size()) + " hints for " +
                                           std::to_string(points.size()) + " points");
  if (near)
    for (std::size_t i = 0; i < near->size(); ++i)
      if ((*near)[i].triangle < 0 || (*near)[i].triangle >= index_->triangle_count())
        throw InvalidInputError("quality", "nearest: hint " + std::to_string(i) + " names triangle " +
                                               std::to_string((*near)[i].triangle) + " of " +
                                               std::to_string(index_->triangle_count()));
  std::vector<SurfacePoint> found(points.size());
  if (near) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          found[i] = index_->nearest(to_point(points[i]), (*near)[i]);
                      });
  } else {
    search_in_spatial_order(points, [&](std::size_t i, const SurfacePoint& nearest) { found[i] = nearest; });
  }
  return found;
}

std::vector<double> SurfaceLocator::distances(const std::vector<Vec3>& points) const {
  std::vector<double> distance(points.size());
  search_in_spatial_order(
      points, [&](std::size_t i, const SurfacePoint& nearest) { distance[i] = (nearest.point - points[i]).norm(); });
  return distance;
}

template <class Answer>
void SurfaceLocator::search_in_spatial_order(const std::vector<Vec3>& points, const Answer& answer) const {
  // Queries in Hilbert order unless mostly in order already, so that each one's neighbour in the
  // list is its neighbour in space: the last answer is the hint when the last query lies within a
  // (median) edge of this one, the kd-tree's hint otherwise (a hint only prunes the search; the
  // answer is exact either way). Measured on gmsh_cerebral: a reach of half an edge left most
  // samples to the kd-tree; two edges did no better than one.
  std::size_t coherent = 0;
  for (std::size_t i = 1; i < points.size(); ++i)
    coherent += (points[i] - points[i - 1]).squaredNorm() < index_->hint_reach2();
  std::vector<std::size_t> order;
  if (2 * coherent >= points.size()) {  // mostly in order already (a surface's samples): sorting costs more
    order.resize(points.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
  } else {
    order = spatial_order(points);
  }
  // Each chunk starts from the kd-tree and carries its last answer, so the chunks must not depend
  // on the threads' timing: where two triangles are equally near, the hint decides which one is
  // named. The simple partitioner always cuts the same chunks.
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, order.size(), 256),
      [&](const tbb::blocked_range<std::size_t>& range) {
        SurfacePoint last;
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
          const std::size_t i = order[k];
          const Point query = to_point(points[i]);
          const bool near_last =
              k != range.begin() && (points[i] - points[order[k - 1]]).squaredNorm() < index_->hint_reach2();
          last = near_last ? index_->nearest(query, last) : index_->nearest(query);
          answer(i, last);
        }
      },
      tbb::simple_partitioner());
}

std::vector<double> point_distances(const std::vector<Vec3>& points, const TriangleMesh& reference) {
  return SurfaceLocator(reference).distances(points);
}

double max_point_distance(const std::vector<Vec3>& points, const TriangleMesh& reference) {
  return max_point_distance(points, SurfaceLocator(reference));
}

double max_point_distance(const std::vector<Vec3>& points, const SurfaceLocator& reference) {
  return max_of(reference.distances(points));
}

TriangleMesh triangulated(const QuadMesh& mesh) {
  TriangleMesh out;
  out.points = mesh.points;
  out.attributes.point_data = mesh.attributes.point_data;
  out.triangles.reserve(2 * mesh.quads.size());
  for (std::size_t q = 0; q < mesh.quads.size(); ++q) {
    const auto& quad = mesh.quads[q];
    for (int v : quad) {
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.points.size()) {
        throw InvalidInputError("quality", "triangulated: quad " + std::to_string(q) + " refers to point " +
                                               std::to_string(v) + ", but the mesh has " +
                                               std::to_string(mesh.points.size()) + " points");
      }
    }
    const auto p = [&](int k) -> const Vec3& {
      return mesh.points[static_cast<std::size_t>(quad[static_cast<std::size_t>(k)])];
    };
    if ((p(2) - p(0)).squaredNorm() <= (p(3) - p(1)).squaredNorm()) {
      out.triangles.push_back({quad[0], quad[1], quad[2]});
      out.triangles.push_back({quad[0], quad[2], quad[3]});
    } else {
      out.triangles.push_back({quad[0], quad[1], quad[3]});
      out.triangles.push_back({quad[1], quad[2], quad[3]});
    }
  }
  return out;
}

}  // namespace tubemesh
