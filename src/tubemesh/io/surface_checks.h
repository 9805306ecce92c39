// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

// Pre-checks that read_polygon_soup runs before handing a file to VTK or CGAL.  Each throws
// IoError (stage "read") naming what is wrong, and returns when the reader may safely run.
namespace tubemesh::detail {

/// \brief Up to `count` first bytes of the file.
std::string read_prefix(const std::filesystem::path& path, std::size_t count);

/// \brief Binary STL must be exactly 84 + 50 n bytes; anything else must be ASCII text.
void check_stl(const std::filesystem::path& path, std::uintmax_t size);
/// \brief OFF header counts must fit the file, and every face's corners must be valid indices.
void check_off(const std::filesystem::path& path, std::uintmax_t size);
/// \brief Every OBJ face index (vertex, texture, normal) must name something defined before it.
void check_obj(const std::filesystem::path& path);
/// \brief A PLY header VTK can parse, counts that fit the file, and in-range face indices.
void check_ply(const std::filesystem::path& path, std::uintmax_t size);
/// \brief Legacy VTK counts that fit the file and cell sections with in-range point indices.
void check_legacy_vtk(const std::filesystem::path& path, std::uintmax_t size);

}  // namespace tubemesh::detail
