// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/surface/surface.h"

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>

#include "tubemesh/core/error.h"
#include "tubemesh/core/progress.h"
#include "tubemesh/quality/scaled_jacobian.h"
#include "tubemesh/surface/point_normal_triangles.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "surface";
/// The least-squares fit pulls the limit points of this many uniform refinements to the input.
constexpr int kSampleLevels = 2;

using namespace OpenSubdiv;

/// A point as OpenSubdiv's primvar refiner wants it.
struct Point {
  Vec3 x = Vec3::Zero();
  void Clear(void* = nullptr) { x.setZero(); }
  void AddWithWeight(const Point& p, double w) { x += w * p.x; }
};

std::unique_ptr<Far::TopologyRefiner> refiner_of(const QuadMesh& mesh) {
  std::vector<int> sizes(mesh.quads.size(), 4);
  std::vector<int> indices;
  indices.reserve(4 * mesh.quads.size());
  for (const auto& q : mesh.quads) indices.insert(indices.end(), q.begin(), q.end());
  Far::TopologyDescriptor descriptor;
  descriptor.numVertices = static_cast<int>(mesh.points.size());
  descriptor.numFaces = static_cast<int>(mesh.quads.size());
  descriptor.numVertsPerFace = sizes.data();
  descriptor.vertIndicesPerFace = indices.data();
  Sdc::Options rules;
  // Open vessel ends: their rims are boundary curves, the cubic B-spline of the rim points.
  rules.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  std::unique_ptr<Far::TopologyRefiner> refiner(
      Factory::Create(descriptor, Factory::Options(Sdc::SCHEME_CATMARK, rules)));
  if (!refiner)
    throw InternalError(kStage, "OpenSubdiv refused the quad mesh (" + std::to_string(mesh.quads.size()) + " quads, " +
                                    std::to_string(mesh.points.size()) + " points)");
  return refiner;
}

using SparseMatrix = Eigen::SparseMatrix<double>;

/// A source point of OpenSubdiv's refiner known only by its index, and a destination point that
/// records the weights it is given: the limit masks applied to these yield the limit matrix.
/// (The limit never adds one destination into another, which would not compile here.)
struct SourceIndex {
  int index = 0;
};
struct WeightRecorder {
  std::vector<Eigen::Triplet<double>>* weights = nullptr;
  int row = 0;
  void Clear(void* = nullptr) {}
  void AddWithWeight(const SourceIndex& source, double w) { weights->emplace_back(row, source.index, w); }
};

/// The limit masks of the refiner's finest level as a matrix: its points to their limit points.
SparseMatrix limit_matrix(const Far::TopologyRefiner& refiner) {
  const int fine = refiner.GetLevel(refiner.GetMaxLevel()).GetNumVertices();
  std::vector<SourceIndex> sources(static_cast<std::size_t>(fine));
  for (int i = 0; i < fine; ++i) sources[static_cast<std::size_t>(i)].index = i;
  std::vector<Eigen::Triplet<double>> weights;
  weights.reserve(10 * static_cast<std::size_t>(fine));
  std::vector<WeightRecorder> destinations(static_cast<std::size_t>(fine));
  for (int i = 0; i < fine; ++i) destinations[static_cast<std::size_t>(i)] = {&weights, i};
  Far::PrimvarRefinerReal<double>(refiner).Limit(sources, destinations);
  SparseMatrix limit(fine, fine);
  limit.setFromTriplets(weights.begin(), weights.end());  // sums repeated entries
  return limit;
}

