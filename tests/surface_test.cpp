// SPDX-License-Identifier: GPL-3.0-or-later
// Catmull-Clark fit: converges with every limit point within the tolerance, the sampled surface
// stays an all-quad, conforming mesh labelled by branch, close to the trimmed input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "test_support.h"
#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/quality/scaled_jacobian.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/surface/point_normal_triangles.h"
#include "tubemesh/surface/refine_rows.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

struct SurfaceRun {
  RepairResult input;
  DecompositionResult decomposition;
  ParameterizationResult parameterization;
  QuadResult quad;         ///< as first built
  RefinedSurface surface;  ///< surface.quad: with the inserted rows
};

SurfaceRun fitted(const PolygonSoup& soup, const SurfaceOptions& options = {}) {
  SurfaceRun run;
  run.input = repair_surface(soup);
  run.decomposition = decompose(run.input, extract_centerline(run.input));
  run.parameterization = parameterize(run.decomposition);
  run.quad = build_quad_mesh(run.decomposition, run.parameterization);
  run.surface = fit_refined_surface(run.decomposition, run.parameterization, run.quad, {}, options);
  return run;
}

void expect_valid(const SurfaceRun& run, const SurfaceOptions& options = {}) {
  const SurfaceResult& s = run.surface.fit;
  const QuadResult& quad = run.surface.quad;
  EXPECT_LE(s.max_fit_error, s.tolerance);
  EXPECT_NEAR(s.tolerance, options.tolerance * bounding_box(run.decomposition.mesh.points).diagonal(), 1e-12);
  EXPECT_EQ(s.control.quads, quad.mesh.quads) << "the control mesh keeps the quad mesh's topology";
  // Rows only ever add quads, and the refined quad mesh is as conforming as the first.
  EXPECT_GE(quad.mesh.quads.size(), run.quad.mesh.quads.size());
  EXPECT_EQ(run.surface.inserted_rows > 0, run.surface.rounds > 0);
  const QuadTopology quad_mesh = quad_topology(quad.mesh);
  EXPECT_EQ(quad_mesh.non_manifold_edges, 0);
  EXPECT_EQ(quad_mesh.misoriented_edges, 0);
  EXPECT_EQ(quad_mesh.boundary_loops, static_cast<int>(run.input.ends.size()));
  // The refinement's error estimate is a subset of the Hausdorff distance's samples, both ways.
  ASSERT_EQ(s.quad_error.size(), quad.mesh.quads.size());
  EXPECT_LE(run.surface.max_quad_error_relative * s.diagonal, run.surface.distance.hausdorff * (1 + 1e-9));
  std::size_t children = 1;
  for (int l = 0; l < options.levels; ++l) children *= 4;
  ASSERT_EQ(s.sampled.quads.size(), children * quad.mesh.quads.size());
  ASSERT_EQ(s.sampled_branch.size(), s.sampled.quads.size());
  // Every branch keeps its share of quads: each control quad has 4^levels children.
  std::vector<std::size_t> per_branch_control, per_branch_sampled;
  for (int b : quad.quad_branch) {
    per_branch_control.resize(std::max<std::size_t>(per_branch_control.size(), b + 1));
    ++per_branch_control[b];
  }
  for (int b : s.sampled_branch) {
    per_branch_sampled.resize(std::max<std::size_t>(per_branch_sampled.size(), b + 1));
    ++per_branch_sampled[b];
  }
  ASSERT_EQ(per_branch_sampled.size(), per_branch_control.size());
  for (std::size_t b = 0; b < per_branch_control.size(); ++b)
    EXPECT_EQ(per_branch_sampled[b], children * per_branch_control[b]) << "branch " << b;
  EXPECT_EQ(s.sampled.attributes.cell_data.at(0).name, "BranchId");
  const QuadTopology topology = quad_topology(s.sampled);
  EXPECT_EQ(topology.non_manifold_edges, 0);
  EXPECT_EQ(topology.misoriented_edges, 0);
  EXPECT_EQ(topology.boundary_loops, static_cast<int>(run.input.ends.size()));
  EXPECT_EQ(run.surface.distance.relative, run.surface.distance.hausdorff / s.diagonal);
}

