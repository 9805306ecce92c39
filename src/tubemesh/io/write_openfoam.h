// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tubemesh/core/quad_mesh.h"

namespace tubemesh {

/// \brief One boundary patch of an OpenFOAM case: the boundary quads of one PatchId.
struct FoamPatch {
  int patch_id = 0;
  std::string name;
  std::string type = "patch";  ///< "wall" (in OpenFOAM's group wall) or "patch"
};

/// \brief The steady laminar flow the case sets up: a uniform velocity into `inlet` carrying
/// `flow_rate`, pressure 0 on every other patch of type "patch", no slip on the walls.  Units are
/// the mesh's (flow rate in its units^3/s, viscosity in units^2/s).
struct FoamFlow {
  std::string inlet;          ///< the inlet's patch name; empty: no inflow (a closed vessel)
  double flow_rate = 0.0;     ///< volumetric, into the inlet
  double viscosity = 0.0;     ///< kinematic
  double reynolds = 0.0;      ///< on the inlet's diameter, for the files' comments
  double diameter = 0.0;      ///< the inlet's equivalent diameter, for the files' comments
  int max_iterations = 2000;  ///< SIMPLE iterations at most; it stops earlier at residuals of 1e-5
};

/// \brief Writes an OpenFOAM (v1912) case into `case_dir`: constant/polyMesh (points, faces,
/// owner, neighbour, boundary with the patches in the order given, cellZones `branch_<id>` from
/// the hexes' cell data BranchId), constant/transportProperties and turbulenceProperties, 0/U
/// and 0/p, and system/controlDict (simpleFoam, a flowRatePatch function object on every patch
/// but the walls), fvSchemes and fvSolution (SIMPLEC until every initial residual is under 1e-5).
/// Every face is oriented from its cells (out of the owner, the lower cell of an inner face), the
/// inner faces in upper-triangular order.
/// \pre `boundary` indexes the points of `hexes`; its quads are the faces of one hex each
/// \throw IoError (stage "write") when a file cannot be written; InternalError when a boundary
/// face of the hexes is not among the boundary quads, a quad is no hex face, or a PatchId has no
/// patch
void write_openfoam_case(const std::filesystem::path& case_dir, const HexMesh& hexes, const QuadMesh& boundary,
                         const std::vector<FoamPatch>& patches, const FoamFlow& flow);

}  // namespace tubemesh
