// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief Points and polygons as a file gives them, before any repair.
struct PolygonSoup {
  std::vector<Vec3> points;
  std::vector<std::vector<int>> polygons;
  std::size_t ignored_cells = 0;  ///< vertices and lines, which a surface has no use for
  /// The step in which the file resolved the coordinates: the spacing of its number format at
  /// the largest coordinate (32-bit floats in STL, and what VTK's readers keep of OBJ, are
  /// coarse far from the origin); 0 when not read from a file.  It stays when the points move.
  double resolution = 0.0;
};

}  // namespace tubemesh