/// The matrix taking control points to the limit points of the vertices of `levels` (at least 1)
/// uniform Catmull-Clark refinements: the linear map the sampled surface is.
SparseMatrix sampling_matrix(const QuadMesh& mesh, int levels) {
  std::unique_ptr<Far::TopologyRefiner> refiner = refiner_of(mesh);
  Far::TopologyRefiner::UniformOptions refinement(levels);
  refinement.fullTopologyInLastLevel = true;
  refiner->RefineUniform(refinement);
  const SparseMatrix limit = limit_matrix(*refiner);
  const auto fine = static_cast<int>(limit.rows());
  // The finest vertices from the control points: OpenSubdiv's stencils, factorized over the levels.
  Far::StencilTableFactoryReal<double>::Options options;
  options.generateIntermediateLevels = false;
  options.maxLevel = static_cast<unsigned>(levels);
  const std::unique_ptr<const Far::StencilTableReal<double>> stencils(
      Far::StencilTableFactoryReal<double>::Create(*refiner, options));
  ensure(stencils && stencils->GetNumStencils() == fine, kStage,
         "OpenSubdiv gave no stencils for the " + std::to_string(fine) + " refined points");
  // The stencil table is a row-compressed matrix already: its rows go in as they are, each
  // sorted by control point (through triplets, the 1.4M weights of gmsh_cerebral took 0.08 s).
  const std::vector<int>& sizes = stencils->GetSizes();
  const std::vector<Far::Index>& indices = stencils->GetControlIndices();
  const std::vector<double>& stencil_weights = stencils->GetWeights();
  Eigen::SparseMatrix<double, Eigen::RowMajor> refine(fine, static_cast<Eigen::Index>(mesh.points.size()));
  refine.reserve(Eigen::Map<const Eigen::VectorXi>(sizes.data(), fine));
  std::vector<std::pair<Far::Index, double>> row_weights;
  std::size_t k = 0;
  for (int row = 0; row < fine; ++row) {
    row_weights.clear();
    for (int j = 0; j < sizes[static_cast<std::size_t>(row)]; ++j, ++k)
      row_weights.emplace_back(indices[k], stencil_weights[k]);
    std::sort(row_weights.begin(), row_weights.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (std::size_t i = 0; i < row_weights.size(); ++i) {
      if (i > 0 && row_weights[i].first == row_weights[i - 1].first)
        refine.coeffRef(row, row_weights[i].first) += row_weights[i].second;
      else
        refine.insert(row, row_weights[i].first) = row_weights[i].second;
    }
  }
  refine.makeCompressed();
  return limit * refine;
}

Eigen::MatrixX3d rows_of(const std::vector<Vec3>& points) {
  Eigen::MatrixX3d matrix(points.size(), 3);
  for (std::size_t i = 0; i < points.size(); ++i) matrix.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return matrix;
}

std::vector<Vec3> points_of_rows(const Eigen::MatrixX3d& matrix) {
  std::vector<Vec3> points(static_cast<std::size_t>(matrix.rows()));
  for (std::size_t i = 0; i < points.size(); ++i) points[i] = matrix.row(static_cast<Eigen::Index>(i)).transpose();
  return points;
}

std::vector<Point> points_of(const std::vector<Vec3>& x) {
  std::vector<Point> points(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) points[i].x = x[i];
  return points;
}

/// Weights of a quad point's own limit point in the least-squares fit, against 1 for each sample:
/// inside, just enough to keep the grid from sliding along the input; on the open vessel ends, a
/// rim that nothing but its own points holds in place.
constexpr double kVertexWeight = 0.1;
constexpr double kRimWeight = 10.0;

struct Approximation {
  std::vector<Vec3> control;
  int rounds = 0;                    ///< solves that led to `control` (0: the interpolation was best)
  double max_sample_distance = 0.0;  ///< of the samples of `control`
};

/// Where between the input's flat facet (0) and its curved point-normal patch (1) a sample's
/// target lies. The facets are chords of the vessel: a surface fitted to them alone stays inside
/// the input's vertices by the chords' sagitta, one fitted to the patches outside the facets by
/// as much; halfway halves the larger of the two, which matters on coarse inputs (measured:
/// vampy_artery_tiny 0.55 -> 0.48 %, the fine models unchanged).
constexpr double kCurvedTarget = 0.5;

/// Least-squares fit of the limit surface to the input, beyond the paper's interpolation: the
/// limit points of `kSampleLevels` refinements (16 per quad) are pulled to the input near them
/// (kCurvedTarget), and each quad point's own limit point (weakly) to the quad point, in rounds
/// that re-project the samples (the matrix stays, so one factorization serves them all).
/// Interpolating only the quad points leaves the surface between them free to cut a bend or a
/// crotch, and on a faceted input makes it ripple; fitting the whole patch does neither.
/// `topology` is the quads' refiner, unrefined.
Approximation approximate_input(const QuadMesh& quads, const Far::TopologyRefiner& topology,
                                const TriangleMesh& input_mesh, const SurfaceLocator& input,
                                const std::vector<Vec3>& start, const SurfaceOptions& options) {
  const PointNormalTriangles curved(input_mesh);
  const SparseMatrix sampling = sampling_matrix(quads, kSampleLevels);
  const SparseMatrix vertex_limit = limit_matrix(topology);
  Eigen::VectorXd vertex_weight(static_cast<Eigen::Index>(quads.points.size()));
  for (Eigen::Index v = 0; v < vertex_weight.size(); ++v)
    vertex_weight[v] = topology.GetLevel(0).IsVertexBoundary(static_cast<Far::Index>(v)) ? kRimWeight : kVertexWeight;
  const SparseMatrix weighted_limit = vertex_weight.asDiagonal() * vertex_limit;
  const SparseMatrix normal =
      SparseMatrix(sampling.transpose() * sampling) + SparseMatrix(vertex_limit.transpose() * weighted_limit);
  const Eigen::SimplicialLDLT<SparseMatrix> solver(normal);
  if (solver.info() != Eigen::Success)
    throw SolverError(kStage, "the least-squares fit's normal matrix (" + std::to_string(normal.rows()) +
                                  " control points) could not be factorized");
  const Eigen::MatrixX3d held = weighted_limit.transpose() * rows_of(quads.points);
  Approximation result;
  Eigen::MatrixX3d control = rows_of(start), best = control;
  result.max_sample_distance = std::numeric_limits<double>::infinity();
  std::vector<SurfacePoint> nearest;
  Eigen::MatrixX3d targets(sampling.rows(), 3);
  for (int round = 0;; ++round) {
    const Eigen::MatrixX3d samples = sampling * control;
    // Last round's answers are close to this round's: they prune the search.
    nearest = input.nearest(points_of_rows(samples), round > 0 ? &nearest : nullptr);
    double distance = 0.0;
    for (Eigen::Index i = 0; i < samples.rows(); ++i) {
      const SurfacePoint& flat = nearest[static_cast<std::size_t>(i)];
      distance = std::max(distance, (samples.row(i).transpose() - flat.point).norm());
      targets.row(i) = (flat.point + kCurvedTarget * (curved.curved(flat) - flat.point)).transpose();
    }
    // Each round moves the samples only part of the way (their neighbours hold them back): stop
    // when a round gains less than a hundredth, and keep the better of its start and its end.
    const bool gained = distance < 0.99 * result.max_sample_distance;
    if (distance < result.max_sample_distance) {
      best = control;
      result.max_sample_distance = distance;
      result.rounds = round;  // the solves that led to it
    }
    if (!gained || round == options.approximation_rounds) break;
    control = solver.solve(sampling.transpose() * targets + held);
    if (solver.info() != Eigen::Success || !control.allFinite())
      throw SolverError(kStage, "the least-squares fit's solve failed in round " + std::to_string(round + 1));
  }
  result.control = points_of_rows(best);
  return result;
}

}  // namespace

