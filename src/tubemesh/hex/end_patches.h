// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief A vessel end's boundary patch.
struct EndPatch {
  int patch = 0;       ///< PatchId, k >= 1
  int vessel_end = 0;  ///< index of the vessel end of the repaired surface it closes
  int quads = 0;
  double area = 0.0;
  Vec3 centre = Vec3::Zero();
  Vec3 normal = Vec3::Zero();  ///< unit, out of the volume
};

/// \brief Area, area-weighted centre and outward normal of every vessel end's patch: the quads
/// of `quads` (over `points`) whose `patch` is k >= 1 make end k, for k up to `end_count`.
[[nodiscard]] std::vector<EndPatch> end_patches(const std::vector<Vec3>& points,
                                                const std::vector<std::array<int, 4>>& quads,
                                                const std::vector<int>& patch, int end_count);

}  // namespace tubemesh
