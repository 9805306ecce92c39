// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tubemesh/io/polygon_soup.h"

namespace tubemesh {

/// \brief File extensions `read_polygon_soup` accepts (lower case, with the dot).
[[nodiscard]] std::vector<std::string> readable_surface_extensions();

/// \brief Reads a surface file, choosing the reader by extension (case-insensitive):
/// .stl (ASCII, binary), .obj, .ply (ASCII, binary), .off, .vtp (VTK XML PolyData in every
/// encoding VTK writes), .vtk (legacy PolyData).  Polygons are returned as stored.
/// \throw IoError (stage "read") when the file is missing, unreadable, empty, malformed,
///        truncated, has an unknown extension or holds no polygon.
[[nodiscard]] PolygonSoup read_polygon_soup(const std::filesystem::path& path);

}  // namespace tubemesh
