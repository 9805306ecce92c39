// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "tubemesh/hex/solid_subdivision.h"

namespace tubemesh {

/// The longest flow extension, in the end's diameters.
inline constexpr double kMostExtension = 100.0;

/// \brief User intent for the flow extensions: a straight tube on vessel ends, as long as
/// `length` of the end's equivalent diameters (2 sqrt(area / pi)).
struct FlowExtensionOptions {
  double length = 0.0;                          ///< every end's; 0: none
  std::vector<std::pair<int, double>> per_end;  ///< (vessel end K >= 1, length) instead of `length` for K
  /// The length asked for vessel end K (its PatchId), in diameters.
  [[nodiscard]] double length_of(int patch) const;
  [[nodiscard]] bool any() const;
  /// \throw InvalidInputError (stage "hex") for a length outside [0, kMostExtension], an end
  /// below 1 or above `end_count`, or an end named twice
  void validate(std::size_t end_count) const;
};

/// \brief One vessel end's extension.
struct EndExtension {
  int patch = 0;           ///< PatchId of the end
  double requested = 0.0;  ///< its length asked for, absolute
  double length = 0.0;     ///< as built, absolute: shorter where it would come near another part
  int layers = 0;          ///< hexes along it
  std::string shortened;   ///< why it is shorter than asked (one sentence); empty: as asked
};

struct FlowExtensionsResult {
  std::vector<EndExtension> ends;  ///< of the ends asked for
  int hexes = 0;
  /// The boundary quads from this index on are the extensions' (their walls and new end faces);
  /// the ones before are the fitted volume's.
  std::size_t first_quad = 0;
};

/// \brief Extends every vessel end asked for by a straight, conforming sheet of hexes: each
/// quad of the end's patch swept along the end's normal, so the extension has the end's
/// cross-section (its O-grid, its wall layers) and ends in a flat patch with the same PatchId;
/// the end's old faces are inside the volume then.  The first step is as long as the wall's
/// edges leaving the rim are on average, each next 1.1 times the one before, up to 4 times the
/// first.  An extension that would come within half the end's radius of another part of the
/// mesh's boundary (or of an extension built before it, in PatchId order) in a cylinder of 1.5
/// radii around its axis is shortened to keep that distance, or not built when that leaves less
/// than half a step; `shortened` says where.
/// \pre every end patch is planar (solid subdivision keeps them so) and its quads face outward
/// \throw InvalidInputError for options out of range (validate)
[[nodiscard]] FlowExtensionsResult add_flow_extensions(SubdividedMesh& mesh, int end_count,
                                                       const FlowExtensionOptions& options);

}  // namespace tubemesh
