// SPDX-License-Identifier: GPL-3.0-or-later
// Private to synth/: the implicit function of a tube tree and its surface mesh.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "tubemesh/synth/tube_tree.h"

namespace tubemesh::synth::detail {

/// \brief Implicit function of a tube tree: negative inside.
///
/// Per shape (a branch, or a sphere): the hard min over its segments of (distance to the segment -
/// linearly interpolated radius); across shapes a polynomial smooth min with k = 0.3 x the smaller
/// radius, so junctions get a fillet.  Branches ending at a vessel end are extended 1.5 r past it,
/// so the rounded tip lies beyond the cut plane.
class TubeField {
 public:
  explicit TubeField(const TubeTree& tree);

  /// \brief Field value and the radius of the nearest shape (the sizing scale).
  struct Sample {
    double value = 1.0;
    double radius = 0.0;
  };

  [[nodiscard]] Sample sample(const Vec3& p) const;
  [[nodiscard]] const BoundingBox& bounds() const { return bounds_; }
  /// \brief Pairs (inside point, outside point) whose segments cross the surface, on every branch.
  [[nodiscard]] const std::vector<std::pair<Vec3, Vec3>>& seeds() const { return seeds_; }
  [[nodiscard]] double min_radius() const { return min_radius_; }

 private:
  struct Segment {
    Vec3 a;
    Vec3 b;
    double ra = 0.0;
    double rb = 0.0;
  };
  /// A run of consecutive segments inside a ball: one distance rules them all out when far.
  struct Chunk {
    Vec3 centre;
    double reach = 0.0;  ///< value >= |p - centre| - reach for every segment of the chunk
    std::size_t begin = 0;
    std::size_t end = 0;
  };
  struct Shape {
    std::vector<Segment> segments;
    std::vector<Chunk> chunks;
  };
  struct ChunkRef {
    int shape = 0;
    int chunk = 0;
  };

  void add_shape(std::vector<Segment> segments);
  void build_grid();
  void add_seeds(const TubeBranch& branch);
  [[nodiscard]] Sample shape_sample(const Shape& shape, const ChunkRef* begin, const ChunkRef* end,
                                    const Vec3& p) const;

  std::vector<Shape> shapes_;
  // Uniform grid: cell -> the chunks (grouped by shape) that can matter to a point in the cell.
  Vec3 grid_origin_;
  double cell_size_ = 1.0;
  std::array<int, 3> grid_dims_{};
  std::vector<int> cell_start_;
  std::vector<ChunkRef> cell_chunks_;
  std::vector<std::pair<Vec3, Vec3>> seeds_;
  BoundingBox bounds_;
  double min_radius_ = 0.0;
};

/// \brief The zero set of `field`, meshed by CGAL Mesh_3 with edges ~0.3 r / density; outward normals.
/// \throw InternalError when Mesh_3 produces no surface
TriangleMesh mesh_implicit_surface(const TubeField& field, double density);

}  // namespace tubemesh::synth::detail
