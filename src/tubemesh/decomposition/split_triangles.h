// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <functional>
#include <vector>

#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {

/// \brief A surface whose triangles each carry one label, cut from a surface whose vertices did.
struct LabelledSurface {
  TriangleMesh mesh;
  std::vector<int> triangle_label;
  std::vector<int> parent_triangle;  ///< the input triangle each output triangle came from
};

/// \brief Where the boundary between the labels of `a` and `b` crosses edge a-b, as the fraction
/// of the way from `a` (in [0, 1]).
using EdgeCrossing = std::function<double(int a, int b)>;

/// \brief Splits every triangle whose corners carry two or three labels (paper Fig. 4) into
/// triangles of one label each, so that label boundaries run along edges.
///
/// A cut point on an edge is shared by both triangles of the edge; it snaps to the edge's end
/// when within `snap` of it (no slivers).  A triangle with three labels gets a centre point where
/// the three regions meet.  The pieces partition each triangle and keep its orientation.  No cut
/// snaps to a vertex flagged in `keep_apart` (where snapping made a region touch itself).
[[nodiscard]] LabelledSurface split_triangles(const TriangleMesh& mesh, const std::vector<int>& vertex_label,
                                              const EdgeCrossing& crossing, double snap = 0.1,
                                              const std::vector<bool>& keep_apart = {});

/// \brief Vertices where a label region's boundary passes more than once (the region touches
/// itself there): the vertices to keep apart in a second split.
[[nodiscard]] std::vector<bool> pinched_vertices(const LabelledSurface& surface);

}  // namespace tubemesh
