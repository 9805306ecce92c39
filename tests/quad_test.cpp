// SPDX-License-Identifier: GPL-3.0-or-later
// Parameterization and quad mesh: one U x V grid per branch, conforming across junctions,
// outward, closed except at the vessel ends, every point on the input surface, no bad quad; on
// the synthetic examples, random trees and every real model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

#include "test_support.h"
#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/quality/scaled_jacobian.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

struct QuadRun {
  RepairResult surface;
  DecompositionResult decomposition;
  ParameterizationResult parameterization;
  QuadResult quad;
};

QuadRun quads_of(const PolygonSoup& soup, const ParameterizationOptions& options = {}) {
  QuadRun run;
  run.surface = repair_surface(soup);
  run.decomposition = decompose(run.surface, extract_centerline(run.surface));
  run.parameterization = parameterize(run.decomposition, options);
  run.quad = build_quad_mesh(run.decomposition, run.parameterization);
  return run;
}

/// The checks every quad mesh must pass; returns its scaled Jacobian summary.
QualitySummary expect_valid(const QuadRun& run) {
  const QuadMesh& mesh = run.quad.mesh;
  EXPECT_FALSE(mesh.quads.empty());
  // Structured: branch b's own quads are exactly its U x V grid, on its grid points.
  for (std::size_t b = 0; b < run.parameterization.branches.size(); ++b) {
    const BranchParameterization& branch = run.parameterization.branches[b];
    int grid_quads = 0;
    for (std::size_t q = 0; q < mesh.quads.size(); ++q)
      grid_quads += run.quad.quad_branch[q] == static_cast<int>(b) && !run.quad.quad_on_cap[q];
    EXPECT_EQ(grid_quads, branch.u_intervals() * branch.v_intervals) << "branch " << b;
    EXPECT_EQ(run.quad.grid[b].size(), static_cast<std::size_t>((branch.u_intervals() + 1) * branch.v_intervals));
    EXPECT_EQ(std::set<int>(run.quad.grid[b].begin(), run.quad.grid[b].end()).size(), run.quad.grid[b].size())
        << "branch " << b << ": a grid point used twice";
    EXPECT_GE(branch.u_intervals(), 2);
  }
  // Conforming and manifold, consistently oriented, closed except at the vessel ends.
  const QuadTopology topology = quad_topology(mesh);
  EXPECT_EQ(topology.non_manifold_edges, 0);
  EXPECT_EQ(topology.misoriented_edges, 0);
  EXPECT_EQ(topology.unused_points, 0);
  EXPECT_EQ(topology.boundary_loops, static_cast<int>(run.surface.ends.size()));
  // Outward like the input: the enclosed volume is positive and close to the input's.
  const double volume = enclosed_volume(triangulated(mesh));
  const double input_volume = enclosed_volume(run.decomposition.mesh);
  EXPECT_GT(volume, 0.0);
  EXPECT_NEAR(volume, input_volume, 0.1 * input_volume);
  // On the input surface.
  const double diagonal = bounding_box(run.surface.mesh.points).diagonal();
  EXPECT_LT(max_point_distance(mesh.points, run.decomposition.mesh), 1e-9 * diagonal);
  // Labelled.
  EXPECT_EQ(mesh.attributes.cell_data.at(0).name, "BranchId");
  EXPECT_EQ(mesh.attributes.cell_data.at(0).size(), mesh.quads.size());
  const QualitySummary quality = summarize(scaled_jacobians(mesh));
  EXPECT_EQ(quality.inverted, 0u);
  EXPECT_GT(quality.min, 0.0);
  return quality;
}

TEST(Quad, EverySyntheticExampleGivesGoodStructuredQuads) {
  for (const char* name : {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "pentafurcation",
                           "loop", "aneurysm", "stub", "capped"}) {
    SCOPED_TRACE(name);
    const QuadRun run = quads_of(testing::soup_of(synth::make_example(name).surface));
    const QualitySummary quality = expect_valid(run);
    EXPECT_GE(quality.median, 0.95);
    EXPECT_GE(quality.min, 0.3);
    std::printf("quad %-14s %6zu quads, scaled Jacobian min %.3f median %.3f\n", name, quality.count, quality.min,
                quality.median);
  }
}

TEST(Quad, BlindEndsGetAPoleFreeDiskTemplate) {
  for (const char* name : {"aneurysm", "stub"}) {
    SCOPED_TRACE(name);
    const QuadRun run = quads_of(testing::soup_of(synth::make_example(name).surface));
    int cap_quads = 0;
    std::map<int, int> valence;  // point -> quads around it, on the caps
    for (std::size_t q = 0; q < run.quad.mesh.quads.size(); ++q)
      if (run.quad.quad_on_cap[q]) {
        ++cap_quads;
        for (int p : run.quad.mesh.quads[q]) ++valence[p];
      }
    // Rings of V quads and an n x m centre with 2 (n + m) = V: the O-grid block's, or V / 4 wide.
    int V = 0, n = 0;
    for (std::size_t b = 0; b < run.decomposition.branches.size(); ++b)
      if (!run.decomposition.branches[b].cap_triangles.empty()) {
        V = run.parameterization.branches[b].v_intervals;
        n = run.parameterization.branches[b].block_side;
      }
    ASSERT_GT(V, 0);
    EXPECT_EQ(V % 2, 0);
    if (n == 0) n = V / 4;
    const int m = V / 2 - n;
    EXPECT_EQ((cap_quads - n * m) % V, 0);
    // Both round ends are about hemispheres, whose single ring would be 1.4 x as long as wide.
    const int rings = (cap_quads - n * m) / V;
    EXPECT_GE(rings, 2);
    EXPECT_LE(rings, 3);
    for (const auto& [point, quads] : valence) EXPECT_LE(quads, 4) << "a pole at point " << point;
  }
}

