// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief What Verdict returns for a cell it cannot measure (an edge of length ~0): 1e30.
inline constexpr double kVerdictDegenerate = 1.0e30;

/// \brief Scaled Jacobian of a hexahedron, exactly as VTK 9.1's vtkMeshQuality (Verdict
/// `v_hex_scaled_jacobian`) computes it.
///
/// The minimum over the 8 corners and the centre of `det[a, b, c] / (|a| |b| |c|)`, with a, b, c
/// the three edges leaving the corner in VTK order (corner 0: 1-0, 3-0, 4-0, ...) and, at the
/// centre, the three axis vectors (sums of the four edges in each parametric direction).
/// +1 for a cube, negative when inverted.
/// \param corners the 8 corners in VTK_HEXAHEDRON node order
/// \return a value in [-1, 1]; `kVerdictDegenerate` (1e30) as soon as one of the 27 vectors has a
///         squared length <= 1e-30 (coincident corners), whatever the other corners give.
/// \cite Knupp 2000, Achieving finite element mesh quality via optimization of the Jacobian
///       matrix norm and associated quantities, IJNME 48:1165-1185
[[nodiscard]] double hex_scaled_jacobian(const std::array<Vec3, 8>& corners);

/// \brief Scaled Jacobian of a quadrilateral, exactly as VTK 9.1's vtkMeshQuality (Verdict
/// `v_quad_scaled_jacobian`) computes it.
///
/// The minimum over the 4 corners of `n . (e_{i-1} x e_i) / (|e_{i-1}| |e_i|)` with n the unit
/// normal at the centre, `(e0 - e2) x (e1 - e3)` normalised (zero when that vanishes).
/// Verdict's special cases are kept: when corner 3 equals corner 2 exactly, the triangle 0-1-2
/// is measured instead (`2/sqrt(3) |cross| / max edge-length product`, never negative, since
/// vtkMeshQuality gives Verdict no surface normals); when any edge is shorter than 1e-30, 0.
/// \param corners the 4 corners in order around the quad
/// \return a value in [-1, 1], or 0 for a quad with a zero-length edge
[[nodiscard]] double quad_scaled_jacobian(const std::array<Vec3, 4>& corners);

/// \brief `hex_scaled_jacobian` of every hex, computed in parallel; entry i belongs to hex i.
/// \throw InvalidInputError when a hex refers to a point index out of range
[[nodiscard]] std::vector<double> scaled_jacobians(const HexMesh& mesh);

/// \brief `quad_scaled_jacobian` of every quad, computed in parallel; entry i belongs to quad i.
/// \throw InvalidInputError when a quad refers to a point index out of range
[[nodiscard]] std::vector<double> scaled_jacobians(const QuadMesh& mesh);

/// \brief Order statistics of per-cell quality values.
struct QualitySummary {
  std::size_t count = 0;
  double min = 0.0;
  double median = 0.0;  ///< mean of the two middle values when count is even
  double max = 0.0;
  double fraction_above_half = 0.0;  ///< share of values > 0.5
  std::size_t inverted = 0;          ///< values <= 0
};

/// \brief Summary of `values`; all zero for an empty vector.
/// \throw InvalidInputError when a value is NaN
[[nodiscard]] QualitySummary summarize(std::vector<double> values);

}  // namespace tubemesh
