// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <filesystem>

namespace tubemesh {

/// \brief Checks the counts a VTK XML file announces (Piece `NumberOf*`, DataArray
/// `NumberOfComponents` / `NumberOfTuples`) against the file size, before VTK allocates for them.
/// A value takes at least one byte, or 1/1100 of one when the file is compressed (zlib's limit).
/// \throw IoError (stage "read") naming the count when it cannot fit, or when it is not a number
void check_vtk_xml_counts(const std::filesystem::path& path, std::uintmax_t size);

}  // namespace tubemesh
