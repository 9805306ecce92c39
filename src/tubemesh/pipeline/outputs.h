// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "tubemesh/hex/hex.h"
#include "tubemesh/hex/vessel_wall.h"
#include "tubemesh/pipeline/output_staging.h"

namespace tubemesh {

/// \brief What a run writes of its volume mesh, and which vessel end is the inlet.
struct OutputOptions {
  bool vtu = true;    ///< hex.vtu and boundary.vtp
  bool msh = true;    ///< hex.msh (Gmsh MSH 4.1)
  bool foam = false;  ///< openfoam/: a simpleFoam case around the mesh
  bool inp = false;   ///< hex.inp (Abaqus / CalculiX)
  bool exo = false;   ///< hex.exo (Exodus II)
  /// The inlet: vessel end K >= 1 (report.json's input.ends[K - 1], PatchId K); 0: the end of
  /// largest area (the lowest K of equal ones).
  int inlet = 0;
};

/// \brief The name of every boundary patch, by PatchId, the same in every file and in the
/// report: "walls" (0; not "wall", OpenFOAM's group of walls), the inlet "inlet", the other vessel
/// ends "outlet_1", "outlet_2", ... in the order of their PatchIds.
/// \throw InvalidInputError (stage "mesh") when `inlet` names no vessel end of the mesh
[[nodiscard]] std::vector<std::string> patch_names(const std::vector<EndPatch>& ends, int inlet);

/// \brief Every file and folder name a run of `tubemesh mesh` may write into OUTDIR, whatever its
/// options: what the next run removes first.
[[nodiscard]] const std::vector<std::string>& result_names();

/// \brief `mesh` (a mesh with `points`) taken by `frame` from the pipeline's working frame back
/// into the input's (PipelineResult::frame), as every file holds it.
template <typename Mesh>
[[nodiscard]] Mesh in_input_frame(Mesh mesh, const WorkingFrame& frame) {
  for (Vec3& p : mesh.points) p = frame.to_input(p);
  return mesh;
}
[[nodiscard]] CenterlineGraph in_input_frame(CenterlineGraph graph, const WorkingFrame& frame);

/// \brief Writes the hex mesh's files that `options` asks for into the staging folder, its points
/// in the input's frame.
void write_hex_files(OutputStaging& staging, const HexResult& hex, const OutputOptions& options,
                     const WorkingFrame& frame);

/// \brief Writes the vessel wall's files that `options` asks for (wall.vtu, wall.msh, wall.inp,
/// wall.exo; OpenFOAM's case is the lumen's only), its patches named by wall_patch_names, its
/// points in the input's frame.
void write_wall_files(OutputStaging& staging, const VesselWallResult& wall, const std::vector<std::string>& lumen_names,
                      const OutputOptions& options, const WorkingFrame& frame);

}  // namespace tubemesh
