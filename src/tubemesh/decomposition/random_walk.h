// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/triangle_mesh.h"

namespace tubemesh {

/// \brief Per-label likelihoods of a random walk on the surface's edge graph.
struct RandomWalkLabels {
  std::vector<int> label;  ///< seeds keep theirs; every other vertex gets its most likely label
  /// Likelihood that a walk from vertex v first reaches a seed of `l` (1 or 0 at seeds).
  [[nodiscard]] double likelihood(int v, int l) const;

  std::vector<int> unknown_index;           ///< vertex -> row of `values`, -1 for a seed
  std::vector<int> column_of_label;         ///< label -> column of `values`, -1 when no seed touches the unknowns
  std::vector<std::vector<double>> values;  ///< [row][column]
};

/// \brief Random-walk segmentation (Lai et al. 2008, paper eq. 1): vertices with `seed_label` -1
/// are unknown; the probability that a walk from each of them first reaches a seed of each label
/// solves one sparse system, factored once for all labels.  Edge weights are scale-free:
/// exp(-(1 - <N_i, N_j>) / sigma) x (mean edge length / |e_ij|), so creases stop the walk.
/// \throw NotMeshableError (stage "decomposition") when unknown vertices touch no seed
[[nodiscard]] RandomWalkLabels random_walk_labels(const TriangleMesh& mesh, const std::vector<int>& seed_label,
                                                  double sigma);

}  // namespace tubemesh
