// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/end_patches.h"

namespace tubemesh {

std::vector<EndPatch> end_patches(const std::vector<Vec3>& points, const std::vector<std::array<int, 4>>& quads,
                                  const std::vector<int>& patch, int end_count) {
  std::vector<EndPatch> ends(end_count);
  std::vector<Vec3> area_normal(ends.size(), Vec3::Zero());
  for (std::size_t k = 0; k < ends.size(); ++k) {
    ends[k].patch = static_cast<int>(k) + 1;
    ends[k].vessel_end = static_cast<int>(k);
  }
  for (std::size_t q = 0; q < quads.size(); ++q) {
    if (patch[q] < 1) continue;
    EndPatch& end = ends.at(patch[q] - 1);
    const auto& [a, b, c, d] = quads[q];
    const auto& p = points;
    for (const auto& [u, v, w] : {std::array{a, b, c}, std::array{a, c, d}}) {
      const Vec3 n = 0.5 * (p[v] - p[u]).cross(p[w] - p[u]);
      end.area += n.norm();
      end.centre += n.norm() * (p[u] + p[v] + p[w]) / 3.0;
      area_normal[patch[q] - 1] += n;
    }
    ++end.quads;
  }
  for (std::size_t k = 0; k < ends.size(); ++k) {
    if (ends[k].area > 0.0) ends[k].centre /= ends[k].area;
    ends[k].normal = area_normal[k].normalized();
  }
  return ends;
}

}  // namespace tubemesh
