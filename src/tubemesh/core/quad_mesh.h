// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief Indexed all-quad surface mesh; corners counter-clockwise seen from outside.
struct QuadMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 4>> quads;
  Attributes attributes;
};

/// \brief Indexed all-hex volume mesh in VTK node order (VTK_HEXAHEDRON = 12): corners 0-3 the
/// bottom face counter-clockwise seen from the top face 4-7, corner 4 + k above corner k.
struct HexMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 8>> hexes;
  Attributes attributes;
};

/// \brief A hex's six faces as corner indices in VTK node order, counter-clockwise seen from
/// outside the hex.
inline constexpr std::array<std::array<int, 4>, 6> kHexFaces = {
    {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};

/// \brief A hex's twelve edges as corner indices in VTK node order.
inline constexpr std::array<std::array<int, 2>, 12> kHexEdges = {
    {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};

/// \brief Per quad of `faces`, the hex of `hexes` it is a face of, whatever its corners' order
/// (-1: none; the last such hex when there are two).
[[nodiscard]] std::vector<int> face_owners(const std::vector<std::array<int, 8>>& hexes,
                                           const std::vector<std::array<int, 4>>& faces);

}  // namespace tubemesh
