// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/surface/surface.h"

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "tubemesh/core/error.h"
#include "tubemesh/core/progress.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "surface";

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

std::vector<Point> points_of(const std::vector<Vec3>& x) {
  std::vector<Point> points(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) points[i].x = x[i];
  return points;
}

}  // namespace

SurfaceResult fit_surface(const QuadResult& quad, const TriangleMesh& trimmed_input, const SurfaceOptions& options) {
  if (!(options.tolerance > 0.0) || !(options.tolerance < 0.1))
    throw InvalidInputError(kStage, "the tolerance must be above 0 and below 0.1 of the bounding-box diagonal, not " +
                                        std::to_string(options.tolerance));
  if (options.levels < 0 || options.levels > 5)
    throw InvalidInputError(kStage,
                            "the surface levels must be between 0 and 5, not " + std::to_string(options.levels));
  if (!(options.weight > 0.0) || !(options.weight < 2.0) || options.max_iterations < 1)
    throw InvalidInputError(kStage, "the fit needs a step weight in (0, 2) and at least one iteration");
  const QuadMesh& target = quad.mesh;
  ensure(
      !target.quads.empty() && quad.quad_branch.size() == target.quads.size(), kStage,
      std::to_string(target.quads.size()) + " quads with " + std::to_string(quad.quad_branch.size()) + " branch ids");
  const Stopwatch clock;
  SurfaceResult result;
  result.diagonal = bounding_box(trimmed_input.points).diagonal();
  result.tolerance = options.tolerance * result.diagonal;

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
  const std::vector<double> distance = point_distances(result.sampled.points, trimmed_input);
  const std::vector<double> jacobian = scaled_jacobians(result.sampled);
  result.quad_error.assign(target.quads.size(), 0.0);
  result.quad_min_jacobian.assign(target.quads.size(), 1.0);
  for (std::size_t f = 0; f < result.sampled.quads.size(); ++f) {
    const int q = parent[f];
    for (int v : result.sampled.quads[f]) result.quad_error[q] = std::max(result.quad_error[q], distance[v]);
    result.quad_min_jacobian[q] = std::min(result.quad_min_jacobian[q], jacobian[f]);
  }
  return result;
}

}  // namespace tubemesh
