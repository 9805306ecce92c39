// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/surface/refine_rows.h"

#include <algorithm>
#include <optional>
#include <string>
#include <utility>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "surface";
/// A far quad's band is split together with this many bands on each side, so that the row
/// spacing changes gradually: the fit's uniform knots overshoot where it halves abruptly.
constexpr int kNeighbours = 1;
/// Each densification scales the parameterization's density by this much.
constexpr double kDensityStep = 1.5;

/// A grid quad's length along its branch over its length around (quad.cpp's corner order).
double along_over_around(const QuadMesh& mesh, const std::array<int, 4>& q) {
  const auto length = [&](int a, int b) { return (mesh.points[q[a]] - mesh.points[q[b]]).norm(); };
  const double around = length(0, 1) + length(2, 3);
  return around > 0.0 ? (length(1, 2) + length(3, 0)) / around : 1.0;
}

/// Whether grid quad `q` of `fit` lies farther than `limit` from the input or folded.
bool strays(const SurfaceResult& fit, std::size_t q, double limit) {
  return fit.quad_error[q] > limit || fit.quad_min_jacobian[q] <= 0.0;
}

/// Splits every row band of `parameterization` (and its neighbours) that holds a grid quad
/// farther than `limit` from the input or folded in the fit, unless that quad is already less
/// than half as long as it is wide: the harmonic u crowds its rows beside an oblique junction
/// contour (vampy_artery_tiny: quads 5 x wider than long there), and splitting such a band made
/// slabs that checkMesh fails (small determinant) without bringing the fit closer. Returns the
/// number of rows inserted.
int split_far_bands(const QuadResult& quad, const SurfaceResult& fit, double limit,
                    ParameterizationResult& parameterization) {
  std::vector<std::vector<bool>> split(parameterization.branches.size());
  for (std::size_t b = 0; b < split.size(); ++b)
    split[b].assign(static_cast<std::size_t>(parameterization.branches[b].u_intervals()), false);
  for (std::size_t q = 0; q < fit.quad_error.size(); ++q)
    if (strays(fit, q, limit) && quad.quad_row[q] >= 0 && along_over_around(quad.mesh, quad.mesh.quads[q]) >= 0.5) {
      std::vector<bool>& bands = split[quad.quad_branch[q]];
      const int row = quad.quad_row[q], last = static_cast<int>(bands.size()) - 1;
      for (int i = std::max(0, row - kNeighbours); i <= std::min(last, row + kNeighbours); ++i) bands[i] = true;
    }
  int inserted = 0;
  for (std::size_t b = 0; b < split.size(); ++b) {
    const std::vector<double>& rows = parameterization.branches[b].rows;
    std::vector<double> finer{rows.front()};
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
      if (split[b][i]) {
        finer.push_back(0.5 * (rows[i] + rows[i + 1]));
        ++inserted;
      }
      finer.push_back(rows[i + 1]);
    }
    parameterization.branches[b].rows = std::move(finer);
  }
  return inserted;
}

double max_of(const std::vector<double>& values) {
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

/// How good a fit is: the quads holding a fold, then the largest quad error.
struct FitScore {
  std::ptrdiff_t folded = 0;
  double error = 0.0;
};

FitScore score(const SurfaceResult& fit) {
  return {std::count_if(fit.quad_min_jacobian.begin(), fit.quad_min_jacobian.end(), [](double j) { return j <= 0.0; }),
          max_of(fit.quad_error)};
}

/// Whether `a` is a better fit than `b`: fewer quads holding a fold, or as many and a largest
/// error smaller by more than a millionth.  A fit with more quads must earn them: the largest
/// error often sits on a quad that neither fit changed, elsewhere in the tree, and then only
/// round-off told them apart (gmsh_cerebral moved 1e4 diagonals took a densification that the
/// original did not, for an error 4e-14 smaller).
bool better(const FitScore& a, const FitScore& b) {
  if (a.folded != b.folded) return a.folded < b.folded;
  return a.error < (1.0 - 1e-6) * b.error;
}

/// The row refinement on one parameterization; `estimating` samples at two levels at least.
RefinedSurface refine_rows(const DecompositionResult& decomposition, const ParameterizationResult& parameterization,
                           QuadResult quad, const SurfaceOptions& estimating, double limit,
                           const SurfaceLocator& trimmed_input) {
  const TriangleMesh& trimmed = decomposition.mesh;
  RefinedSurface result;
  result.fit = fit_surface(quad, trimmed, estimating, &trimmed_input);
  result.parameterization = parameterization;
  ParameterizationResult refined = parameterization;  // only the rows change
  if (estimating.max_distance > 0.0) {
    // The result is the best round (better: the fewest quads holding a fold, then the smallest
    // error): rows much closer than the contour's spacing can make the fit ripple where the input
    // is coarsely faceted, and then a coarser fit is the better result.  A round that folds more
    // than the one before, or brings the error down by less than a tenth, ends the search (what
    // rows cannot cure, more rows would only multiply).
    auto best = score(result.fit), last = best;
    const SurfaceResult* latest = &result.fit;
    SurfaceResult candidate;
    QuadResult candidate_quad = quad;
    int inserted_rows = 0;
    for (int round = 1; round <= estimating.max_refinements && (last.folded > 0 || last.error > limit); ++round) {
      const int inserted = split_far_bands(candidate_quad, *latest, limit, refined);
      if (inserted == 0) break;  // what is left lies on caps
      inserted_rows += inserted;
      candidate_quad = build_quad_mesh(decomposition, refined);
      candidate = fit_surface(candidate_quad, trimmed, estimating, &trimmed_input);
      latest = &candidate;
      const auto score_now = score(candidate);
      if (score_now.folded > last.folded) break;
      const bool progressed = score_now.folded < last.folded || score_now.error < 0.9 * last.error;
      last = score_now;
      if (better(score_now, best)) {
        best = score_now;
        quad = candidate_quad;
        result.fit = candidate;
        result.rounds = round;
        result.inserted_rows = inserted_rows;
        result.parameterization = refined;
      }
      if (!progressed) break;
    }
  }
  result.max_quad_error_relative = max_of(result.fit.quad_error) / result.fit.diagonal;
  result.quad = std::move(quad);
  return result;
}

}  // namespace

