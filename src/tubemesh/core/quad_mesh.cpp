// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/quad_mesh.h"

#include <algorithm>
#include <map>

namespace tubemesh {

std::vector<int> face_owners(const std::vector<std::array<int, 8>>& hexes,
                             const std::vector<std::array<int, 4>>& faces) {
  const auto sorted = [](std::array<int, 4> face) {
    std::sort(face.begin(), face.end());
    return face;
  };
  std::map<std::array<int, 4>, int> index;
  for (std::size_t f = 0; f < faces.size(); ++f) index.emplace(sorted(faces[f]), static_cast<int>(f));
  std::vector<int> owner(faces.size(), -1);
  for (std::size_t h = 0; h < hexes.size(); ++h)
    for (const auto& corners : kHexFaces) {
      const auto found =
          index.find(sorted({hexes[h][corners[0]], hexes[h][corners[1]], hexes[h][corners[2]], hexes[h][corners[3]]}));
      if (found != index.end()) owner[found->second] = static_cast<int>(h);
    }
  return owner;
}

}  // namespace tubemesh
