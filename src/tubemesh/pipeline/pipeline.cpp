// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/pipeline/pipeline.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <optional>

#include "tubemesh/core/alongside.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/pipeline/output_staging.h"
#include "tubemesh/pipeline/outputs.h"
#include "tubemesh/pipeline/report.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

const std::vector<std::pair<Stage, std::string>>& stage_names() {
  static const std::vector<std::pair<Stage, std::string>> names = {{Stage::repair, "repair"},
                                                                   {Stage::centerline, "centerline"},
                                                                   {Stage::decomposition, "decomposition"},
                                                                   {Stage::parameterization, "parameterization"},
                                                                   {Stage::quad, "quad"},
                                                                   {Stage::surface, "surface"},
                                                                   {Stage::hex, "hex"}};
  return names;
}

/// The repaired surface with cell data `VesselEndId`: 0 on the wall, k on the triangles of cap k.
TriangleMesh labelled_surface(const RepairResult& repaired, const WorkingFrame& frame) {
  TriangleMesh mesh = in_input_frame(repaired.mesh, frame);
  std::vector<std::int32_t> end_id(mesh.triangles.size(), 0);
  for (std::size_t k = 0; k < repaired.ends.size(); ++k)
    for (int f : repaired.ends[k].cap_triangles) end_id[f] = static_cast<std::int32_t>(k + 1);
  mesh.attributes.cell_data.push_back({"VesselEndId", end_id});
  return mesh;
}

/// The decomposed surface with cell data `BranchId` (and `BlindCap`: 1 on a blind end's disk).
TriangleMesh branch_surface(const DecompositionResult& decomposition, const WorkingFrame& frame) {
  TriangleMesh mesh = in_input_frame(decomposition.mesh, frame);
  std::vector<std::int32_t> branch(decomposition.triangle_branch.begin(), decomposition.triangle_branch.end());
  std::vector<std::int32_t> cap(decomposition.triangle_is_cap.begin(), decomposition.triangle_is_cap.end());
  mesh.attributes.cell_data = {{"BranchId", branch}, {"BlindCap", cap}};
  return mesh;
}

/// Every contour edge as a line, cell data `BranchId` (the patch it bounds) and `NeighbourId`
/// (the branch across it; -1 at an open end).
void write_contours(const std::filesystem::path& path, const DecompositionResult& decomposition,
                    const WorkingFrame& frame) {
  std::vector<Vec3> points;
  std::vector<std::array<int, 2>> segments;
  std::vector<std::int32_t> branch;
  std::vector<std::int32_t> neighbour;
  std::map<int, int> index;
  auto point = [&](int v) {
    const auto [it, added] = index.emplace(v, static_cast<int>(points.size()));
    if (added) points.push_back(frame.to_input(decomposition.mesh.points[v]));
    return it->second;
  };
  for (int b = 0; b < static_cast<int>(decomposition.branches.size()); ++b)
    for (const Contour& contour : decomposition.branches[b].contours)
      for (const ContourSegment& s : contour.segments)
        for (std::size_t i = 0; i + 1 < s.points.size(); ++i) {
          segments.push_back({point(s.points[i]), point(s.points[i + 1])});
          branch.push_back(b);
          neighbour.push_back(s.neighbour);
        }
  Attributes attributes;
  attributes.cell_data = {{"BranchId", branch}, {"NeighbourId", neighbour}};
  write_vtp_lines(path, points, segments, attributes);
}

void report_repairs(const RepairResult& repaired, Progress& progress) {
  for (const RepairRecord& r : repaired.repairs)
    progress.warning("repair: " + r.detail + ": " + std::to_string(r.count));
  std::size_t open = 0;
  for (const VesselEnd& end : repaired.ends) open += end.kind == VesselEnd::Kind::open ? 1 : 0;
  progress.note("repair: " + std::to_string(repaired.mesh.triangles.size()) + " triangles, " + std::to_string(open) +
                " open end(s), " + std::to_string(repaired.ends.size() - open) + " flat cap(s), genus " +
                std::to_string(repaired.genus));
}

