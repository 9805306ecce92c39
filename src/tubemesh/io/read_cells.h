// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <filesystem>

#include "tubemesh/core/quad_mesh.h"

namespace tubemesh {

/// \brief The hexahedra and quadrilaterals of a volume or surface mesh file.
struct CellMesh {
  HexMesh hexes;                ///< points shared with `quads`
  QuadMesh quads;               ///< same points as `hexes`
  std::size_t other_cells = 0;  ///< cells that are neither (triangles, lines, ...)
};

/// \brief Reads .vtu (VTK XML UnstructuredGrid), .vtp (VTK XML PolyData) or .msh (Gmsh MSH 4.1
/// ASCII) and keeps its hexahedra (VTK type 12 / Gmsh type 5) and quadrilaterals (9 / 3).
/// \throw IoError (stage "read") when the file cannot be read or parsed
[[nodiscard]] CellMesh read_cell_mesh(const std::filesystem::path& path);

}  // namespace tubemesh
