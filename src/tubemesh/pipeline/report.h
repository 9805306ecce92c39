// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tubemesh/repair/repair.h"

namespace tubemesh {

/// \brief Seconds per stage, in run order; "total" last.
using Timings = std::vector<std::pair<std::string, double>>;

/// \brief The report.json document (DESIGN.md "Contracts") for the stages run so far.
[[nodiscard]] nlohmann::json make_report(const std::filesystem::path& input, const RepairResult& repaired,
                                         const Timings& timings, const std::string& last_stage);

}  // namespace tubemesh