SurfaceResult fit_surface(const QuadResult& quad, const TriangleMesh& trimmed_input, const SurfaceOptions& options,
                          const SurfaceLocator* input_locator) {
  if (!(options.tolerance > 0.0) || !(options.tolerance < 0.1))
    throw InvalidInputError(kStage, "the tolerance must be above 0 and below 0.1 of the bounding-box diagonal, not " +
                                        std::to_string(options.tolerance));
  if (options.levels < 0 || options.levels > 5)
    throw InvalidInputError(kStage,
                            "the surface levels must be between 0 and 5, not " + std::to_string(options.levels));
  if (!(options.weight > 0.0) || !(options.weight < 2.0) || options.max_iterations < 1)
    throw InvalidInputError(kStage, "the fit needs a step weight in (0, 2) and at least one iteration");
  if (options.approximation_rounds < 0 || options.approximation_rounds > 100)
    throw InvalidInputError(kStage, "the least-squares rounds must be between 0 and 100, not " +
                                        std::to_string(options.approximation_rounds));
  const QuadMesh& target = quad.mesh;
  ensure(
      !target.quads.empty() && quad.quad_branch.size() == target.quads.size(), kStage,
      std::to_string(target.quads.size()) + " quads with " + std::to_string(quad.quad_branch.size()) + " branch ids");
  const Stopwatch clock;
  SurfaceResult result;
  result.diagonal = bounding_box(trimmed_input.points).diagonal();
  result.tolerance = options.tolerance * result.diagonal;
  std::optional<SurfaceLocator> own_locator;
  if (!input_locator) input_locator = &own_locator.emplace(trimmed_input);
  input_locator->require_indexes(trimmed_input, kStage, "the trimmed input");
  const SurfaceLocator& input = *input_locator;

  // Progressive-iterative approximation: move every control point by its limit point's error
  // until all limit points are within the tolerance of the quad points.
  std::unique_ptr<Far::TopologyRefiner> refiner = refiner_of(target);
  const Far::PrimvarRefinerReal<double> primvar(*refiner);
  std::vector<Point> control = points_of(target.points), limit(control.size());
  for (;; ++result.iterations) {
    primvar.Limit(control, limit);
    result.max_fit_error = 0.0;
    for (std::size_t i = 0; i < control.size(); ++i)
      result.max_fit_error = std::max(result.max_fit_error, (target.points[i] - limit[i].x).norm());
    if (result.max_fit_error <= result.tolerance) break;
    if (result.iterations == options.max_iterations)
      throw SolverError(kStage, "the Catmull-Clark fit did not reach the tolerance " +
                                    std::to_string(result.tolerance) + " in " + std::to_string(options.max_iterations) +
                                    " iterations (error " + std::to_string(result.max_fit_error) + ")");
    for (std::size_t i = 0; i < control.size(); ++i) control[i].x += options.weight * (target.points[i] - limit[i].x);
  }
  result.control.quads = target.quads;
  for (const Point& p : control) result.control.points.push_back(p.x);
  if (options.approximation_rounds > 0) {
    const Approximation approximation =
        approximate_input(target, *refiner, trimmed_input, input, result.control.points, options);
    result.control.points = approximation.control;
    result.approximation_rounds = approximation.rounds;
    result.max_sample_distance = approximation.max_sample_distance;
    control = points_of(result.control.points);
  }
  result.control.attributes = target.attributes;

  // The fitted surface sampled: refine, then push the finest points to the limit.
  if (options.levels > 0) {
    Far::TopologyRefiner::UniformOptions refinement(options.levels);
    refinement.fullTopologyInLastLevel = true;  // the limit masks need every vertex's neighbourhood
    refiner->RefineUniform(refinement);
  }
  std::vector<Point> level_points = control;
  std::vector<int> parent(target.quads.size());  // sampled quad -> control quad
  std::iota(parent.begin(), parent.end(), 0);
  for (int level = 1; level <= options.levels; ++level) {
    std::vector<Point> finer(refiner->GetLevel(level).GetNumVertices());
    primvar.Interpolate(level, level_points, finer);
    level_points = std::move(finer);
    const Far::TopologyLevel& topology = refiner->GetLevel(level);
    std::vector<int> finer_parent(topology.GetNumFaces());
    for (int f = 0; f < topology.GetNumFaces(); ++f) finer_parent[f] = parent[topology.GetFaceParentFace(f)];
    parent = std::move(finer_parent);
  }
  std::vector<Point> on_limit(level_points.size());
  primvar.Limit(level_points, on_limit);
  const Far::TopologyLevel& finest = refiner->GetLevel(options.levels);
  for (const Point& p : on_limit) result.sampled.points.push_back(p.x);
  for (int f = 0; f < finest.GetNumFaces(); ++f) {
    const Far::ConstIndexArray v = finest.GetFaceVertices(f);
    result.sampled.quads.push_back({v[0], v[1], v[2], v[3]});
  }
  for (int q : parent) result.sampled_branch.push_back(quad.quad_branch[q]);
  result.sampled.attributes.cell_data.push_back(
      {"BranchId", std::vector<std::int32_t>(result.sampled_branch.begin(), result.sampled_branch.end())});
  result.fit_seconds = clock.seconds();
  // Each control quad's error, and the symmetric Hausdorff distance of the sampled surface to the
  // input, from one set of samples each way (those of symmetric_hausdorff): the sampled points
  // (and, where the sampled surface is coarser than the spacing, points between them) to the
  // input, and the input's samples to the sampled surface (a sharp edge of the input that the
  // smooth surface rounds off is seen only from that side).
  const TriangleMesh sampled_triangles = triangulated(result.sampled);
  const double spacing = DistanceOptions{}.relative_spacing * result.diagonal;
  const std::vector<double> distance = input.distances(result.sampled.points);
  const SurfaceSamples between = sample_surface(sampled_triangles, spacing, DistanceOptions{}.max_samples, false);
  const std::vector<double> distance_between = input.distances(between.points);
  const std::vector<double> jacobian = scaled_jacobians(result.sampled);
  result.quad_error.assign(target.quads.size(), 0.0);
  result.quad_min_jacobian.assign(target.quads.size(), 1.0);
  for (std::size_t f = 0; f < result.sampled.quads.size(); ++f) {
    double& error = result.quad_error[static_cast<std::size_t>(parent[f])];
    for (int v : result.sampled.quads[f]) error = std::max(error, distance[static_cast<std::size_t>(v)]);
    double& jacobian_min = result.quad_min_jacobian[static_cast<std::size_t>(parent[f])];
    jacobian_min = std::min(jacobian_min, jacobian[f]);
  }
  const auto quad_of_triangle = [&](int triangle) {
    return static_cast<std::size_t>(parent[static_cast<std::size_t>(triangle / 2)]);
  };
  for (std::size_t i = 0; i < between.points.size(); ++i) {
    double& error = result.quad_error[quad_of_triangle(between.triangle[i])];
    error = std::max(error, distance_between[i]);
  }
  result.distance.forward = 0.0;
  for (double d : distance) result.distance.forward = std::max(result.distance.forward, d);
  for (double d : distance_between) result.distance.forward = std::max(result.distance.forward, d);
  const SurfaceLocator sampled(sampled_triangles);
  const SurfaceSamples input_samples = sample_surface(trimmed_input, spacing);
  const std::vector<SurfacePoint> nearest = sampled.nearest(input_samples.points);
  result.distance.backward = 0.0;
  for (std::size_t i = 0; i < nearest.size(); ++i) {
    const double d = (nearest[i].point - input_samples.points[i]).norm();
    double& error = result.quad_error[quad_of_triangle(nearest[i].triangle)];
    error = std::max(error, d);
    result.distance.backward = std::max(result.distance.backward, d);
  }
  result.distance.hausdorff = std::max(result.distance.forward, result.distance.backward);
  result.distance.relative = result.distance.hausdorff / result.diagonal;
  return result;
}

}  // namespace tubemesh