/// Runs one stage, with progress lines and its time recorded.
template <typename Run>
auto timed(const std::string& stage, Progress& progress, Timings& timings, Run run) {
  progress.stage_started(stage);
  const Stopwatch clock;
  auto result = run();
  timings.emplace_back(stage, clock.seconds());
  progress.stage_finished(stage, timings.back().second);
  return result;
}

/// "N of M quads inverted, the worst (...) at (x, y, z)", or "" when none is.
std::string inverted_quads(const QuadMesh& quads) {
  const std::vector<double> jacobian = scaled_jacobians(quads);
  const QualitySummary quality = summarize(jacobian);
  if (quality.inverted == 0) return "";
  const auto worst = std::min_element(jacobian.begin(), jacobian.end());
  Vec3 centre = Vec3::Zero();
  for (int v : quads.quads[worst - jacobian.begin()]) centre += quads.points[v] / 4.0;
  char text[120];
  std::snprintf(text, sizeof text, "%zu of %zu quads inverted, the worst (scaled Jacobian %.3f) at ", quality.inverted,
                quads.quads.size(), *worst);
  return text + format_position(centre);
}

/// Refuses surfaces that cannot be a vessel tree or pipe network.
void check_tubular(const RepairResult& repaired) {
  if (repaired.ends.empty())
    throw NotMeshableError("repair",
                           "no tubular structure: no vessel end found (no open boundary loop and no flat "
                           "cap) on a closed surface of genus " +
                               std::to_string(repaired.genus));
  // A vessel tree has at most about as many loops as ends (each anastomosis joins two vessels
  // that lead somewhere); a surface with more handles than ends is a CAD part, not a network.
  if (repaired.genus > static_cast<int>(repaired.ends.size()))
    throw NotMeshableError("repair", "surface of genus " + std::to_string(repaired.genus) + " with only " +
                                         std::to_string(repaired.ends.size()) +
                                         " vessel end(s): more loops than ends, not a tubular structure");
}

/// The surface stage's notes and warnings: densifications, rows added, a fit left far.
void report_surface(const RefinedSurface& surface, const SurfaceOptions& options, Progress& progress) {
  if (surface.densifications > 0) {
    std::string branches;
    double most = 1.0;
    for (std::size_t b = 0; b < surface.branch_density.size(); ++b)
      if (surface.branch_density[b] > 1.0) {
        branches += (branches.empty() ? "" : ", ") + std::to_string(b);
        most = std::max(most, surface.branch_density[b]);
      }
    char message[120];
    std::snprintf(message, sizeof message, "surface: parameterized %d more time(s), up to %.3g x denser on branch(es) ",
                  surface.densifications, most);
    progress.note(message + branches + ", where rows left the fit far");
  }
  if (!surface.densification_stopped.empty())
    progress.warning("surface: a denser parameterization failed, the fit stays as it was: " +
                     surface.densification_stopped);
  if (surface.inserted_rows > 0)
    progress.note("surface: " + std::to_string(surface.inserted_rows) + " row(s) added in " +
                  std::to_string(surface.rounds) + " round(s) where the fit strayed from the input");
  if (options.max_distance > 0.0 && surface.max_quad_error_relative > options.max_distance) {
    char message[200];
    std::snprintf(message, sizeof message,
                  "surface: the fit stays up to %.2f %% of the diagonal from the input, above the target "
                  "%.2f %%, after %d round(s) of added rows and %d densification(s)",
                  100.0 * surface.max_quad_error_relative, 100.0 * options.max_distance, surface.rounds,
                  surface.densifications);
    progress.warning(message);
  }
}

/// How badly a volume folds: its inverted hexes, then its faces a solver cannot split into
/// tetrahedra of positive volume. Zero for both: it does not.
std::pair<std::size_t, std::size_t> fold_count(const HexResult& hex) {
  return {hex.quality.inverted, hex.faces.negative_face_tets};
}

bool folds(const HexResult& hex) {
  return fold_count(hex) != std::pair<std::size_t, std::size_t>{0, 0};
}

