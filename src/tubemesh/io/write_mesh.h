// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {

// Every writer writes to "<path>.part" and renames it at the end, so a failed write never leaves
// a file that looks finished.  All throw IoError (stage "write") when the file cannot be written.

/// \brief VTK XML PolyData (.vtp) of triangles, with the mesh's point and cell data.
void write_vtp(const std::filesystem::path& path, const TriangleMesh& mesh);
/// \brief VTK XML PolyData (.vtp) of quads, with the mesh's point and cell data.
void write_vtp(const std::filesystem::path& path, const QuadMesh& mesh);
/// \brief VTK XML PolyData (.vtp) of the centerline: one polyline per edge, point data `Radius`
/// and `NodeType`, cell data `BranchId`.
void write_vtp(const std::filesystem::path& path, const CenterlineGraph& centerline);
/// \brief VTK XML PolyData (.vtp) of line segments, with the given point and cell data.
void write_vtp_lines(const std::filesystem::path& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<int, 2>>& segments, const Attributes& attributes);
/// \brief VTK XML UnstructuredGrid (.vtu) of hexahedra (VTK type 12) with point and cell data.
void write_vtu(const std::filesystem::path& path, const HexMesh& mesh);

/// \brief Binary STL of the triangles.
void write_stl(const std::filesystem::path& path, const TriangleMesh& mesh);
/// \brief Wavefront OBJ of the triangles.
void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh);
/// \brief Wavefront OBJ of the quads.
void write_obj(const std::filesystem::path& path, const QuadMesh& mesh);
/// \brief A triangle surface in the format its extension names (.stl, .obj, .vtp).
void write_surface(const std::filesystem::path& path, const TriangleMesh& mesh);

/// \brief Gmsh MSH 4.1 (ASCII) of a hex mesh and its boundary quads.  Hexes are grouped into one
/// physical volume per `BranchId` (cell data of `hexes`, named "branch_<id>"); boundary quads into
/// physical surfaces by `PatchId` (cell data of `boundary`), named `patch_names[PatchId]`.
/// \pre both meshes share `hexes.points` (boundary quads index the hex mesh's points)
/// \throw InternalError when a PatchId has no name
void write_msh(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
               const std::vector<std::string>& patch_names);

/// \brief Abaqus / CalculiX input (.inp) of a hex mesh: nodes (set NALL) and C3D8 elements
/// numbered from 1 in the mesh's order, one element set `branch_<id>` per `BranchId` and EALL;
/// per boundary patch a node set and an element-face surface named `patch_names[PatchId]`
/// (the surface's faces S1..S6 in C3D8's numbering).
/// \pre `boundary` indexes the points of `hexes`; its quads are faces of one hex each
/// \throw InternalError when a boundary quad is no hex face or a PatchId has no name
void write_inp(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
               const std::vector<std::string>& patch_names);

/// \brief Exodus II (.exo, through libexodusii) of a hex mesh: one HEX8 element block per
/// `BranchId` named `branch_<id>` (elements numbered block by block), and per boundary patch a
/// side set and a node set named `patch_names[PatchId]`.
/// \pre `boundary` indexes the points of `hexes`; its quads are faces of one hex each
/// \throw IoError when the library cannot write the file; InternalError as write_inp
void write_exodus(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
                  const std::vector<std::string>& patch_names);

}  // namespace tubemesh