TEST(Quad, RandomTreesGiveGoodStructuredQuads) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    synth::ExampleOptions options;
    options.seed = seed;
    options.branches = 10 + static_cast<int>(6 * seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    const QualitySummary quality =
        expect_valid(quads_of(testing::soup_of(synth::make_example("random", options).surface)));
    EXPECT_GE(quality.median, 0.95);
    EXPECT_GE(quality.min, 0.3);
  }
}

TEST(Quad, DensityAndCircumferentialCountScaleTheGrid) {
  const QuadRun coarse = quads_of(testing::soup_of(synth::make_example("y").surface));
  const DecompositionResult& d = coarse.decomposition;
  ParameterizationOptions finer;
  finer.density = 2.0;
  const ParameterizationResult fine = parameterize(d, finer);
  ParameterizationOptions around;
  around.circumferential = 24;
  const ParameterizationResult many = parameterize(d, around);
  int coarse_quads = 0, fine_quads = 0;
  for (std::size_t b = 0; b < d.branches.size(); ++b) {
    SCOPED_TRACE("branch " + std::to_string(b));
    const auto& c = coarse.parameterization.branches[b];
    const auto& f = fine.branches[b];
    EXPECT_GE(f.v_intervals, c.v_intervals);
    coarse_quads += c.u_intervals() * c.v_intervals;
    fine_quads += f.u_intervals() * f.v_intervals;
    // About square quads at any density: U / V is the branch's length over its circumference.
    EXPECT_NEAR(static_cast<double>(f.u_intervals()) / f.v_intervals,
                static_cast<double>(c.u_intervals()) / c.v_intervals,
                0.25 * static_cast<double>(c.u_intervals()) / c.v_intervals);
    EXPECT_GE(many.branches[b].v_intervals, 24);
  }
  // Twice the density: four times the quads where the minimum count does not hold them up.
  EXPECT_GE(fine_quads, 2.5 * coarse_quads);
  EXPECT_LE(fine_quads, 4.5 * coarse_quads);
  EXPECT_NEAR(fine.element_size, 0.5 * coarse.parameterization.element_size, 1e-12);
  (void)expect_valid({coarse.surface, d, fine, build_quad_mesh(d, fine)});
  ParameterizationOptions bad;
  bad.circumferential = 2;
  EXPECT_THROW((void)parameterize(d, bad), InvalidInputError);
  bad = {};
  bad.density = 0.0;
  EXPECT_THROW((void)parameterize(d, bad), InvalidInputError);
  bad.density = 1000.0;  // some hundred million quads: refused before any memory is spent
  EXPECT_THROW((void)parameterize(d, bad), InvalidInputError);
}

TEST(Quad, APatchWhoseMapFoldsIsRefusedWithWhereItFolds) {
  // The weights are kept positive, so a map folds only where the input brought it: one triangle
  // of the cylinder's wall turned over (its corners in the other order) is reversed in the map,
  // and the parameterization refuses with its position, not an internal error.
  QuadRun tube = quads_of(testing::soup_of(synth::make_example("cylinder").surface));
  DecompositionResult& d = tube.decomposition;
  const std::size_t turned = d.mesh.triangles.size() / 2;
  ASSERT_EQ(d.triangle_branch[turned], 0);
  std::swap(d.mesh.triangles[turned][1], d.mesh.triangles[turned][2]);
  const auto& t = d.mesh.triangles[turned];
  const Vec3 at = (d.mesh.points[t[0]] + d.mesh.points[t[1]] + d.mesh.points[t[2]]) / 3.0;
  try {
    (void)parameterize(d);
    FAIL() << "a patch with a triangle turned over was parameterized";
  } catch (const NotMeshableError& error) {
    const std::string message = error.what();
    std::printf("%s\n", message.c_str());
    EXPECT_NE(message.find("parameterization"), std::string::npos) << message;
    EXPECT_NE(message.find("1 triangle(s) fold over"), std::string::npos) << message;
    EXPECT_NE(message.find(format_position(at)), std::string::npos) << message;
  }
}

