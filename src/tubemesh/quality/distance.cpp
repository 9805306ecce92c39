// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quality/distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

// Finer than this many segments per triangle edge is never useful (and keeps counts in range).
constexpr int kMaxSubdivisions = 1 << 15;

Point to_point(const Vec3& p) {
  return {p.x(), p.y(), p.z()};
}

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

// Samples of one triangle split into n segments per edge: the barycentric grid plus the edge
// midpoints and the centroid (which the grid misses for some n).
std::uint64_t samples_per_triangle(int n) {
  const auto m = static_cast<std::uint64_t>(n);
  return (m + 1) * (m + 2) / 2 + 4;
}

// Segments per edge for every triangle of `mesh`, for a spacing of `spacing` or coarser when
// that would give more than `max_samples` samples.
std::vector<int> subdivisions(const TriangleMesh& mesh, double spacing, std::size_t max_samples) {
  std::vector<double> longest(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto [a, b, c] = corners(mesh, t);
    longest[t] = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  }
  std::vector<int> n(mesh.triangles.size(), 1);
  for (int attempt = 0; attempt < 64; ++attempt) {
    std::uint64_t total = 0;
    bool all_coarsest = true;
    for (std::size_t t = 0; t < longest.size(); ++t) {
      const double segments = std::ceil(longest[t] / spacing);
      n[t] = segments >= kMaxSubdivisions ? kMaxSubdivisions : std::max(1, static_cast<int>(segments));
      all_coarsest = all_coarsest && n[t] == 1;
      total += samples_per_triangle(n[t]);
    }
    if (total <= max_samples || all_coarsest) break;
    spacing *= std::max(1.05, 1.01 * std::sqrt(static_cast<double>(total) / static_cast<double>(max_samples)));
  }
  return n;
}

// Max over the samples of `mesh`'s triangles of the distance to the surface held by `tree`.
double max_distance(const TriangleMesh& mesh, const std::vector<int>& n, const Tree& tree) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 64), 0.0,
      [&](const tbb::blocked_range<std::size_t>& range, double best) {
        for (std::size_t t = range.begin(); t != range.end(); ++t) {
          const auto [a, b, c] = corners(mesh, t);
          bool first = true;
          Point hint;
          const auto measure = [&](const Vec3& p) {
            const Point q = to_point(p);
            hint = first ? tree.closest_point(q) : tree.closest_point(q, hint);
            first = false;
            best = std::max(best, std::sqrt(CGAL::squared_distance(q, hint)));
          };
          const int m = n[t];
          const Vec3 u = (b - a) / m, v = (c - a) / m;
          measure(a);
          measure(b);
          measure(c);
          for (int i = 0; i <= m; ++i)
            for (int j = 0; i + j <= m; ++j)
              if (i != m && j != m && (i | j) != 0) measure(a + i * u + j * v);  // corners exact
          measure(0.5 * (a + b));
          measure(0.5 * (b + c));
          measure(0.5 * (c + a));
          measure((a + b + c) / 3.0);
        }
        return best;
      },
      [](double x, double y) { return std::max(x, y); });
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
    tree_.accelerate_distance_queries();
  }
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  [[nodiscard]] const Tree& tree() const { return tree_; }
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
};

}  // namespace

DistanceResult symmetric_hausdorff(const TriangleMesh& mesh, const TriangleMesh& reference,
                                   const DistanceOptions& options) {
  check_surface(mesh, "mesh");
  check_surface(reference, "reference");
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
  {
    const SurfaceIndex to_reference(reference);
    result.forward = max_distance(mesh, subdivisions(mesh, spacing, options.max_samples), to_reference.tree());
  }
  {
    const SurfaceIndex to_mesh(mesh);
    result.backward = max_distance(reference, subdivisions(reference, spacing, options.max_samples), to_mesh.tree());
  }
  result.hausdorff = std::max(result.forward, result.backward);
  result.relative = result.hausdorff / diagonal;
  return result;
}

struct SurfaceLocator::Index : SurfaceIndex {
  using SurfaceIndex::SurfaceIndex;
};

SurfaceLocator::SurfaceLocator(const TriangleMesh& surface) {
  check_surface(surface, "reference");
  index_ = std::make_unique<Index>(surface);
}

SurfaceLocator::~SurfaceLocator() = default;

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
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        const Point query = to_point(points[i]);
                        const auto [point, primitive] =
                            near ? index_->tree().closest_point_and_primitive(
                                       query, {to_point((*near)[i].point), index_->primitive((*near)[i].triangle)})
                                 : index_->tree().closest_point_and_primitive(query);
                        found[i] = {Vec3(point.x(), point.y(), point.z()), index_->triangle_index(primitive)};
                      }
                    });
  return found;
}

std::vector<double> SurfaceLocator::distances(const std::vector<Vec3>& points) const {
  std::vector<double> distance(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i)
                        distance[i] = std::sqrt(index_->tree().squared_distance(to_point(points[i])));
                    });
  return distance;
}

std::vector<double> point_distances(const std::vector<Vec3>& points, const TriangleMesh& reference) {
  return SurfaceLocator(reference).distances(points);
}

double max_point_distance(const std::vector<Vec3>& points, const TriangleMesh& reference) {
  const std::vector<double> distance = point_distances(points, reference);
  return distance.empty() ? 0.0 : *std::max_element(distance.begin(), distance.end());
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