TEST(Surface, EverySyntheticExampleFitsWithinTheTolerance) {
  for (const char* name : {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "pentafurcation",
                           "loop", "aneurysm", "stub", "capped"}) {
    SCOPED_TRACE(name);
    const SurfaceRun run = fitted(testing::soup_of(synth::make_example(name).surface));
    expect_valid(run);
    const QualitySummary quality = summarize(scaled_jacobians(run.surface.fit.sampled));
    EXPECT_EQ(quality.inverted, 0);
    EXPECT_GT(quality.median, 0.95);
    // The bar: 0.5 % of the diagonal (the synthetic examples reach 0.05 to 0.33 %).
    EXPECT_LT(run.surface.distance.relative, 0.005);
    std::printf(
        "surface %-14s %6zu quads, %2d iterations, Hausdorff %.3f %% of the diagonal, scaled Jacobian min %.3f\n", name,
        run.surface.fit.sampled.quads.size(), run.surface.fit.iterations, 100.0 * run.surface.distance.relative,
        quality.min);
  }
}

TEST(Surface, ATighterToleranceTakesMoreIterations) {
  const PolygonSoup y = testing::soup_of(synth::make_example("y").surface);
  SurfaceOptions loose, tight;
  loose.tolerance = 0.002;
  tight.tolerance = 0.0001;
  loose.max_distance = tight.max_distance = 0.0;  // the same quad mesh for both
  tight.levels = 1;
  const SurfaceRun a = fitted(y, loose), b = fitted(y, tight);
  expect_valid(a, loose);
  expect_valid(b, tight);
  EXPECT_GT(b.surface.fit.iterations, a.surface.fit.iterations);
  SurfaceOptions bad;
  bad.tolerance = 0.0;
  EXPECT_THROW((void)fit_surface(a.quad, a.decomposition.mesh, bad), InvalidInputError);
  bad = {};
  bad.levels = 9;
  EXPECT_THROW((void)fit_surface(a.quad, a.decomposition.mesh, bad), InvalidInputError);
  bad = {};
  bad.max_iterations = 1;
  bad.tolerance = 1e-9 + 0.0;
  EXPECT_THROW((void)fit_surface(a.quad, a.decomposition.mesh, bad), SolverError);
}

TEST(Surface, TheLeastSquaresFitComesCloserThanInterpolationAlone) {
  // At most this fraction of the interpolation's Hausdorff distance (measured: 0.58 and 0.82).
  for (const auto& [name, ratio] : {std::pair{"y", 0.7}, std::pair{"aneurysm", 0.9}}) {
    SCOPED_TRACE(name);
    const PolygonSoup soup = testing::soup_of(synth::make_example(name).surface);
    SurfaceOptions interpolating, approximating;
    interpolating.approximation_rounds = 0;
    interpolating.max_distance = approximating.max_distance = 0.0;  // the same quad mesh for both
    const SurfaceRun a = fitted(soup, interpolating), b = fitted(soup, approximating);
    expect_valid(a, interpolating);
    expect_valid(b, approximating);
    EXPECT_EQ(a.surface.fit.approximation_rounds, 0);
    EXPECT_GT(b.surface.fit.approximation_rounds, 0) << "the interpolation was kept";
    // Every sampled point is on the limit surface the rounds fitted, so their figure bounds it.
    EXPECT_GT(b.surface.fit.max_sample_distance, 0.0);
    EXPECT_LE(b.surface.fit.max_sample_distance, b.surface.distance.forward * (1 + 1e-9));
    EXPECT_LT(b.surface.distance.hausdorff, ratio * a.surface.distance.hausdorff);
    EXPECT_LT(*std::max_element(b.surface.fit.quad_error.begin(), b.surface.fit.quad_error.end()),
              *std::max_element(a.surface.fit.quad_error.begin(), a.surface.fit.quad_error.end()));
  }
  const SurfaceRun run = fitted(testing::soup_of(synth::make_example("cylinder").surface));
  SurfaceOptions bad;
  bad.approximation_rounds = -1;
  EXPECT_THROW((void)fit_surface(run.quad, run.decomposition.mesh, bad), InvalidInputError);
  bad.approximation_rounds = 101;
  EXPECT_THROW((void)fit_surface(run.quad, run.decomposition.mesh, bad), InvalidInputError);
}

