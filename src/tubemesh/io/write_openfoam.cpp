// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/io/write_openfoam.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <map>
#include <variant>

#include "tubemesh/core/error.h"
#include "tubemesh/io/file_writing.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "write";

std::string header(const std::string& object_class, const std::string& location, const std::string& object,
                   const std::string& note = "") {
  return "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       " + object_class + ";\n" +
         (note.empty() ? "" : "    note        \"" + note + "\";\n") + "    location    \"" + location +
         "\";\n    object      " + object + ";\n}\n// written by tubemesh " + TUBEMESH_VERSION + "\n\n";
}

/// One file of the case, written whole or not at all.
void write_file(const std::filesystem::path& path, const std::string& text) {
  PartFile file(path);
  file.stream() << text;
  file.commit();
}

std::array<int, 4> sorted(std::array<int, 4> key) {
  std::sort(key.begin(), key.end());
  return key;
}

struct Faces {
  std::vector<std::array<int, 4>> nodes;  // inner faces first, then each patch's in turn
  std::vector<int> owner;
  std::vector<int> neighbour;                    // inner faces only
  std::vector<std::pair<int, int>> patch_range;  // per patch: start face, count
};

/// Every hex face once: paired by their sorted corners (bucketed by the smallest corner), inner
/// faces from their lower cell in upper-triangular order, boundary faces by their quads' PatchId.
Faces assemble_faces(const HexMesh& hexes, const QuadMesh& boundary, const std::vector<int>& patch_of_quad,
                     const std::vector<FoamPatch>& patches) {
  const std::size_t cells = hexes.hexes.size(), points = hexes.points.size();
  const auto face_nodes = [&](std::size_t face) {
    const auto& hex = hexes.hexes[face / 6];
    std::array<int, 4> nodes{};
    for (int k = 0; k < 4; ++k) nodes[k] = hex[kHexFaces[face % 6][k]];
    return nodes;
  };
  std::vector<std::size_t> start(points + 1, 0);
  for (std::size_t face = 0; face < 6 * cells; ++face) {
    const std::array<int, 4> nodes = face_nodes(face);
    for (int v : nodes)
      if (v < 0 || static_cast<std::size_t>(v) >= points)
        throw InternalError(kStage, "OpenFOAM case: hex " + std::to_string(face / 6) + " has corner " +
                                        std::to_string(v) + " of " + std::to_string(points) + " points");
    ++start[*std::min_element(nodes.begin(), nodes.end()) + 1];
  }
  for (std::size_t v = 0; v < points; ++v) start[v + 1] += start[v];
  std::vector<std::size_t> bucket(6 * cells), fill(start.begin(), start.end() - 1);
  for (std::size_t face = 0; face < 6 * cells; ++face) {
    const std::array<int, 4> nodes = face_nodes(face);
    bucket[fill[*std::min_element(nodes.begin(), nodes.end())]++] = face;
  }
  // The boundary quads by their sorted corners.
  std::vector<std::pair<std::array<int, 4>, int>> quad_patch;
  quad_patch.reserve(boundary.quads.size());
  for (std::size_t q = 0; q < boundary.quads.size(); ++q)
    quad_patch.emplace_back(sorted(boundary.quads[q]), patch_of_quad[q]);
  std::sort(quad_patch.begin(), quad_patch.end());
  std::map<int, int> order;  // PatchId -> its place among the patches
  for (std::size_t p = 0; p < patches.size(); ++p) order[patches[p].patch_id] = static_cast<int>(p);

  std::vector<std::array<int, 3>> inner;                                        // owner, neighbour, face
  std::vector<std::vector<std::pair<int, std::size_t>>> outer(patches.size());  // per patch: owner, face
  std::size_t matched_quads = 0;
  for (std::size_t v = 0; v < points; ++v) {
    const std::size_t first = start[v], last = start[v + 1];
    for (std::size_t i = first; i < last; ++i) {
      const std::array<int, 4> key = sorted(face_nodes(bucket[i]));
      std::size_t twin = last;
      for (std::size_t j = first; j < last; ++j)
        if (j != i && sorted(face_nodes(bucket[j])) == key) {
          if (twin != last)
            throw InternalError(kStage, "OpenFOAM case: a face of hex " + std::to_string(bucket[i] / 6) +
                                            " is shared by more than two hexes");
          twin = j;
        }
      const int cell = static_cast<int>(bucket[i] / 6);
      if (twin != last) {
        const int other = static_cast<int>(bucket[twin] / 6);
        if (other == cell)
          throw InternalError(kStage, "OpenFOAM case: hex " + std::to_string(cell) + " has one face twice");
        if (cell < other) inner.push_back({cell, other, static_cast<int>(i)});
        continue;
      }
      const auto found = std::lower_bound(quad_patch.begin(), quad_patch.end(), std::make_pair(key, -1));
      if (found == quad_patch.end() || found->first != key)
        throw InternalError(kStage, "OpenFOAM case: a boundary face of hex " + std::to_string(cell) +
                                        " is not among the boundary quads");
      const auto place = order.find(found->second);
      if (place == order.end())
        throw InternalError(kStage,
                            "OpenFOAM case: boundary PatchId " + std::to_string(found->second) + " has no patch");
      outer[place->second].emplace_back(cell, i);
      ++matched_quads;
    }
  }
  if (matched_quads != boundary.quads.size())
    throw InternalError(kStage, "OpenFOAM case: " + std::to_string(boundary.quads.size()) + " boundary quads, " +
                                    std::to_string(matched_quads) + " boundary faces of the hexes");
  std::sort(inner.begin(), inner.end());
  Faces faces;
  faces.nodes.reserve(inner.size() + matched_quads);
  for (const auto& [owner, neighbour, i] : inner) {
    faces.nodes.push_back(face_nodes(bucket[i]));
    faces.owner.push_back(owner);
    faces.neighbour.push_back(neighbour);
  }
  for (auto& patch : outer) {
    std::sort(patch.begin(), patch.end());
    faces.patch_range.emplace_back(static_cast<int>(faces.nodes.size()), static_cast<int>(patch.size()));
    for (const auto& [owner, i] : patch) {
      faces.nodes.push_back(face_nodes(bucket[i]));
      faces.owner.push_back(owner);
    }
  }
  return faces;
}

