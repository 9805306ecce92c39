// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tubemesh/centerline/centerline.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/hex.h"
#include "tubemesh/hex/vessel_wall.h"
#include "tubemesh/parameterization/parameterization.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/surface/refine_rows.h"

namespace tubemesh {

/// \brief Seconds per stage, in run order; "total" last.
using Timings = std::vector<std::pair<std::string, double>>;

/// \brief The `input` block of report.json: counts, repairs, vessel ends.
[[nodiscard]] nlohmann::json input_report(const std::filesystem::path& input, const RepairResult& repaired);

/// \brief The `centerline` block of report.json.
[[nodiscard]] nlohmann::json centerline_report(const CenterlineResult& centerline);

/// \brief The `decomposition` block of report.json: per branch its area and its two contours.
[[nodiscard]] nlohmann::json decomposition_report(const DecompositionResult& decomposition);

/// \brief The `parameterization` block: element size, per branch its U x V.
[[nodiscard]] nlohmann::json parameterization_report(const ParameterizationResult& parameterization);

/// \brief The `quad` block: count, scaled Jacobian, the mesh's edges and boundary loops.
[[nodiscard]] nlohmann::json quad_report(const QuadResult& quad);

/// \brief The `surface` block: the rows the fit added, its iterations and error, the sampled
/// quads' scaled Jacobian, the symmetric Hausdorff distance to the trimmed input (relative to
/// its diagonal).
[[nodiscard]] nlohmann::json surface_report(const RefinedSurface& surface, const SurfaceOptions& options);

/// \brief The `hex` block of report.json.
/// `patch_names` by PatchId (patch_names()).
[[nodiscard]] nlohmann::json hex_report(const HexResult& hex, const HexOptions& options,
                                        const std::vector<std::string>& patch_names);

/// \brief The `wall` block of report.json; `patch_names` by the wall's PatchId (wall_patch_names()).
[[nodiscard]] nlohmann::json wall_report(const VesselWallResult& wall, const VesselWallOptions& options,
                                         const std::vector<std::string>& patch_names);

/// \brief The `timings_s` block of report.json.
[[nodiscard]] nlohmann::json timings_report(const Timings& timings);

}  // namespace tubemesh