TEST(Surface, PointNormalTrianglesRoundAFacetedCylinderOut) {
  // 8 facets around: a triangle's centroid lies 12 % inside the circle, its curved patch 5 %.
  const TriangleMesh cylinder = testing::open_cylinder(12, 8, 1.0, 4.0);
  const PointNormalTriangles curved(cylinder);
  int checked = 0;
  for (int t = 0; t < static_cast<int>(cylinder.triangles.size()); ++t) {
    const auto& tri = cylinder.triangles[static_cast<std::size_t>(t)];
    const Vec3 centroid = (cylinder.points[tri[0]] + cylinder.points[tri[1]] + cylinder.points[tri[2]]) / 3.0;
    if (centroid.z() < 1.0 || centroid.z() > 3.0) continue;  // the open rims' normals lean
    const double flat = std::hypot(centroid.x(), centroid.y());
    const Vec3 p = curved.curved({centroid, t});
    EXPECT_LT(std::abs(std::hypot(p.x(), p.y()) - 1.0), 0.5 * (1.0 - flat)) << "triangle " << t;
    for (int k = 0; k < 3; ++k)  // through the corners
      EXPECT_LT((curved.curved({cylinder.points[tri[k]], t}) - cylinder.points[tri[k]]).norm(), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

TEST(Surface, RowsAreAddedWhereTheFitStraysAndBringItCloser) {
  // The aneurysm's farthest quad strays 1.4 % of the diagonal at first, and rows bring it to
  // 0.24 %.  (Where quads stray across their branch, as at the y's crotch or round the bent
  // tube's facets, rows do not help and the round is not kept.)
  const PolygonSoup aneurysm = testing::soup_of(synth::make_example("aneurysm").surface);
  SurfaceOptions none, target;
  none.max_distance = 0.0;
  target.max_distance = 0.001;    // tighter than the aneurysm's first fit
  target.max_densifications = 0;  // rows only
  const SurfaceRun a = fitted(aneurysm, none), b = fitted(aneurysm, target);
  expect_valid(a, none);
  expect_valid(b, target);
  EXPECT_EQ(a.surface.rounds, 0);
  EXPECT_EQ(a.surface.quad.mesh.quads, a.quad.mesh.quads);
  ASSERT_GT(b.surface.rounds, 0);
  EXPECT_GT(b.surface.quad.mesh.quads.size(), b.quad.mesh.quads.size());
  EXPECT_LT(b.surface.max_quad_error_relative, a.surface.max_quad_error_relative);
  // Rows only: every branch keeps its V around, so the contours (and the junctions) stay as they were.
  ASSERT_EQ(b.surface.parameterization.branches.size(), b.parameterization.branches.size());
  for (std::size_t branch = 0; branch < b.parameterization.branches.size(); ++branch) {
    const auto V = static_cast<std::size_t>(b.parameterization.branches[branch].v_intervals);
    EXPECT_EQ(b.surface.parameterization.branches[branch].v_intervals, b.parameterization.branches[branch].v_intervals);
    EXPECT_EQ(b.surface.quad.grid[branch].size() % V, 0U) << "branch " << branch;
    EXPECT_GE(b.surface.quad.grid[branch].size(), b.quad.grid[branch].size()) << "branch " << branch;
  }
  SurfaceOptions bad;
  bad.max_distance = -0.01;
  EXPECT_THROW((void)fit_refined_surface(a.decomposition, a.parameterization, a.quad, {}, bad), InvalidInputError);
  bad = {};
  bad.max_refinements = 11;
  EXPECT_THROW((void)fit_refined_surface(a.decomposition, a.parameterization, a.quad, {}, bad), InvalidInputError);
}

TEST(Surface, WhereRowsDoNotReachTheTargetTheTreeIsParameterizedMoreDensely) {
  // sv_mel: 166 quads at first, 12 around its branches; rows alone leave its crotch at 0.55 %.
  TUBEMESH_REQUIRE_REAL_DATA();
  const RepairResult input =
      repair_surface(read_polygon_soup(testing::real_data_dir() / "sv_mel_bifurcation_aneurysm.vtp"));
  const DecompositionResult decomposition = decompose(input, extract_centerline(input));
  const ParameterizationOptions defaults;
  const ParameterizationResult parameterization = parameterize(decomposition, defaults);
  const QuadResult quad = build_quad_mesh(decomposition, parameterization);
  SurfaceOptions rows_only;
  rows_only.max_densifications = 0;
  const RefinedSurface a = fit_refined_surface(decomposition, parameterization, quad, defaults, rows_only);
  const RefinedSurface b = fit_refined_surface(decomposition, parameterization, quad, defaults);
  EXPECT_EQ(a.densifications, 0);
  EXPECT_EQ(a.densifications_tried, 0);
  EXPECT_EQ(a.branch_density, std::vector<double>(decomposition.branches.size(), 1.0));
  EXPECT_GT(a.max_quad_error_relative, SurfaceOptions{}.max_distance);
  ASSERT_GT(b.densifications, 0);
  EXPECT_GE(b.densifications_tried, b.densifications);
  EXPECT_LE(b.densifications_tried, SurfaceOptions{}.max_densifications);
  // Denser where the fit was far, by 1.5 per step, and not everywhere.
  ASSERT_EQ(b.branch_density.size(), decomposition.branches.size());
  const double densest = *std::max_element(b.branch_density.begin(), b.branch_density.end());
  EXPECT_GT(densest, 1.0);
  EXPECT_LE(densest, std::pow(1.5, b.densifications) * (1.0 + 1e-12));
  for (const double factor : b.branch_density) {
    const double steps = std::log(factor) / std::log(1.5);
    EXPECT_NEAR(steps, std::round(steps), 1e-9) << factor;
  }
  EXPECT_GT(b.quad.mesh.quads.size(), a.quad.mesh.quads.size());
  EXPECT_LT(b.max_quad_error_relative, a.max_quad_error_relative);
  EXPECT_LT(b.distance.relative, 0.005);
  // What was fitted is what is reported: the parameterization kept matches the quad mesh.
  ASSERT_EQ(b.parameterization.branches.size(), b.quad.grid.size());
  for (std::size_t branch = 0; branch < b.quad.grid.size(); ++branch) {
    const BranchParameterization& p = b.parameterization.branches[branch];
    EXPECT_EQ(b.quad.grid[branch].size(), static_cast<std::size_t>(p.u_intervals() + 1) * p.v_intervals)
        << "branch " << branch;
  }
  SurfaceOptions bad;
  bad.max_densifications = 6;
  EXPECT_THROW((void)fit_refined_surface(decomposition, parameterization, quad, defaults, bad), InvalidInputError);
}

TEST(Surface, RealModelsConverge) {
  TUBEMESH_REQUIRE_REAL_DATA();
  for (const char* file : {"vmtk_aorta-surface.stl", "v4a_aneurysm_vascular_model.stl", "sv_demo_aorta_iliac.vtp",
                           "gmsh_carotid.stl", "gmsh_aorta2.stl", "gmsh_cerebral.stl", "gmsh_bypass.stl",
                           "vampy_artery_tiny.stl", "xray_phantom_coronary_TRI3_coarse.stl", "openfoam_torus.obj"}) {
    SCOPED_TRACE(file);
    const SurfaceRun run = fitted(read_polygon_soup(testing::real_data_dir() / file));
    expect_valid(run);
    const QualitySummary quality = summarize(scaled_jacobians(run.surface.fit.sampled));
    std::printf("surface %-38s %6zu quads, %2d iterations, Hausdorff %.3f %%, scaled Jacobian min %.3f median %.3f\n",
                file, run.surface.fit.sampled.quads.size(), run.surface.fit.iterations,
                100.0 * run.surface.distance.relative, quality.min, quality.median);
  }
}

}  // namespace
}  // namespace tubemesh