void write_label_list(const std::filesystem::path& path, const std::string& header_text,
                      const std::vector<int>& labels) {
  PartFile file(path);
  {
    NumberWriter text(file.stream());
    text.text(header_text);
    text.number(labels.size()).text("\n(\n");
    for (int label : labels) text.number(label).text('\n');
    text.text(")\n");
  }
  file.commit();
}

void write_poly_mesh(const std::filesystem::path& dir, const HexMesh& hexes, const Faces& faces,
                     const std::vector<FoamPatch>& patches) {
  const std::string location = "constant/polyMesh";
  {
    PartFile file(dir / "points");
    {
      NumberWriter text(file.stream());
      text.text(header("vectorField", location, "points"));
      text.number(hexes.points.size()).text("\n(\n");
      for (const Vec3& p : hexes.points) {
        text.text('(').number(p.x()).text(' ').number(p.y()).text(' ').number(p.z()).text(")\n");
      }
      text.text(")\n");
    }
    file.commit();
  }
  {
    PartFile file(dir / "faces");
    {
      NumberWriter text(file.stream());
      text.text(header("faceList", location, "faces"));
      text.number(faces.nodes.size()).text("\n(\n");
      for (const auto& face : faces.nodes) {
        text.text("4(").number(face[0]).text(' ').number(face[1]).text(' ').number(face[2]).text(' ');
        text.number(face[3]).text(")\n");
      }
      text.text(")\n");
    }
    file.commit();
  }
  const std::string note =
      "nPoints:" + std::to_string(hexes.points.size()) + "  nCells:" + std::to_string(hexes.hexes.size()) +
      "  nFaces:" + std::to_string(faces.nodes.size()) + "  nInternalFaces:" + std::to_string(faces.neighbour.size());
  write_label_list(dir / "owner", header("labelList", location, "owner", note), faces.owner);
  write_label_list(dir / "neighbour", header("labelList", location, "neighbour", note), faces.neighbour);

  std::string boundary = header("polyBoundaryMesh", location, "boundary") + std::to_string(patches.size()) + "\n(\n";
  for (std::size_t p = 0; p < patches.size(); ++p) {
    boundary += "    " + patches[p].name + "\n    {\n        type            " + patches[p].type + ";\n";
    if (patches[p].type == "wall") boundary += "        inGroups        1(wall);\n";
    boundary += "        nFaces          " + std::to_string(faces.patch_range[p].second) +
                ";\n        startFace       " + std::to_string(faces.patch_range[p].first) + ";\n    }\n";
  }
  write_file(dir / "boundary", boundary + ")\n");

  // One cell zone per branch.
  for (const Field& field : hexes.attributes.cell_data) {
    const auto* branch = std::get_if<std::vector<std::int32_t>>(&field.values);
    if (field.name != "BranchId" || !branch || branch->size() != hexes.hexes.size()) continue;
    std::map<int, std::vector<int>> cells_of;
    for (std::size_t c = 0; c < branch->size(); ++c) cells_of[(*branch)[c]].push_back(static_cast<int>(c));
    PartFile file(dir / "cellZones");
    {
      NumberWriter text(file.stream());
      text.text(header("regIOobject", location, "cellZones"));
      text.number(cells_of.size()).text("\n(\n");
      for (const auto& [id, cells] : cells_of) {
        text.text("branch_" + std::to_string(id) + "\n{\n    type cellZone;\n    cellLabels List<label> ");
        text.number(cells.size()).text("\n(\n");
        for (int c : cells) text.number(c).text('\n');
        text.text(");\n}\n");
      }
      text.text(")\n");
    }
    file.commit();
  }
}

