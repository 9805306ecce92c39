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
};

}  // namespace tubemesh
