// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tubemesh/core/triangle_mesh.h"
#include "tubemesh/io/polygon_soup.h"
#include "tubemesh/repair/vessel_ends.h"

namespace tubemesh {

/// \brief User intent for repair on read; every length is relative to the bbox diagonal.
struct RepairOptions {
  double merge_tolerance = 1e-6;   ///< vertices closer than this (x diagonal) become one
  bool largest_component = false;  ///< keep the largest component instead of refusing several
  std::size_t minimum_triangles = 20;
  VesselEndOptions ends;
};

/// \brief One repair made to the input, as listed in report.json.
struct RepairRecord {
  std::string kind;   ///< "merge_vertices", "drop_degenerate_faces", ...
  std::size_t count;  ///< how many items it changed
  std::string detail;
};

struct RepairResult {
  TriangleMesh mesh;  ///< one manifold, consistently outward-oriented component
  std::vector<RepairRecord> repairs;
  std::vector<VesselEnd> ends;  ///< open boundary loops and flat caps
  std::size_t input_points = 0;
  std::size_t input_polygons = 0;
  double bbox_diagonal = 0.0;
  int genus = 0;  ///< of the surface with every vessel end closed
};

/// \brief Turns a polygon soup into a valid surface: triangulates polygons, merges coincident
/// vertices, drops degenerate and duplicate faces, orients consistently and outward, then
/// checks what cannot be repaired and finds the vessel ends.
/// \throw InvalidInputError (stage "repair") for NaN/Inf coordinates, a zero-size or
///        precision-starved bounding box, coordinates the file stored too coarsely for the
///        surface's edges (PolygonSoup::resolution: 32-bit floats far from the origin),
///        non-manifold edges or vertices, a non-orientable surface, several components (unless
///        `largest_component`), too few triangles, a surface that intersects itself (the count of
///        crossing triangle pairs and where; pairs only a few rings apart, a local fold, are a
///        repair record instead), a hole in a wall (VesselEnd::wall_reach over 3 radii).
[[nodiscard]] RepairResult repair_surface(const PolygonSoup& soup, const RepairOptions& options = {});

}  // namespace tubemesh
