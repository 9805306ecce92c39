// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {

/// \brief How densely `symmetric_hausdorff` samples the two surfaces.
struct DistanceOptions {
  /// Sample spacing on every triangle, relative to the bounding-box diagonal of the reference.
  double relative_spacing = 0.002;
  /// Per direction; beyond it the spacing is coarsened until the samples fit (but every vertex
  /// is always measured, so a huge mesh may still exceed it).
  std::size_t max_samples = 2'000'000;
};

/// \brief Both one-sided distances and their maximum.
struct DistanceResult {
  double forward = 0.0;          ///< max over the samples of `mesh` of the distance to `reference`
  double backward = 0.0;         ///< max over the samples of `reference` of the distance to `mesh`
  double hausdorff = 0.0;        ///< max(forward, backward)
  double relative = 0.0;         ///< hausdorff / bounding-box diagonal of `reference`
  Vec3 farthest = Vec3::Zero();  ///< the sample at the Hausdorff distance from the other surface
};

/// \brief Symmetric Hausdorff distance between two triangle surfaces, sampled densely.
///
/// Each surface is sampled at every vertex, along every edge and on a barycentric grid (with the
/// centroid) inside every triangle, at about `relative_spacing * diag(reference)` spacing, so
/// that every point of it is within one spacing of a sample; a triangle smaller than the spacing
/// is sampled at its vertices only. Each sample is measured once, its exact distance to the other
/// surface from a CGAL AABB tree. The result is a lower bound of the true Hausdorff distance that
/// converges to it as the spacing shrinks (error at most one spacing).
/// \pre both meshes have points and triangles, indices in range, finite coordinates
/// \throw InvalidInputError("quality", ...) when a mesh is empty or invalid, or when the
///        reference's bounding box has a zero diagonal
[[nodiscard]] DistanceResult symmetric_hausdorff(const TriangleMesh& mesh, const TriangleMesh& reference,
                                                 const DistanceOptions& options = {});

class SurfaceLocator;
/// \brief As above, with `reference` already indexed by `reference_locator` (built from it).
/// \throw InvalidInputError("quality", ...) also when the locator has another triangle count
[[nodiscard]] DistanceResult symmetric_hausdorff(const TriangleMesh& mesh, const TriangleMesh& reference,
                                                 const SurfaceLocator& reference_locator,
                                                 const DistanceOptions& options = {});

/// \brief Points spread over a triangle surface, each with a triangle it lies on.
struct SurfaceSamples {
  std::vector<Vec3> points;
  std::vector<int> triangle;  ///< per point; for a vertex or an edge's point, one of the triangles around it
};

/// \brief The samples `symmetric_hausdorff` measures: every point of `mesh` lies within `spacing`
/// of one. Every vertex once; every edge longer than the spacing at equal steps (its midpoint among
/// them); every triangle longer than it on a barycentric grid, with its centroid. When that gives
/// more than `max_samples`, the spacing is coarsened until it fits (the vertices always stay).
/// `with_vertices` false leaves the vertices out, for a caller that measures them itself.
/// \throw InvalidInputError("quality", ...) for a spacing that is not positive and finite
[[nodiscard]] SurfaceSamples sample_surface(const TriangleMesh& mesh, double spacing,
                                            std::size_t max_samples = DistanceOptions{}.max_samples,
                                            bool with_vertices = true);

/// \brief A point on a triangle surface and the triangle it lies in.
struct SurfacePoint {
  Vec3 point = Vec3::Zero();
  int triangle = -1;
};

/// \brief A triangle surface indexed for nearest-point queries (a CGAL AABB tree): built once,
/// then queried in parallel as often as wanted.
class SurfaceLocator {
 public:
  /// \throw InvalidInputError("quality", ...) when the surface is empty or invalid
  explicit SurfaceLocator(const TriangleMesh& surface);
  ~SurfaceLocator();
  SurfaceLocator(const SurfaceLocator&) = delete;
  SurfaceLocator& operator=(const SurfaceLocator&) = delete;

  /// The point of the surface nearest to each of `points`, and its triangle; `near`, when
  /// given, holds a point of this surface near each (such as this function's answer for a point
  /// close by), which speeds the search.
  /// \throw InvalidInputError when `near` has another size or names a triangle out of range
  [[nodiscard]] std::vector<SurfacePoint> nearest(const std::vector<Vec3>& points,
                                                  const std::vector<SurfacePoint>* near = nullptr) const;
  /// Each of `points`' exact distance to the surface.
  [[nodiscard]] std::vector<double> distances(const std::vector<Vec3>& points) const;
  /// Checks that this locator was built from `mesh` (by its triangle count), for a caller that
  /// was handed both.
  /// \throw InvalidInputError(stage, ...) naming `role` when the counts differ
  void require_indexes(const TriangleMesh& mesh, const std::string& stage, const std::string& role) const;

 private:
  /// Calls answer(i, nearest point to points[i]) for every i, searching in parallel.
  template <class Answer>
  void search_in_spatial_order(const std::vector<Vec3>& points, const Answer& answer) const;

  struct Index;
  std::unique_ptr<Index> index_;
};

/// \brief Each of `points`' exact distance to the surface `reference` (AABB tree, in parallel).
/// \throw InvalidInputError("quality", ...) when the reference is empty or invalid
[[nodiscard]] std::vector<double> point_distances(const std::vector<Vec3>& points, const TriangleMesh& reference);

/// \brief The largest distance from any of `points` to the surface `reference` (exact, by an
/// AABB tree): 0 up to rounding when every point lies on it.
/// \throw InvalidInputError("quality", ...) when the reference is empty or invalid
[[nodiscard]] double max_point_distance(const std::vector<Vec3>& points, const TriangleMesh& reference);
/// \brief As above, on a surface already indexed.
[[nodiscard]] double max_point_distance(const std::vector<Vec3>& points, const SurfaceLocator& reference);

/// \brief Each quad split into two triangles along its shorter diagonal (0-2 on a tie).
///
/// Quad q gives triangles 2q and 2q + 1; the points and point data are copied unchanged.
/// \throw InvalidInputError when a quad refers to a point index out of range
[[nodiscard]] TriangleMesh triangulated(const QuadMesh& mesh);

}  // namespace tubemesh
