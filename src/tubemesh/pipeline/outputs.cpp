// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/pipeline/outputs.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tubemesh/core/error.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/io/write_openfoam.h"

namespace tubemesh {
namespace {

/// The case's flow: Reynolds 100 on the inlet's equivalent diameter at a mean velocity of one
/// length unit per second, whatever the units (laminar and steady in any vessel).
constexpr double kReynolds = 100.0;

}  // namespace

const std::vector<std::string>& result_names() {
  static const std::vector<std::string> names{
      "report.json", "repaired.vtp", "centerline.vtp", "branches.vtp", "contours.vtp", "quad_initial.vtp",
      "surface.vtp", "hex.vtu",      "boundary.vtp",   "hex.msh",      "hex.inp",      "hex.exo",
      "openfoam",    "wall.vtu",     "wall.msh",       "wall.inp",     "wall.exo"};
  return names;
}

std::vector<std::string> patch_names(const std::vector<EndPatch>& ends, int inlet) {
  int most = 0;
  for (const EndPatch& end : ends) most = std::max(most, end.patch);
  std::vector<std::string> names(most + 1);
  names[0] = "walls";
  if (ends.empty()) return names;
  if (inlet < 0 || inlet > most ||
      (inlet > 0 && std::none_of(ends.begin(), ends.end(), [&](const EndPatch& end) { return end.patch == inlet; })))
    throw InvalidInputError(
        "mesh", "--inlet " + std::to_string(inlet) + ": the mesh has vessel ends 1 to " + std::to_string(most));
  if (inlet == 0) {
    const EndPatch* largest = &ends.front();
    for (const EndPatch& end : ends)
      if (end.area > largest->area || (end.area == largest->area && end.patch < largest->patch)) largest = &end;
    inlet = largest->patch;
  }
  std::vector<int> patches;
  for (const EndPatch& end : ends) patches.push_back(end.patch);
  std::sort(patches.begin(), patches.end());
  int outlet = 0;
  for (int patch : patches) names[patch] = patch == inlet ? "inlet" : "outlet_" + std::to_string(++outlet);
  return names;
}

CenterlineGraph in_input_frame(CenterlineGraph graph, const WorkingFrame& frame) {
  for (CenterlineNode& node : graph.nodes) node.position = frame.to_input(node.position);
  return graph;
}

void write_hex_files(OutputStaging& staging, const HexResult& hex, const OutputOptions& options,
                     const WorkingFrame& frame) {
  const std::vector<std::string> names = patch_names(hex.ends, options.inlet);
  const HexMesh mesh = in_input_frame(hex.mesh, frame);
  if (options.vtu) {
    write_vtu(staging.file("hex.vtu"), mesh);
    write_vtp(staging.file("boundary.vtp"), in_input_frame(compact_boundary(hex), frame));
  }
  if (options.msh) write_msh(staging.file("hex.msh"), mesh, hex.boundary, names);
  if (options.inp) write_inp(staging.file("hex.inp"), mesh, hex.boundary, names);
  if (options.exo) write_exodus(staging.file("hex.exo"), mesh, hex.boundary, names);
  if (options.foam) {
    std::vector<FoamPatch> patches;
    FoamFlow flow;
    flow.viscosity = hex.diagonal / kReynolds;  // without an inlet nothing flows
    // The inlet first, the outlets in order, the walls last.
    const auto inlet = std::find(names.begin(), names.end(), "inlet");
    for (const EndPatch& end : hex.ends)
      if (names[end.patch] == "inlet") {
        flow.inlet = "inlet";
        flow.diameter = 2.0 * std::sqrt(end.area / std::numbers::pi);
        flow.flow_rate = end.area;  // a mean velocity of 1
        flow.viscosity = flow.diameter / kReynolds;
        flow.reynolds = kReynolds;
      }
    if (inlet != names.end()) patches.push_back({static_cast<int>(inlet - names.begin()), "inlet", "patch"});
    for (std::size_t id = 1; id < names.size(); ++id)
      if (!names[id].empty() && names[id] != "inlet") patches.push_back({static_cast<int>(id), names[id], "patch"});
    patches.push_back({0, names[0], "wall"});
    write_openfoam_case(staging.folder("openfoam"), mesh, hex.boundary, patches, flow);
  }
}

void write_wall_files(OutputStaging& staging, const VesselWallResult& wall, const std::vector<std::string>& lumen_names,
                      const OutputOptions& options, const WorkingFrame& frame) {
  const std::vector<std::string> names = wall_patch_names(lumen_names);
  const HexMesh mesh = in_input_frame(wall.mesh, frame);
  if (options.vtu) write_vtu(staging.file("wall.vtu"), mesh);
  if (options.msh) write_msh(staging.file("wall.msh"), mesh, wall.boundary, names);
  if (options.inp) write_inp(staging.file("wall.inp"), mesh, wall.boundary, names);
  if (options.exo) write_exodus(staging.file("wall.exo"), mesh, wall.boundary, names);
}

}  // namespace tubemesh
