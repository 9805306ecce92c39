// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/types.h"

namespace tubemesh {

/// Label of a point that lies inside the volume, and of one on a crease between two boundary
/// patches (a vessel end's rim); a point inside a boundary patch carries the patch's id (>= 0).
inline constexpr int kInteriorPoint = -1;
inline constexpr int kRimPoint = -2;

/// \brief Polyhedral cells (prisms, tetrahedra, hexahedra, ...) sharing faces: cell c's faces
/// are `data[offsets[c] .. offsets[c + 1])` as `k, v_1, ..., v_k` per face, each loop
/// counter-clockwise seen from outside the cell.
struct CellComplex {
  std::vector<Vec3> points;
  std::vector<int> point_label;  ///< kInteriorPoint, kRimPoint or the boundary patch
  std::vector<int> offsets{0};
  std::vector<int> data;
  std::vector<int> cell_branch;  ///< BranchId per cell

  [[nodiscard]] int cell_count() const { return static_cast<int>(offsets.size()) - 1; }
  void add_cell(const std::vector<std::vector<int>>& faces, int branch);
};

/// \brief The 8 corners of a hex in VTK order, as a cell of a complex.
[[nodiscard]] std::vector<std::vector<int>> hex_faces(const std::array<int, 8>& hex);

/// \brief The result of one step of solid subdivision: hexes only.
struct SubdividedMesh {
  std::vector<Vec3> points;
  std::vector<int> point_label;
  std::vector<std::array<int, 8>> hexes;  ///< VTK node order
  std::vector<int> hex_branch;
  std::vector<int> hex_parent;      ///< the cell each hex was split from
  QuadMesh boundary;                ///< the new boundary faces, outward; they index `points` (its own are empty)
  std::vector<int> boundary_patch;  ///< per boundary quad
};

/// \brief One step of Catmull-Clark solid subdivision: every cell is split linearly into one
/// hex per corner (its corner, the midpoints of its 3 edges there, the centroids of its 3 faces
/// there, its centroid), then each new point inside the volume moves to the mean of the centroids
/// of the hexes around it (Bajaj, Schaefer, Warren & Joy 2002); new points on the boundary follow
/// the Catmull-Clark surface rules of the boundary faces instead, with the edges between two
/// patches as infinitely sharp creases (the curve rule), so the boundary is the Catmull-Clark
/// refinement of the old boundary (OpenSubdiv's Catmark rules, boundaries as sharp edges).
/// \cite MacCracken & Joy 1996, Free-form deformations with lattices of arbitrary topology
/// \pre every corner of every cell has 3 edges in that cell (prisms, tetrahedra, hexahedra)
/// \throw InternalError when a corner has more edges, a face is shared by more than two cells or
/// the boundary is not a closed 2-manifold
[[nodiscard]] SubdividedMesh subdivide(const CellComplex& cells);

/// \brief The hexes of `mesh` as a complex, for the next step.
[[nodiscard]] CellComplex as_complex(SubdividedMesh mesh);

/// \brief The Catmull-Clark limit positions of the boundary's points (limit masks of the all-quad
/// boundary, creases by the curve rule); every other point as it is.
[[nodiscard]] std::vector<Vec3> limit_positions(const SubdividedMesh& mesh);

/// \brief Per point of `mesh`, the outward unit normal of the wall (boundary patch 0) there, from
/// the area vectors of its wall quads; zero off the wall.
[[nodiscard]] std::vector<Vec3> wall_normals(const SubdividedMesh& mesh);

/// \brief The largest distance of a boundary point of `mesh` from its Catmull-Clark limit
/// position.
[[nodiscard]] double max_limit_deviation(const SubdividedMesh& mesh);

}  // namespace tubemesh