std::string number(double value) {
  char digits[32];
  return {digits, std::to_chars(digits, digits + sizeof digits, value).ptr};
}

void write_flow_files(const std::filesystem::path& dir, const std::vector<FoamPatch>& patches, const FoamFlow& flow) {
  std::string u =
      header("volVectorField", "0", "U") + "// A uniform velocity into the inlet carrying the flow rate (Reynolds " +
      number(flow.reynolds) + " on its equivalent diameter " + number(flow.diameter) +
      "); pressure 0 on the outlets.\n\ndimensions      [0 1 -1 0 0 0 0];\n\ninternalField   uniform (0 0 0);\n\n"
      "boundaryField\n{\n";
  std::string p = header("volScalarField", "0", "p") +
                  "// Kinematic pressure (pressure / density).\n\ndimensions      [0 2 -2 0 0 0 0];\n\n"
                  "internalField   uniform 0;\n\nboundaryField\n{\n";
  std::string flow_rates;
  for (const FoamPatch& patch : patches) {
    if (patch.type == "wall") {
      u += "    " + patch.name + "\n    {\n        type            noSlip;\n    }\n";
      p += "    " + patch.name + "\n    {\n        type            zeroGradient;\n    }\n";
      continue;
    }
    flow_rates += "    #includeFunc flowRatePatch(name=" + patch.name + ")\n";
    if (patch.name == flow.inlet) {
      u += "    " + patch.name +
           "\n    {\n        type            flowRateInletVelocity;\n        volumetricFlowRate " +
           number(flow.flow_rate) + ";\n        value           uniform (0 0 0);\n    }\n";
      p += "    " + patch.name + "\n    {\n        type            zeroGradient;\n    }\n";
    } else {
      u += "    " + patch.name +
           "\n    {\n        type            inletOutlet;\n        inletValue      uniform (0 0 0);\n"
           "        value           uniform (0 0 0);\n    }\n";
      p += "    " + patch.name +
           "\n    {\n        type            fixedValue;\n        value           uniform 0;\n    }\n";
    }
  }
  write_file(dir / "0" / "U", u + "}\n");
  write_file(dir / "0" / "p", p + "}\n");
  write_file(dir / "constant" / "transportProperties",
             header("dictionary", "constant", "transportProperties") +
                 "// Newtonian, nu set for the inlet's Reynolds number; scale it (and the inlet's flow rate) to "
                 "your fluid.\ntransportModel  Newtonian;\n\nnu              [0 2 -1 0 0 0 0] " +
                 number(flow.viscosity) + ";\n");
  write_file(dir / "constant" / "turbulenceProperties",
             header("dictionary", "constant", "turbulenceProperties") + "simulationType  laminar;\n");
  // Every kWriteEvery iterations, the latest kept: a run stopped before it converges (a
  // cluster's time limit; a million cells take about 500 iterations here) keeps its fields.
  constexpr int kWriteEvery = 100;
  write_file(dir / "system" / "controlDict",
             header("dictionary", "system", "controlDict") +
                 "application     simpleFoam;\n\nstartFrom       startTime;\nstartTime       0;\nstopAt          "
                 "endTime;\nendTime         " +
                 std::to_string(flow.max_iterations) +
                 ";\ndeltaT          1;\nwriteControl    timeStep;\nwriteInterval   " + std::to_string(kWriteEvery) +
                 ";\npurgeWrite      1;\nwriteFormat     ascii;\nwritePrecision  8;\nwriteCompression off;\n"
                 "timeFormat      general;\ntimePrecision   6;\nrunTimeModifiable true;\n\n"
                 "// The volumetric flow through every inlet and outlet (postProcessing/).\nfunctions\n{\n" +
                 flow_rates + "}\n");
  write_file(dir / "system" / "fvSchemes",
             header("dictionary", "system", "fvSchemes") +
                 "ddtSchemes\n{\n    default         steadyState;\n}\n\ngradSchemes\n{\n    default         Gauss "
                 "linear;\n    grad(U)         cellLimited Gauss linear 1;\n}\n\ndivSchemes\n{\n    default         "
                 "none;\n    div(phi,U)      bounded Gauss linearUpwind grad(U);\n    "
                 "div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n\n"
                 "// Limited corrections: the junctions' cells are up to 65 degrees non-orthogonal.\n"
                 "laplacianSchemes\n{\n    default         Gauss linear limited corrected 0.5;\n}\n\n"
                 "interpolationSchemes\n{\n    default         linear;\n}\n\nsnGradSchemes\n{\n    default         "
                 "limited corrected 0.5;\n}\n");
  write_file(dir / "system" / "fvSolution",
             header("dictionary", "system", "fvSolution") +
                 "solvers\n{\n    p\n    {\n        solver          GAMG;\n        smoother        GaussSeidel;\n"
                 "        tolerance       1e-8;\n        relTol          0.05;\n    }\n\n    U\n    {\n        solver  "
                 "        smoothSolver;\n        smoother        symGaussSeidel;\n        tolerance       1e-8;\n"
                 "        relTol          0.1;\n    }\n}\n\nSIMPLE\n{\n    consistent      yes;\n"
                 "    nNonOrthogonalCorrectors 1;\n    pRefCell        0;\n    pRefValue       0;\n    "
                 "residualControl\n    {\n        p               1e-5;\n"
                 "        U               1e-5;\n    }\n}\n\nrelaxationFactors\n{\n    equations\n    {\n"
                 "        U               0.9;\n    }\n}\n");
}

}  // namespace

void write_openfoam_case(const std::filesystem::path& case_dir, const HexMesh& hexes, const QuadMesh& boundary,
                         const std::vector<FoamPatch>& patches, const FoamFlow& flow) {
  std::vector<int> patch_of_quad(boundary.quads.size(), -1);
  for (const Field& field : boundary.attributes.cell_data)
    if (const auto* ids = std::get_if<std::vector<std::int32_t>>(&field.values);
        field.name == "PatchId" && ids && ids->size() == boundary.quads.size())
      patch_of_quad.assign(ids->begin(), ids->end());
  const Faces faces = assemble_faces(hexes, boundary, patch_of_quad, patches);
  const std::filesystem::path poly_mesh = case_dir / "constant" / "polyMesh";
  for (const auto& dir : {poly_mesh, case_dir / "0", case_dir / "system"}) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error) throw IoError(kStage, dir.string() + ": cannot create folder (" + error.message() + ")");
  }
  write_poly_mesh(poly_mesh, hexes, faces, patches);
  write_flow_files(case_dir, patches, flow);
}

}  // namespace tubemesh
