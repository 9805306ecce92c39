// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tubemesh/core/quad_mesh.h"

namespace tubemesh {

/// \brief The int cell data `name` of `count` cells; zeros when there is none of that size.
[[nodiscard]] std::vector<int> int_field(const Attributes& attributes, const std::string& name, std::size_t count);

/// \brief Per boundary quad, the hex whose face it is and that face's index into kHexFaces: what
/// the solver formats' side sets and face surfaces name.
/// \throw InternalError (naming `path`) when a quad is no hex face
[[nodiscard]] std::vector<std::pair<std::size_t, int>> boundary_quad_faces(const std::filesystem::path& path,
                                                                           const HexMesh& hexes,
                                                                           const QuadMesh& boundary);

/// \brief The boundary quads of every PatchId (cell data of `boundary`).
/// \throw InternalError (naming `path`) when a PatchId has no name in `patch_names`
[[nodiscard]] std::map<int, std::vector<std::size_t>> quads_by_patch(const std::filesystem::path& path,
                                                                     const QuadMesh& boundary,
                                                                     const std::vector<std::string>& patch_names);

}  // namespace tubemesh
