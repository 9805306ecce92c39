// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/core/triangle_mesh.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/quality/distance.h"

namespace tubemesh {

/// \brief User intent for the Catmull-Clark fit; the tolerance is relative, never in the input's units.
struct SurfaceOptions {
  double tolerance = 0.001;  ///< the interpolation's largest limit-point error, x the bounding-box diagonal
  int levels = 2;            ///< Catmull-Clark refinements (0 to 5) of the fitted control mesh in surface.vtp
  int max_iterations = 500;  ///< progressive-iterative approximation steps before giving up
  double weight = 1.0;       ///< PIA step: P += weight (Q - limit(P)); the paper's is 1
  /// Rounds of least-squares fitting to the input after the interpolation, at most (each stops
  /// early once it gains less than a hundredth); 0 keeps the paper's interpolating fit.
  int approximation_rounds = 10;
  /// Where a quad's limit surface lies farther than this x the diagonal from the input, its
  /// branch gets more rows there (refine_rows.h); 0 turns the refinement off.
  double max_distance = 0.004;
  int max_refinements = 4;  ///< rounds of row insertion at most
  /// Times the tree may be parameterized again, 1.5 x as densely, where rows leave the fit far.
  int max_densifications = 2;
};

struct SurfaceResult {
  QuadMesh control;                  ///< the fitted control mesh: the quad mesh's topology, moved points
  QuadMesh sampled;                  ///< limit surface at `levels`: every point on it; cell data BranchId
  std::vector<int> sampled_branch;   ///< BranchId per sampled quad
  int iterations = 0;                ///< PIA steps taken
  double diagonal = 0.0;             ///< of the trimmed input's bounding box: the unit of the relative figures
  double tolerance = 0.0;            ///< absolute
  double max_fit_error = 0.0;        ///< largest |limit point - quad point| of the interpolation, absolute
  int approximation_rounds = 0;      ///< least-squares rounds taken after it
  double max_sample_distance = 0.0;  ///< largest distance of the least-squares samples to the input, absolute
  /// Per control quad, absolute: the largest distance to the input of its samples, and of the
  /// input's samples nearest to it to the sampled surface (the samples of symmetric_hausdorff).
  std::vector<double> quad_error;
  /// The symmetric Hausdorff distance between `sampled` and the input, from the same samples.
  DistanceResult distance;
  /// Per control quad, the smallest scaled Jacobian of its sampled quads (at most 0: folded).
  std::vector<double> quad_min_jacobian;
  double fit_seconds = 0.0;  ///< the fit and the sampling, without the distance measurements
};

/// \brief Paper section 4.5: progressive-iterative approximation (Cheng et al. 2009) of a
/// Catmull-Clark surface whose limit points are the quad mesh's points (which lie on the input),
/// limit masks and refinement by OpenSubdiv 3.5 (vessel-end rims as boundary curves, the
/// extraordinary vertices at junctions by their exact masks). Then, beyond the paper, up to
/// `approximation_rounds` of least-squares fitting of the whole limit surface (16 samples per
/// quad) to the input, which then no longer interpolates the quad points but comes closer to the
/// input between them. Last, the fitted control mesh refined `levels` times with its points
/// pushed to the limit surface, and each control quad's error (quad_error).
/// \throw InvalidInputError for options out of range; SolverError when the interpolation does not
/// reach the tolerance within max_iterations or the least-squares system cannot be solved
/// `input_locator`, when given, indexes `trimmed_input` (a caller with several fits builds it
/// once); InvalidInputError when its triangle count is another.
[[nodiscard]] SurfaceResult fit_surface(const QuadResult& quad, const TriangleMesh& trimmed_input,
                                        const SurfaceOptions& options = {},
                                        const SurfaceLocator* input_locator = nullptr);

}  // namespace tubemesh