TEST(Quad, CountsFollowEachBranchsTubeNotItsJunctionCut) {
  // The Y's radii are 1 (parent), 0.906 and 0.634; its junction contours run obliquely over the
  // parent's wall, 10 to 20 % longer than the tube around.
  const QuadRun y = quads_of(testing::soup_of(synth::make_example("y").surface));
  const double r1 = 1.0 / std::cbrt(1.343);
  std::vector<double> radii{1.0, r1, 0.7 * r1}, tube, junction;
  for (std::size_t b = 0; b < y.decomposition.branches.size(); ++b) {
    tube.push_back(y.parameterization.branches[b].circumference / (2.0 * std::numbers::pi));
    for (const Contour& contour : y.decomposition.branches[b].contours)
      if (contour.kind == ContourKind::junction) junction.push_back(contour.length / (2.0 * std::numbers::pi));
    std::printf("branch %zu: radius as a tube %.4f, at its junction contour %.4f\n", b, tube.back(), junction.back());
  }
  std::sort(tube.begin(), tube.end());
  std::sort(junction.begin(), junction.end());
  std::sort(radii.begin(), radii.end());
  for (int b = 0; b < 3; ++b) {
    EXPECT_NEAR(tube[b], radii[b], 0.04 * radii[b]) << "the tube's circumference misses the radius";
    EXPECT_GT(junction[b], 1.05 * radii[b]) << "the junction's contour is not longer (the test shows nothing)";
  }
  // A branch's own density raises its counts around and along, and only where asked.
  ParameterizationOptions one_denser;
  one_denser.branch_density.assign(3, 1.0);
  const int densest =
      static_cast<int>(std::max_element(y.parameterization.branches.begin(), y.parameterization.branches.end(),
                                        [](const auto& a, const auto& b) { return a.v_intervals < b.v_intervals; }) -
                       y.parameterization.branches.begin());
  one_denser.branch_density[densest] = 2.0;
  const ParameterizationResult denser = parameterize(y.decomposition, one_denser);
  // Its junction's segments take the mean of both sides' factors, so it gains less than 2 x.
  const BranchParameterization &before = y.parameterization.branches[densest], &after = denser.branches[densest];
  std::printf("branch %d at 2 x: %d x %d quads, from %d x %d\n", densest, after.u_intervals(), after.v_intervals,
              before.u_intervals(), before.v_intervals);
  EXPECT_GE(after.v_intervals, 1.25 * before.v_intervals);
  EXPECT_GE(after.u_intervals(), 1.25 * before.u_intervals());
  EXPECT_DOUBLE_EQ(denser.element_size, y.parameterization.element_size);
  ParameterizationOptions bad;
  bad.branch_density = {1.0, 1.0};
  EXPECT_THROW((void)parameterize(y.decomposition, bad), InvalidInputError);
  bad.branch_density = {1.0, 0.0, 1.0};
  EXPECT_THROW((void)parameterize(y.decomposition, bad), InvalidInputError);
}

/// The decomposition with every length multiplied by `k`.
DecompositionResult scaled(DecompositionResult d, double k) {
  for (Vec3& p : d.mesh.points) p *= k;
  for (CenterlineNode& node : d.centerline.graph.nodes) {
    node.position *= k;
    node.radius *= k;
  }
  for (CenterlineBranch& branch : d.centerline.branches) branch.length *= k;
  for (BranchPatch& patch : d.branches) {
    patch.area *= k * k;
    for (Contour& contour : patch.contours) {
      contour.length *= k;
      for (ContourSegment& segment : contour.segments) segment.length *= k;
    }
  }
  return d;
}

TEST(Quad, TheUnitsOfTheInputDoNotMatter) {
  const QuadRun unit = quads_of(testing::soup_of(synth::make_example("trifurcation").surface));
  const double k = 1000.0;  // millimetres to micrometres
  const ParameterizationResult micro = parameterize(scaled(unit.decomposition, k));
  ASSERT_EQ(unit.parameterization.branches.size(), micro.branches.size());
  EXPECT_NEAR(micro.element_size, k * unit.parameterization.element_size, 1e-9 * micro.element_size);
  EXPECT_EQ(micro.segment_intervals, unit.parameterization.segment_intervals);
  for (std::size_t b = 0; b < micro.branches.size(); ++b) {
    EXPECT_EQ(unit.parameterization.branches[b].u_intervals(), micro.branches[b].u_intervals());
    EXPECT_EQ(unit.parameterization.branches[b].v_intervals, micro.branches[b].v_intervals);
  }
}

TEST(Quad, RealModelsGiveStructuredQuadsWithoutInversion) {
  TUBEMESH_REQUIRE_REAL_DATA();
  const std::vector<std::string> files = testing::real_mesh_files();
  ASSERT_EQ(files.size(), 15u) << "the manifest's mesh files";
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const QuadRun run = quads_of(read_polygon_soup(testing::real_data_dir() / file));
    const QualitySummary quality = expect_valid(run);
    // No sliver either: the worst are 0.28 (v4a) to 0.31 (gmsh_aorta2, 0.03 before its junction
    // contour points could slide).
    EXPECT_GT(quality.min, 0.2);
    std::printf("quad %-38s %6zu quads, scaled Jacobian min %.3f median %.3f\n", file.c_str(), quality.count,
                quality.min, quality.median);
  }
}

}  // namespace
}  // namespace tubemesh
