// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/triangle_mesh.h"
#include "tubemesh/quality/distance.h"

namespace tubemesh {

/// \brief Curved point-normal triangles (Vlachos, Peters, Boyd and Mitchell 2001) over a triangle
/// mesh: over each triangle the cubic Bezier patch through its corners and tangent there to the
/// area-weighted vertex normals, a smooth surface the facets are chords of.
class PointNormalTriangles {
 public:
  /// Keeps a reference to `mesh`, which must outlive this.
  explicit PointNormalTriangles(const TriangleMesh& mesh);

  /// The patch of `flat.triangle` at the barycentric coordinates of `flat.point` (a point of that
  /// triangle); the flat point itself on a degenerate triangle.
  /// \pre flat.triangle indexes the mesh's triangles (as SurfaceLocator::nearest gives it)
  [[nodiscard]] Vec3 curved(const SurfacePoint& flat) const;

 private:
  const TriangleMesh& mesh_;
  std::vector<Vec3> normal_;  ///< per vertex
};

}  // namespace tubemesh