/// "N inverted hexes (the worst J at (x, y, z)), M faces with negative tetrahedra".
std::string folding(const HexResult& hex) {
  const auto [inverted, face_tets] = fold_count(hex);
  std::string text = std::to_string(inverted) + " inverted hex(es)";
  if (inverted > 0) {
    const auto worst = std::min_element(hex.scaled_jacobian.begin(), hex.scaled_jacobian.end());
    Vec3 centre = Vec3::Zero();
    for (int v : hex.mesh.hexes[worst - hex.scaled_jacobian.begin()]) centre += hex.mesh.points[v] / 8.0;
    char worst_text[64];
    std::snprintf(worst_text, sizeof worst_text, " (the worst %.3f at ", *worst);
    text += worst_text + format_position(centre) + ")";
  }
  return text + ", " + std::to_string(face_tets) + " face(s) with negative tetrahedra";
}

/// The stages a second core re-runs, kept to restore them when it does no better.
struct VolumeRun {
  std::optional<ParameterizationResult> parameterization;
  std::optional<QuadResult> quad;
  std::optional<RefinedSurface> surface;
  std::optional<HexResult> hex;
  nlohmann::json report;
};

}  // namespace

std::vector<Stage> available_stages() {
  return {Stage::repair,  Stage::centerline, Stage::decomposition, Stage::parameterization, Stage::quad,
          Stage::surface, Stage::hex};
}

std::string stage_name(Stage stage) {
  for (const auto& [s, name] : stage_names())
    if (s == stage) return name;
  return "unknown";
}

std::optional<Stage> parse_stage(const std::string& name) {
  for (const auto& [s, n] : stage_names())
    if (n == name) return s;
  return std::nullopt;
}

