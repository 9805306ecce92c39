// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/parameterization/parameterization.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/surface/surface.h"

namespace tubemesh {

/// \brief The surface stage's result: the fit of the (refined) quad mesh and how far it is from
/// the input.
struct RefinedSurface {
  QuadResult quad;          ///< the quad mesh that was fitted, with the inserted rows
  SurfaceResult fit;        ///< its Catmull-Clark fit
  DistanceResult distance;  ///< symmetric Hausdorff, fit.sampled to the trimmed input
  int rounds = 0;           ///< rounds that inserted rows
  int inserted_rows = 0;    ///< over all branches
  /// The largest quad_error left (sampled at two levels at least), relative to the diagonal:
  /// above max_distance when more rows did not help, the rounds ran out or the far quads lie on
  /// blind-end caps, which rows do not refine.
  double max_quad_error_relative = 0.0;
  /// The parameterization fitted: the rows inserted, and denser after densifications.
  ParameterizationResult parameterization;
  int densifications = 0;        ///< times the tree was parameterized again, denser where the fit was far
  int densifications_tried = 0;  ///< denser parameterizations tried, kept or not (one that failed too)
  /// Per branch, the factor on the parameterization's density in the end (1 where not densified).
  std::vector<double> branch_density;
  std::string densification_stopped;  ///< why a denser parameterization failed, if one did
};

/// \brief Fits the quad mesh (fit_surface); wherever a branch quad's limit surface lies farther
/// than options.max_distance x the diagonal from the input, the row band holding it is split
/// (a row inserted halfway in u), the quad mesh rebuilt and fitted again, up to
/// options.max_refinements rounds, while each round folds no more and brings the error down by a
/// tenth at least; the best round is kept.  Where rows leave the fit far, or folded, the tree is
/// parameterized again with 1.5 x the density on the branches holding such quads
/// (`parameterized_with` are the options the given parameterization was made with) and refined
/// by rows again, up to options.max_densifications times, each kept when it fits better.  The symmetric Hausdorff
/// distance is measured once, at the end.
///
/// Why rows first: the quads are about square at the branch's circumference / V, so an axial
/// feature shorter than that (a stenosis, a cone's shoulder, an aneurysm's neck, the saddle next
/// to a junction) falls between two rows, and the fit overshoots it.  The contours' interval
/// counts stay as the integer program chose them, so the mesh stays conforming.  Densifying
/// refines around the branches too, for what rows cannot reach (a crotch, a coarse input's facets).
/// The target is never below twice options.tolerance, which a limit point may use up already.
/// A denser parameterization that fails (too many quads, say) ends the densification and keeps
/// the result, saying why in densification_stopped.
/// \throw InvalidInputError for a target outside [0, 0.1), rounds outside 0..10 or
/// densifications outside 0..5; otherwise as fit_surface and build_quad_mesh on the given mesh
/// `trimmed_input`, when given, indexes decomposition.mesh (else every fit builds its own).
[[nodiscard]] RefinedSurface fit_refined_surface(const DecompositionResult& decomposition,
                                                 const ParameterizationResult& parameterization, QuadResult quad,
                                                 const ParameterizationOptions& parameterized_with,
                                                 const SurfaceOptions& options = {},
                                                 const SurfaceLocator* trimmed_input = nullptr);

}  // namespace tubemesh