RefinedSurface fit_refined_surface(const DecompositionResult& decomposition,
                                   const ParameterizationResult& parameterization, QuadResult quad,
                                   const ParameterizationOptions& parameterized_with, const SurfaceOptions& options,
                                   const SurfaceLocator* trimmed_input) {
  if (!(options.max_distance >= 0.0) || !(options.max_distance < 0.1) || options.max_refinements < 0 ||
      options.max_refinements > 10 || options.max_densifications < 0 || options.max_densifications > 5)
    throw InvalidInputError(
        kStage, "the distance target must be in [0, 0.1) of the diagonal (not " + std::to_string(options.max_distance) +
                    "), the row rounds in 0..10 (not " + std::to_string(options.max_refinements) +
                    ") and the densifications in 0..5 (not " + std::to_string(options.max_densifications) + ")");
  ensure(quad.quad_row.size() == quad.mesh.quads.size() && quad.quad_branch.size() == quad.mesh.quads.size(), kStage,
         std::to_string(quad.quad_row.size()) + " row bands and " + std::to_string(quad.quad_branch.size()) +
             " branch ids for " + std::to_string(quad.mesh.quads.size()) + " quads");
  for (std::size_t q = 0; q < quad.mesh.quads.size(); ++q) {
    const int b = quad.quad_branch[q];
    ensure(b >= 0 && b < static_cast<int>(parameterization.branches.size()) &&
               quad.quad_row[q] < parameterization.branches[b].u_intervals(),
           kStage,
           "quad " + std::to_string(q) + " names branch " + std::to_string(b) + ", band " +
               std::to_string(quad.quad_row[q]) + " outside the parameterization");
  }
  const TriangleMesh& trimmed = decomposition.mesh;
  std::optional<SurfaceLocator> own_locator;
  if (!trimmed_input) trimmed_input = &own_locator.emplace(trimmed);
  // The error is estimated at the sampled points, so at least two levels of them (25 per quad)
  // whatever the output's level; the kept quad mesh is refitted at the output's level at the end.
  SurfaceOptions estimating = options;
  estimating.levels = std::max(options.levels, 2);
  // The interpolation leaves a limit point up to the tolerance off its quad point, so the target
  // never goes below twice that (a looser --tolerance loosens it).
  const double diagonal = bounding_box(trimmed.points).diagonal();
  const double limit = std::max(options.max_distance, 2.0 * options.tolerance) * diagonal;
  RefinedSurface result =
      refine_rows(decomposition, parameterization, std::move(quad), estimating, limit, *trimmed_input);
  // Rows refine along the branches only; where that leaves the fit far (around a junction's
  // crotch, on a coarse input's facets), the tree is parameterized again with the branches that
  // hold such quads denser (both ways), each step kept when it fits better than the best so far.
  // Only those branches: densifying the whole tree for one folded quad made 2 to 4 x the hexes,
  // and whether a quad folded turned on how the input happened to be triangulated.
  ParameterizationOptions denser = parameterized_with;
  if (denser.branch_density.empty()) denser.branch_density.assign(parameterization.branches.size(), 1.0);
  result.branch_density = denser.branch_density;
  int tried = 0;
  for (int k = 1; k <= options.max_densifications && options.max_distance > 0.0; ++k) {
    const auto now = score(result.fit);
    if (now.folded == 0 && now.error <= limit) break;
    std::vector<bool> far(denser.branch_density.size(), false);
    for (std::size_t q = 0; q < result.fit.quad_error.size(); ++q)
      if (strays(result.fit, q, limit)) far[result.quad.quad_branch[q]] = true;
    for (std::size_t b = 0; b < far.size(); ++b)
      if (far[b]) denser.branch_density[b] *= kDensityStep;
    RefinedSurface candidate;
    ++tried;
    try {
      const ParameterizationResult again = parameterize(decomposition, denser);
      candidate =
          refine_rows(decomposition, again, build_quad_mesh(decomposition, again), estimating, limit, *trimmed_input);
    } catch (const Error& error) {
      // The user's density meshed; a denser one that cannot (too many quads, an interval
      // program or a fit that fails) leaves the result as it is.
      result.densification_stopped = error.what();
      break;
    }
    // On a faceted input the fit's error is not monotonic in the density: a denser step that
    // fits worse does not end the search (vampy_artery_tiny: 1.5 x worse, 2.25 x within target).
    if (!better(score(candidate.fit), now)) continue;
    result = std::move(candidate);
    result.densifications = k;
    result.branch_density = denser.branch_density;
  }
  result.densifications_tried = tried;
  if (estimating.levels != options.levels) result.fit = fit_surface(result.quad, trimmed, options, trimmed_input);
  result.distance = result.fit.distance;
  return result;
}

}  // namespace tubemesh
