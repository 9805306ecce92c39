// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief What a finite-volume solver checks of a hex mesh's faces, computed as OpenFOAM's
/// checkMesh does (face centres and area vectors from the triangles to the points' mean, cell
/// centres from the face pyramids), so that a mesh we pass is one its checks pass.
struct FaceChecks {
  std::size_t internal_faces = 0;
  std::size_t boundary_faces = 0;
  /// Faces used by more than two hexes, or by two in the same sense: the mesh is not a volume.
  std::size_t non_manifold_faces = 0;
  /// Degrees between an internal face's area vector and the line between its two cell centres.
  double max_non_orthogonality = 0.0;
  double mean_non_orthogonality = 0.0;          ///< of the mean cosine, as checkMesh's "average"
  std::size_t severely_non_orthogonal = 0;      ///< internal faces above kSevereNonOrthogonality
  std::size_t non_orthogonality_errors = 0;     ///< internal faces at 90 degrees or more (OpenFOAM fails them)
  Vec3 worst_non_orthogonal_at = Vec3::Zero();  ///< that face's centre
  /// OpenFOAM's face skewness: the face centre's distance from where the line between the cell
  /// centres crosses the face, over the face's reach in that direction.
  double max_skewness = 0.0;
  std::size_t skewed_faces = 0;        ///< faces above kHighSkewness (checkMesh fails them)
  Vec3 most_skewed_at = Vec3::Zero();  ///< the most skewed face's centre
  /// Faces that a solver cannot split into tetrahedra of positive volume with the cells on
  /// either side (checkMesh's "face tets"): neither from the face centre nor along a diagonal.
  std::size_t negative_face_tets = 0;
  Vec3 first_negative_face_tet_at = Vec3::Zero();  ///< that face's centre (the lowest face index)
  /// Cells with another face's centre not behind one face's plane (checkMesh's "concave cells").
  std::size_t concave_cells = 0;
  Vec3 first_concave_at = Vec3::Zero();  ///< that hex's corners' mean
  /// Cells whose internal faces' area vectors span space poorly (checkMesh's "small determinant",
  /// under kSmallDeterminant): a thin slab across the vessel with its wall face the only other.
  std::size_t small_determinant_cells = 0;
  Vec3 first_small_determinant_at = Vec3::Zero();
  /// The hexes on either side of the faces failing face tets, the concave ones and those of small
  /// determinant: sorted, once each.
  std::vector<int> failing_hexes;
};

/// \brief OpenFOAM's cell centre of a hex (VTK node order): the volume-weighted centroids of the
/// pyramids from its faces to the mean of their centres.
[[nodiscard]] Vec3 hex_centre(const std::vector<Vec3>& points, const std::array<int, 8>& hex);

/// \brief How well face `face` (of kHexFaces) of `hex` passes checkMesh's face-tets check, with
/// `hex`'s centre and, when given, the centre of the hex across it: the smallest volume, over the
/// cube of the face's mean edge, of the tetrahedra from its edges to its centre and to the cell
/// centres, or of the better of its two diagonal splits'; positive when it passes.
[[nodiscard]] double face_tets_margin(const std::vector<Vec3>& points, const std::array<int, 8>& hex, int face,
                                      const Vec3& centre, const Vec3* other_centre);

/// checkMesh's threshold of the cell determinant (primitiveMesh::checkCellDeterminant).
inline constexpr double kSmallDeterminant = 1e-3;

/// \brief checkMesh's cell determinant of `hex`: of the sum of the outer products of its internal
/// faces' area vectors (face f is internal when `across[f]` >= 0, as check_faces' `across` says),
/// each over their mean area, over a cube's; under kSmallDeterminant it fails.
[[nodiscard]] double cell_determinant(const std::vector<Vec3>& points, const std::array<int, 8>& hex,
                                      const int* across);

/// \brief checkMesh's concave cell (using face planes): another face's centre not behind the
/// plane of one of the hex's faces.
[[nodiscard]] bool is_concave(const std::vector<Vec3>& points, const std::array<int, 8>& hex);

/// OpenFOAM's checkMesh threshold for "highly skew faces" (primitiveMesh::skewThreshold_).
inline constexpr double kHighSkewness = 4.0;

/// OpenFOAM's checkMesh threshold for "severely non-orthogonal" faces, in degrees.
inline constexpr double kSevereNonOrthogonality = 70.0;

/// \brief Per hex * 6 + face (kHexFaces), the face's use by the hex on its other side (that hex
/// * 6 + its face), -1 where no other hex or more than one uses it.
[[nodiscard]] std::vector<int> faces_across(const std::vector<std::array<int, 8>>& hexes, std::size_t point_count);

/// \brief The checks of every face of `mesh` (VTK node order), in parallel; `across`, when
/// given, gets faces_across of the mesh (computed on the way).
/// \throw InvalidInputError when a hex refers to a point index out of range
[[nodiscard]] FaceChecks check_faces(const HexMesh& mesh, std::vector<int>* across = nullptr);

}  // namespace tubemesh
