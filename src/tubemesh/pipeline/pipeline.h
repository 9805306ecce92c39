// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/progress.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/hex.h"
#include "tubemesh/parameterization/parameterization.h"
#include "tubemesh/pipeline/outputs.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/surface/refine_rows.h"

namespace tubemesh {

/// \brief The stages of `tubemesh mesh`, in order.
enum class Stage { repair, centerline, decomposition, parameterization, quad, surface, hex };

/// \brief The stages this build implements, in order; `--stop-after` accepts these.
[[nodiscard]] std::vector<Stage> available_stages();
[[nodiscard]] std::string stage_name(Stage stage);
/// \brief The stage called `name`, if any (available or not).
[[nodiscard]] std::optional<Stage> parse_stage(const std::string& name);

/// \brief User intent for a whole run.
struct PipelineOptions {
  RepairOptions repair;
  CenterlineOptions centerline;
  DecompositionOptions decomposition;
  ParameterizationOptions parameterization;
  SurfaceOptions surface;
  HexOptions hex;
  VesselWallOptions wall;  ///< none unless a thickness is asked for
  OutputOptions output;
  std::optional<Stage> stop_after;  ///< default: the last available stage
};

/// The meshes in here are in the working frame (`frame`); the files, the report and the messages
/// are in the input's.
struct PipelineResult {
  WorkingFrame frame;  ///< working_frame of the input
  RepairResult repaired;
  std::optional<CenterlineResult> centerline;
  std::optional<DecompositionResult> decomposition;
  std::optional<ParameterizationResult> parameterization;
  std::optional<QuadResult> quad;  ///< as first built; the surface stage may add rows
  std::optional<RefinedSurface> surface;
  std::optional<HexResult> hex;
  std::optional<VesselWallResult> wall;
  /// What makes the last stage's mesh unfit for use, "<stage>: <what, how many, where>" each
  /// (HexResult::defects; inverted quads when the run stops at the quad or surface stage).  The
  /// files are written all the same, for inspection; the command line exits with code 4.
  std::vector<std::string> defects;
  nlohmann::json report;  ///< also written to OUTDIR/report.json
};

/// \brief Reads `input`, runs the stages up to `options.stop_after` and writes their files and
/// report.json into `output_dir`.  Files are written to a hidden staging folder and moved into
/// `output_dir` only when every stage succeeded, so a failure leaves no result behind; a mesh
/// with defects is a result (see PipelineResult::defects).
/// \throw IoError, InvalidInputError (exit code 2), NotMeshableError (3), other Error (1)
PipelineResult run_pipeline(const std::filesystem::path& input, const std::filesystem::path& output_dir,
                            const PipelineOptions& options, Progress& progress);

}  // namespace tubemesh
