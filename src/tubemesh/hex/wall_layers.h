// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/hex/solid_subdivision.h"

namespace tubemesh {

/// \brief User intent for the wall layers: `layers` thin cells against the wall, each `growth`
/// times as thick as the one outside it.
struct WallLayerOptions {
  int layers = 0;  ///< 0: none
  /// The first layer's thickness normal to the wall, in the input's units; 0: by
  /// `first_layer_radius`, or, when that is 0 too, so that the layers and what is left of the
  /// wall's hex grow by `growth` all the way (no jump in size where the layers end).
  double first_layer = 0.0;
  double first_layer_radius = 0.0;  ///< the first layer's thickness x the local vessel radius
  double growth = 1.2;
};

/// \brief The first layer's thickness, measured (its hex's volume over its wall quad's area),
/// over one branch's wall quads.
struct BranchLayers {
  int branch = 0;
  int wall_quads = 0;
  double first_min = 0.0, first_median = 0.0, first_max = 0.0;  ///< absolute
  double ratio_min = 0.0, ratio_median = 0.0, ratio_max = 0.0;  ///< measured over requested
  int within_tenth = 0;  ///< wall quads whose first layer is within 10 % of the request
  double growth_min = 0.0, growth_median = 0.0, growth_max = 0.0;  ///< second layer over first
};

/// \brief A wall quad's layers, as the measurement needs them.
struct LayeredQuad {
  int first_hex = -1;   ///< the hex of the first layer
  int second_hex = -1;  ///< of the second, -1 with one layer
  int branch = 0;
  std::array<std::array<int, 4>, 3> levels{};  ///< the points of its levels 0 (the wall), 1 and 2
  double requested = 0.0;                      ///< the first layer's thickness asked for there
};

struct WallLayersResult {
  int layers = 0;
  int split_hexes = 0;  ///< the wall's hexes, each now layers + 1
  int wall_quads = 0;
  int within_tenth = 0;      ///< wall quads whose first layer is within 10 % of the request
  int deepened_points = 0;   ///< wall points whose hex edge was too short: its inner end moved deeper
  int squeezed_points = 0;   ///< of those, the ones still too short, whose layers shrank
  int thickened_points = 0;  ///< wall points whose first layer was thickened against their quads' warp
  int mended_before = 0;     ///< hexes on failing faces once the layers are in (hex.h mends them)
  int mended_after = 0;
  std::vector<BranchLayers> branches;
  std::vector<LayeredQuad> quads;  ///< one per wall quad
};

/// \brief Splits every hex on the wall (patch 0) along its edges normal to the wall into
/// `layers` graded cells and what is left of it: a conforming split of the wall's sheet of hexes
/// through junctions and, on the vessel ends' patches, up to the rims.  The points of a layer
/// lie on the hexes' edges leaving the wall, at their thickness measured along the wall's
/// normal.  A first layer thinner than 1.25 x the warp of its wall quads (the distance between
/// their diagonals) would fail a solver's face tets; it is thickened to that, at most 3 x the
/// request, and the thickening spread over 4 rings of wall points around.  Where an edge is too
/// short (the layers would take more than 0.8 of it), its inner end moves deeper along the chain
/// of edges of the hexes behind it (up to 8, at most halfway along the chain), the chain's points
/// behind it mapped linearly onto what is left; where that is not enough, all of that point's
/// layers shrink in proportion.  The local radius (for `first_layer_radius`) is the nearest
/// centerline node's of the hex's branch.
/// \throw InvalidInputError for options out of range; NotMeshableError when a hex has two wall
/// faces or a hex off the wall holds an edge leaving it (no sheet to split)
[[nodiscard]] WallLayersResult add_wall_layers(SubdividedMesh& mesh, const CenterlineGraph& centerline,
                                               const WallLayerOptions& options);

/// \brief Measures the layers again (`branches`, `within_tenth`, `wall_quads`), after their
/// points moved.
void measure_wall_layers(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                         WallLayersResult& layers);

/// \throw InvalidInputError for options out of range
void check_wall_layer_options(const WallLayerOptions& options);

}  // namespace tubemesh