PipelineResult run_pipeline(const std::filesystem::path& input, const std::filesystem::path& output_dir,
                            const PipelineOptions& options, Progress& progress) {
  const std::vector<Stage> available = available_stages();
  const Stage last = options.stop_after.value_or(available.back());
  if (std::find(available.begin(), available.end(), last) == available.end())
    throw InvalidInputError("mesh", "stage '" + stage_name(last) + "' is not implemented in this version; available: " +
                                        stage_name(available.front()) + " to " + stage_name(available.back()));
  // The earlier run's results go first, but never the input itself (an earlier surface.vtp
  // meshed again into the same folder).
  std::vector<std::string> earlier = result_names();
  std::error_code same_error;
  if (std::filesystem::equivalent(input.parent_path().empty() ? "." : input.parent_path(), output_dir, same_error))
    earlier.erase(std::remove(earlier.begin(), earlier.end(), input.filename().string()), earlier.end());
  OutputStaging staging(output_dir, earlier);
  const Stopwatch total;
  PipelineResult result;
  Timings timings;

  // The stages work in the model's own frame (working_frame: centred, turned to its principal
  // axes), so that where it sits and how it is turned do not change the mesh; the files, the
  // report and the messages are in the input's.
  WorkingFrame& frame = result.frame;
  std::optional<ShownFrame> shown;
  result.repaired = timed("repair", progress, timings, [&] {
    PolygonSoup soup = read_polygon_soup(input);
    frame = working_frame(soup.points, soup.polygons);
    for (Vec3& p : soup.points) p = frame.to_working(p);
    shown.emplace(frame);
    return repair_surface(soup, options.repair);
  });
  report_repairs(result.repaired, progress);
  check_tubular(result.repaired);
  if (const auto ends = result.repaired.ends.size();
      options.output.inlet < 0 || static_cast<std::size_t>(options.output.inlet) > ends)
    throw InvalidInputError("mesh", "--inlet " + std::to_string(options.output.inlet) + ": the surface has " +
                                        std::to_string(ends) +
                                        " vessel end(s), numbered from 1 as in report.json's input.ends");
  options.hex.extensions.validate(result.repaired.ends.size());
  options.wall.validate();
  write_vtp(staging.file("repaired.vtp"), labelled_surface(result.repaired, frame));
  result.report = {
      {"version", TUBEMESH_VERSION}, {"stop_after", stage_name(last)}, {"input", input_report(input, result.repaired)}};

  if (last >= Stage::centerline) {
    result.centerline =
        timed("centerline", progress, timings, [&] { return extract_centerline(result.repaired, options.centerline); });
    write_vtp(staging.file("centerline.vtp"), in_input_frame(result.centerline->graph, frame));
    result.report["centerline"] = centerline_report(*result.centerline);
    progress.note("centerline: " + result.report["centerline"].dump());
  }

  if (last >= Stage::decomposition) {
    result.decomposition = timed("decomposition", progress, timings,
                                 [&] { return decompose(result.repaired, *result.centerline, options.decomposition); });
    const DecompositionResult& decomposition = *result.decomposition;
    if (decomposition.merged_junctions > 0 || decomposition.reattached_branches > 0) {
      // The branches now follow the edited centerline.
      result.centerline = decomposition.centerline;
      write_vtp(staging.file("centerline.vtp"), in_input_frame(result.centerline->graph, frame));
      result.report["centerline"] = centerline_report(*result.centerline);
    }
    if (decomposition.merged_junctions > 0)
      progress.warning("decomposition: " + std::to_string(decomposition.merged_junctions) +
                       " branch(es) too short to cut contracted into their junction");
    if (decomposition.reattached_branches > 0)
      progress.warning("decomposition: " + std::to_string(decomposition.reattached_branches) +
                       " side branch(es) moved from a junction onto the branch they open from");
    write_vtp(staging.file("branches.vtp"), branch_surface(*result.decomposition, frame));
    write_contours(staging.file("contours.vtp"), *result.decomposition, frame);
    result.report["decomposition"] = decomposition_report(*result.decomposition);
    progress.note("decomposition: " + std::to_string(result.decomposition->branches.size()) + " branch patches, " +
                  std::to_string(result.decomposition->mesh.triangles.size()) + " triangles");
  }

  // The trimmed input indexed once for the stages after the decomposition (quad's measurement,
  // surface, hex); built alongside the first parameterization, which leaves a thread idle while
  // its largest branch finishes.
  std::optional<SurfaceLocator> trimmed_input;
  // Parameterization to hex, run again with the fan core where the O-grid's volume folds.
  const auto volume_stages = [&](const ParameterizationOptions& parameterization_options,
                                 const HexOptions& hex_options) {
    if (last >= Stage::parameterization) {
      run_alongside(
          [&] {
            if (last >= Stage::quad && !trimmed_input) trimmed_input.emplace(result.decomposition->mesh);
          },
          [&] {
            result.parameterization = timed("parameterization", progress, timings, [&] {
              return parameterize(*result.decomposition, parameterization_options);
            });
          });
      result.report["parameterization"] = parameterization_report(*result.parameterization);
    }

    if (last >= Stage::quad) {
      result.quad = timed("quad", progress, timings,
                          [&] { return build_quad_mesh(*result.decomposition, *result.parameterization); });
      write_vtp(staging.file("quad_initial.vtp"), in_input_frame(result.quad->mesh, frame));
      result.report["quad"] = quad_report(*result.quad);
      // Every quad point is meant to lie on the (trimmed) input: say how far the farthest is.
      result.report["quad"]["max_point_distance_relative"] =
          max_point_distance(result.quad->mesh.points, *trimmed_input) /
          bounding_box(result.repaired.mesh.points).diagonal();
      progress.note("quad: " + result.report["quad"].dump());
    }

    if (last >= Stage::surface) {
      result.surface = timed("surface", progress, timings, [&] {
        return fit_refined_surface(*result.decomposition, *result.parameterization, *result.quad,
                                   parameterization_options, options.surface, &*trimmed_input);
      });
      write_vtp(staging.file("surface.vtp"), in_input_frame(result.surface->fit.sampled, frame));
      report_surface(*result.surface, options.surface, progress);
      result.report["surface"] = surface_report(*result.surface, options.surface);
      progress.note("surface: " + result.report["surface"].dump());
    }

    if (last >= Stage::hex) {
      // The files are written while the wall's distance is measured (their time is the stage's).
      result.hex = timed("hex", progress, timings, [&] {
        return build_hex_mesh(*result.surface, *result.decomposition, hex_options, &*trimmed_input,
                              [&](const HexResult& hex) { write_hex_files(staging, hex, options.output, frame); });
      });
      const HexResult& hex = *result.hex;
      for (const std::string& warning : hex.warnings) progress.warning("hex: " + warning);
      result.report["hex"] = hex_report(hex, options.hex, patch_names(hex.ends, options.output.inlet));
      progress.note("hex: " + std::to_string(hex.mesh.hexes.size()) + " hexes, " + std::to_string(hex.levels) +
                    " level(s): " + hex.levels_stopped);
      progress.note("hex: " + result.report["hex"].dump());
    }
  };

  volume_stages(options.parameterization, options.hex);

  if (last >= Stage::hex && result.hex->core == "ogrid" && folds(*result.hex)) {
    // An O-grid core can fold where a junction's branches differ much in size; the fan, whose
    // prisms hang on the axis, then often does not. Keep whichever folds less.
    const std::string folded = folding(*result.hex);
    progress.warning("hex: the O-grid core's volume folds (" + folded + "); trying the fan core");
    VolumeRun ogrid{std::move(result.parameterization), std::move(result.quad), std::move(result.surface),
                    std::move(result.hex), result.report};
    ParameterizationOptions fan = options.parameterization;
    fan.block_core = false;
    // At the O-grid's levels: the folds are counted against its, and a fan whose wall stays far
    // would otherwise take a level more, 8 x the work (a noisy gmsh_cerebral: 65 s for 1.46M
    // hexes that folded more).
    HexOptions fan_hex = options.hex;
    fan_hex.levels = ogrid.hex->levels;
    bool fan_is_better = false;
    try {
      volume_stages(fan, fan_hex);
      fan_is_better = fold_count(*result.hex) < fold_count(*ogrid.hex);
    } catch (const Error& error) {
      progress.warning(std::string("hex: the fan core failed too: ") + error.what());
    }
    if (fan_is_better) {
      result.hex->fan_reason = "the O-grid core's volume folded: " + folded;
      result.hex->levels_stopped = "the O-grid core's levels, which the fan core was made at";
      result.report["hex"] = hex_report(*result.hex, options.hex, patch_names(result.hex->ends, options.output.inlet));
    } else {
      result.parameterization = std::move(ogrid.parameterization);
      result.quad = std::move(ogrid.quad);
      result.surface = std::move(ogrid.surface);
      result.hex = std::move(ogrid.hex);
      result.report = std::move(ogrid.report);
      write_vtp(staging.file("quad_initial.vtp"), in_input_frame(result.quad->mesh, frame));
      write_vtp(staging.file("surface.vtp"), in_input_frame(result.surface->fit.sampled, frame));
      write_hex_files(staging, *result.hex, options.output, frame);
    }
    progress.warning(std::string("hex: kept the ") + (fan_is_better ? "fan" : "O-grid") + " core's volume (" +
                     (fan_is_better ? folding(*result.hex) : "the fan's folds as much or more, or failed") + ")");
  }
  if (last >= Stage::hex && options.wall.any()) {
    const std::vector<std::string> names = patch_names(result.hex->ends, options.output.inlet);
    result.wall = timed("wall", progress, timings, [&] {
      VesselWallResult wall = build_vessel_wall(*result.hex, result.decomposition->centerline.graph, options.wall);
      write_wall_files(staging, wall, names, options.output, frame);
      return wall;
    });
    for (const std::string& warning : result.wall->warnings) progress.warning("wall: " + warning);
    result.report["wall"] = wall_report(*result.wall, options.wall, wall_patch_names(names));
    progress.note("wall: " + result.report["wall"].dump());
  }
  if (last >= Stage::hex)
    for (const std::string& defect : result.hex->defects) result.defects.push_back("hex: " + defect);
  if (result.wall)
    for (const std::string& defect : result.wall->defects) result.defects.push_back("wall: " + defect);
  else if (last >= Stage::quad) {
    const QuadMesh& quads = last == Stage::surface ? result.surface->fit.sampled : result.quad->mesh;
    if (const std::string defect = inverted_quads(quads); !defect.empty())
      result.defects.push_back(stage_name(last) + ": " + defect);
  }
  result.report["status"] = result.defects.empty() ? "ok" : "defects";
  result.report["defects"] = result.defects;

  timings.emplace_back("total", total.seconds());
  result.report["timings_s"] = timings_report(timings);
  {
    std::ofstream out(staging.file("report.json"));
    out << result.report.dump(2) << '\n';
    if (!out) throw IoError("write", (output_dir / "report.json").string() + ": write failed");
  }
  staging.commit();
  return result;
}

}  // namespace tubemesh
