// SPDX-License-Identifier: GPL-3.0-or-later
// Hex stage: Catmull-Clark solid subdivision gives a conforming all-hex mesh whose boundary is the
// Catmull-Clark refinement of the fitted control mesh, closed by the vessel ends' patches, with no
// inverted hex, close to the input and enclosing its volume.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "test_support.h"
#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/error.h"
#include "tubemesh/hex/flow_extensions.h"
#include "tubemesh/hex/hex.h"
#include "tubemesh/hex/solid_subdivision.h"
#include "tubemesh/hex/vessel_wall.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

CellComplex unit_cube() {
  CellComplex cells;
  for (int k = 0; k < 8; ++k) {
    const int x = (k == 1 || k == 2 || k == 5 || k == 6) ? 1 : 0, y = (k % 4 >= 2) ? 1 : 0, z = k >= 4 ? 1 : 0;
    cells.points.emplace_back(x, y, z);
  }
  cells.point_label.assign(8, 0);
  cells.add_cell(hex_faces({0, 1, 2, 3, 4, 5, 6, 7}), 3);
  return cells;
}

TEST(HexSubdivision, ACubeSplitsIntoEightWithTheCatmullClarkRulesOnItsBoundary) {
  const SubdividedMesh fine = subdivide(unit_cube());
  ASSERT_EQ(fine.hexes.size(), 8u);
  EXPECT_EQ(fine.boundary.quads.size(), 24u);
  EXPECT_EQ(std::count(fine.hex_branch.begin(), fine.hex_branch.end(), 3), 8);
  // A corner of valence 3: ((n - 2) P + sum of neighbours / n + sum of face points / n) / n.
  EXPECT_TRUE(fine.points[0].isApprox(Vec3::Constant(2.0 / 9.0), 1e-12)) << fine.points[0].transpose();
  // The cell point is the mean of the centroids of its 8 hexes: the centre, by symmetry.
  EXPECT_TRUE(fine.points.back().isApprox(Vec3::Constant(0.5), 1e-12));
  HexMesh mesh{fine.points, fine.hexes, {}};
  const QualitySummary quality = summarize(scaled_jacobians(mesh));
  EXPECT_EQ(quality.inverted, 0u);
}

TEST(HexSubdivision, TheEdgesBetweenTwoPatchesAreCreasesThatFollowTheCurveRule) {
  // Two unit cubes stacked; the upper one's outer faces are patch 1 (its top points), the
  // lower one's patch 0, and the ring at z = 1 between them is their rim.
  CellComplex cells;
  for (int z = 0; z <= 2; ++z)
    for (const auto& [x, y] : {std::pair{0, 0}, std::pair{1, 0}, std::pair{1, 1}, std::pair{0, 1}})
      cells.points.emplace_back(x, y, z);
  cells.point_label = {0, 0, 0, 0, kRimPoint, kRimPoint, kRimPoint, kRimPoint, 1, 1, 1, 1};
  cells.add_cell(hex_faces({0, 1, 2, 3, 4, 5, 6, 7}), 0);
  cells.add_cell(hex_faces({4, 5, 6, 7, 8, 9, 10, 11}), 1);
  const SubdividedMesh fine = subdivide(cells);
  ASSERT_EQ(fine.hexes.size(), 16u);
  ASSERT_EQ(fine.boundary.quads.size(), 40u);
  EXPECT_EQ(std::count(fine.boundary_patch.begin(), fine.boundary_patch.end(), 1), 20);
  // A rim corner has two crease edges: (a + 6 P + b) / 8, out of the plane of neither cube.
  EXPECT_TRUE(fine.points[4].isApprox(Vec3(1.0 / 8.0, 1.0 / 8.0, 1.0), 1e-12)) << fine.points[4].transpose();
  // The crease edges' points are their midpoints, rim points; the other new points are not.
  int rim = 0;
  for (std::size_t v = 12; v < fine.points.size(); ++v)
    if (fine.point_label[v] == kRimPoint) {
      ++rim;
      EXPECT_NEAR(fine.points[v].z(), 1.0, 1e-12);
      EXPECT_NEAR(
          std::min(fine.points[v].x(), 1 - fine.points[v].x()) + std::min(fine.points[v].y(), 1 - fine.points[v].y()),
          0.5, 1e-12);
    }
  EXPECT_EQ(rim, 4);
  // The boundary closes in on its limit surface: the control points' distance from it falls.
  const double first = max_limit_deviation(fine);
  const double second = max_limit_deviation(subdivide(as_complex(fine)));
  EXPECT_GT(first, 0.0);
  EXPECT_LT(second, 0.5 * first);
}

TEST(HexSubdivision, APrismMakesSixHexesAndATetrahedronFour) {
  CellComplex cells;
  cells.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0, 0, 2}};
  cells.point_label.assign(cells.points.size(), 0);
  cells.add_cell({{0, 2, 1}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}, 0);
  cells.add_cell({{3, 5, 4}, {3, 4, 6}, {4, 5, 6}, {5, 3, 6}}, 1);
  const SubdividedMesh fine = subdivide(cells);
  EXPECT_EQ(fine.hexes.size(), 10u);
  EXPECT_EQ(std::count(fine.hex_branch.begin(), fine.hex_branch.end(), 1), 4);
  // The shared triangle is inside: 3 (its other triangle) + 3 x 4 (its sides) quads from the
  // prism, 3 x 3 from the tetrahedron's other faces.
  EXPECT_EQ(fine.boundary.quads.size(), 3u + 12u + 9u);
  HexMesh mesh{fine.points, fine.hexes, {}};
  EXPECT_EQ(summarize(scaled_jacobians(mesh)).inverted, 0u);
}

TEST(HexSubdivision, APyramidIsRefused) {
  CellComplex cells;
  cells.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  cells.point_label.assign(cells.points.size(), 0);
  cells.add_cell({{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}}, 0);
  EXPECT_THROW((void)subdivide(cells), InternalError);
}

/// Every interior face in exactly two hexes, the boundary faces exactly the boundary quads, and
/// those a closed, consistently oriented surface.
void expect_conforming(const HexResult& hex) {
  std::map<std::array<int, 4>, int> uses;
  for (const auto& h : hex.mesh.hexes)
    for (auto face : hex_faces(h)) {
      std::array<int, 4> key{face[0], face[1], face[2], face[3]};
      std::sort(key.begin(), key.end());
      ++uses[key];
    }
  std::size_t boundary = 0;
  for (const auto& [face, count] : uses) {
    ASSERT_LE(count, 2);
    boundary += count == 1;
  }
  EXPECT_EQ(boundary, hex.boundary.quads.size());
  for (const auto& q : hex.boundary.quads) {
    std::array<int, 4> key = q;
    std::sort(key.begin(), key.end());
    EXPECT_EQ(uses[key], 1);
  }
  std::map<std::pair<int, int>, int> directed;
  for (const auto& q : hex.boundary.quads)
    for (int k = 0; k < 4; ++k) ++directed[{q[k], q[(k + 1) % 4]}];
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << "edge used twice the same way";
    ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "open boundary at " << edge.first;
  }
}

void expect_meets_the_issue(const HexResult& hex, std::size_t ends, const char* name) {
  expect_conforming(hex);
  EXPECT_EQ(hex.quality.inverted, 0u);
  EXPECT_GE(hex.quality.median, 0.9);
  EXPECT_LT(hex.distance.relative, 0.005);
  EXPECT_NEAR(hex.volume / hex.input_volume, 1.0, 0.02);
  ASSERT_EQ(hex.ends.size(), ends);
  for (const EndPatch& end : hex.ends) {
    EXPECT_GT(end.quads, 0);
    EXPECT_GT(end.area, 0.0);
  }
  // The rims are creases and the ends were cut by planes: every end stays flat.
  for (std::size_t q = 0; q < hex.boundary.quads.size(); ++q) {
    if (hex.boundary_patch[q] < 1) continue;
    const EndPatch& end = hex.ends.at(hex.boundary_patch[q] - 1);
    for (int v : hex.boundary.quads[q])
      ASSERT_LT(std::abs((hex.mesh.points[v] - end.centre).dot(end.normal)), 1e-9 * hex.diagonal)
          << "end " << end.patch;
  }
  ASSERT_EQ(hex.hex_branch.size(), hex.mesh.hexes.size());
  std::printf(
      "hex %-38s %8zu hexes, %d levels, Hausdorff %.3f %%, volume %+.2f %%, scaled Jacobian %.3f / %.3f / %.3f\n", name,
      hex.mesh.hexes.size(), hex.levels, 100.0 * hex.distance.relative, 100.0 * (hex.volume / hex.input_volume - 1.0),
      hex.quality.min, hex.quality.median, hex.quality.max);
  std::printf("    levels: %s\n", hex.levels_stopped.c_str());
}

struct HexRun {
  RepairResult input;
  DecompositionResult decomposition;
  RefinedSurface surface;
  HexResult hex;
};

HexRun meshed(const PolygonSoup& soup, const HexOptions& options = {}, const ParameterizationOptions& cores = {}) {
  HexRun run;
  run.input = repair_surface(soup);
  run.decomposition = decompose(run.input, extract_centerline(run.input));
  const ParameterizationResult parameterization = parameterize(run.decomposition, cores);
  run.surface = fit_refined_surface(run.decomposition, parameterization,
                                    build_quad_mesh(run.decomposition, parameterization), {});
  run.hex = build_hex_mesh(run.surface, run.decomposition, options);
  return run;
}

/// The random tree of `seed` with exactly `branches` branches, splits into at most
/// `max_furcation` children, no loop and no aneurysm, meshed with the defaults.
HexRun meshed_random_tree(unsigned seed, int branches, int max_furcation) {
  synth::ExampleOptions tree;
  tree.seed = seed;
  tree.branches = branches;
  tree.max_furcation = max_furcation;
  return meshed(testing::soup_of(synth::make_example("random", tree).surface));
}

TEST(Hex, EverySyntheticExampleMeetsTheIssuesFigures) {
  for (const char* name : {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "pentafurcation",
                           "loop", "aneurysm", "stub", "capped"}) {
    SCOPED_TRACE(name);
    const HexRun run = meshed(testing::soup_of(synth::make_example(name).surface));
    expect_meets_the_issue(run.hex, run.input.ends.size(), name);
    // Each vessel end's patch faces out of the volume at its end of the branch.
    for (const EndPatch& end : run.hex.ends) {
      const VesselEnd& vessel_end = run.input.ends.at(end.vessel_end);
      EXPECT_GT(end.normal.dot(vessel_end.normal), 0.9);
    }
    // Every branch has its hexes.
    const int branches = static_cast<int>(run.decomposition.branches.size());
    for (int b = 0; b < branches; ++b)
      EXPECT_GT(std::count(run.hex.hex_branch.begin(), run.hex.hex_branch.end(), b), 0) << "branch " << b;
  }
}

TEST(Hex, CrowdedJunctionsUnfoldWhenTheWallSlides) {
  // Trees of the robustness sweep (19 and 9 branches) with 5-way splits, whose wall hexes at a
  // crotch stayed inverted (3 and 13) while only the inner points moved.
  const HexRun first = meshed(testing::soup_of(synth::make_example("random", synth::sweep_tree(99)).surface));
  expect_meets_the_issue(first.hex, first.input.ends.size(), "random seed 99");
  // Seed 157's wall, measured as it is written (on the limit surface), lies 0.51 % of the
  // diagonal off at its root crotch, where the limit surface rounds the input's crease: a defect
  // the run reports, its hexes all unfolded.
  const HexRun second = meshed(testing::soup_of(synth::make_example("random", synth::sweep_tree(157)).surface));
  expect_conforming(second.hex);
  EXPECT_EQ(second.hex.quality.inverted, 0u);
  EXPECT_GE(second.hex.quality.min, 0.2);
  const bool far = second.hex.distance.relative > HexOptions{}.max_wall_distance;
  EXPECT_EQ(std::any_of(second.hex.defects.begin(), second.hex.defects.end(),
                        [](const std::string& d) { return d.find("from the input") != std::string::npos; }),
            far);
  std::printf("random seed 157: min scaled Jacobian %.3f, the wall %.3f %% off\n", second.hex.quality.min,
              100.0 * second.hex.distance.relative);
}

TEST(Hex, InvertedHexesAtACrowdedJunctionUntangleInTurnsWithRelaxing) {
  // A sweep tree (57 branches, 5-way splits) that kept 18 inverted hexes by its splits when the
  // untangling ran once before the relaxation; a relaxed neighbourhood lets a later turn unfold
  // them.
  const synth::Example example = synth::make_example("random", synth::sweep_tree(181));
  const HexRun run = meshed(testing::soup_of(example.surface));
  expect_meets_the_issue(run.hex, run.input.ends.size(), "random seed 181");
}

TEST(Hex, WallHexesOnACollapsedEdgeUnfoldInASecondAttemptThatKeepsEdgesLong) {
  // A sweep tree (55 branches, 5-way splits) whose wall points gathered on the input's crease at
  // a crotch as they slid, shrinking a wall edge until 4 hexes on it could not unfold.
  const synth::Example example = synth::make_example("random", synth::sweep_tree(159));
  const HexRun run = meshed(testing::soup_of(example.surface));
  expect_meets_the_issue(run.hex, run.input.ends.size(), "random seed 159");
}

TEST(Hex, MoreLevelsComeCloserToTheLimitSurface) {
  const PolygonSoup y = testing::soup_of(synth::make_example("y").surface);
  HexOptions one, two;
  one.levels = 1;
  two.levels = 2;
  const HexRun first = meshed(y, one), second = meshed(y, two);
  EXPECT_EQ(first.hex.levels, 1);
  EXPECT_EQ(second.hex.levels, 2);
  EXPECT_EQ(second.hex.mesh.hexes.size(), 8 * first.hex.mesh.hexes.size());
  EXPECT_LT(second.hex.limit_deviation, 0.5 * first.hex.limit_deviation);
  // The wall's distance to the input is then the fitted surface's own (0.185 % of the diagonal
  // at both levels): a level does not bring it farther.
  EXPECT_LE(second.hex.distance.relative, 1.01 * first.hex.distance.relative);
  HexOptions too_many;
  too_many.levels = 2;
  too_many.max_hexes = 2 * first.hex.mesh.hexes.size();  // level 1 fits, level 2 does not
  EXPECT_THROW((void)build_hex_mesh(first.surface, first.decomposition, too_many), InvalidInputError);
  too_many.levels = 0;  // automatic: it stops at the level that fits, and says why
  const HexResult stopped = build_hex_mesh(first.surface, first.decomposition, too_many);
  EXPECT_EQ(stopped.levels, 1);
  EXPECT_NE(stopped.levels_stopped.find("more than"), std::string::npos) << stopped.levels_stopped;
  too_many.max_hexes = 10;
  EXPECT_THROW((void)build_hex_mesh(first.surface, first.decomposition, too_many), InvalidInputError);
  for (const auto& change : std::vector<void (*)(HexOptions&)>{
           [](HexOptions& o) { o.levels = 6; }, [](HexOptions& o) { o.max_levels = 0; },
           [](HexOptions& o) { o.max_distance = 0.0; }, [](HexOptions& o) { o.max_hexes = 60'000'000; }}) {
    HexOptions bad;
    change(bad);
    EXPECT_THROW((void)build_hex_mesh(first.surface, first.decomposition, bad), InvalidInputError);
  }
}

/// The most hexes sharing one point of the mesh.
std::size_t most_hexes_at_a_point(const HexMesh& mesh) {
  std::vector<std::size_t> uses(mesh.points.size(), 0);
  for (const auto& hex : mesh.hexes)
    for (int v : hex) ++uses[v];
  return *std::max_element(uses.begin(), uses.end());
}

TEST(HexOGrid, BifurcationsGetABlockCoreWithNoCrowdedAxisAndOthersTheFanSayingWhy) {
  // The fan's axis points are shared by 2 V hexes (24 at 12 around); an O-grid's points by 8,
  // the block's corners and the spines' points by 6, the junction's centre and triple points by
  // a few more.
  for (const char* name : {"cylinder", "y", "stub", "loop"}) {
    SCOPED_TRACE(name);
    const HexRun run = meshed(testing::soup_of(synth::make_example(name).surface));
    EXPECT_EQ(run.hex.core, "ogrid");
    EXPECT_EQ(run.hex.fan_reason, "");
    EXPECT_EQ(run.hex.initial_prisms, 0);
    EXPECT_LE(most_hexes_at_a_point(run.hex.mesh), 12u);
    EXPECT_EQ(run.hex.radial_layers, 2);
    EXPECT_EQ(run.hex.quality.inverted, 0u);
  }
  // A junction of 6 branch ends two of which meet along two segments (random tree 6 of 12
  // branches with 5-way splits) keeps the fan.
  const HexRun fan = meshed_random_tree(6, 12, 5);
  EXPECT_EQ(fan.hex.core, "fan");
  EXPECT_NE(fan.hex.fan_reason.find("neither a chain of bifurcations, a crossing nor a ladder"), std::string::npos)
      << fan.hex.fan_reason;
  EXPECT_GE(most_hexes_at_a_point(fan.hex.mesh), 24u);
}

/// An O-grid core at every junction: no fan, no inverted hex, at most `most` hexes at a point
/// and the worst at least 0.3.
void expect_block_core(const HexRun& run, std::size_t most, const char* name) {
  EXPECT_EQ(run.hex.core, "ogrid");
  EXPECT_EQ(run.hex.fan_reason, "");
  EXPECT_EQ(run.hex.quality.inverted, 0u);
  EXPECT_LE(most_hexes_at_a_point(run.hex.mesh), most);
  EXPECT_GE(run.hex.quality.min, 0.3);
  std::printf("%s: min scaled Jacobian %.3f, at most %zu hexes at a point\n", name, run.hex.quality.min,
              most_hexes_at_a_point(run.hex.mesh));
}

TEST(HexOGrid, AQuadfurcationGetsALongSpineCrossedTwice) {
  // 5 branch ends, two of which do not meet: a prism, those two on top and below, the long spine
  // between the other three crossed by one spine at each end.
  const HexRun run = meshed(testing::soup_of(synth::make_example("quadfurcation").surface));
  expect_block_core(run, 16, "quadfurcation");
}

TEST(HexOGrid, APentafurcationGetsALadder) {
  // 6 branch ends: the parent and one child meet every other branch, the other four children make
  // a path from one that meets three to the other. One long spine runs between the first two
  // through 3 inner nodes, each crossed by a spine between two neighbours of the path.
  const HexRun run = meshed(testing::soup_of(synth::make_example("pentafurcation").surface));
  expect_block_core(run, 16, "pentafurcation");
}

TEST(Hex, ALevelThatBringsTheWallNoCloserIsUndone) {
  // Asked for a wall closer than the fitted surface itself lies to the input, the third level
  // comes less than 5 % closer than the second: the second is kept, with an eighth of the hexes.
  HexOptions options;
  options.max_distance = 1e-5;
  const HexRun run = meshed(testing::soup_of(synth::make_example("cylinder").surface), options);
  EXPECT_EQ(run.hex.levels, 2);
  ASSERT_EQ(run.hex.level_distance.size(), 3u);
  EXPECT_GT(run.hex.level_distance[2], 0.95 * run.hex.level_distance[1]);
  EXPECT_NE(run.hex.levels_stopped.find("level before kept"), std::string::npos) << run.hex.levels_stopped;
  ASSERT_EQ(run.hex.initial_prisms, 0);
  EXPECT_EQ(run.hex.mesh.hexes.size(), 64 * static_cast<std::size_t>(run.hex.initial_hexes));
  EXPECT_LE(run.hex.distance.relative, HexOptions{}.max_wall_distance);
  std::printf("cylinder, aim 1e-5: %d levels kept of %zu made, %zu hexes, the wall %.4f %% off\n", run.hex.levels,
              run.hex.level_distance.size(), run.hex.mesh.hexes.size(), 100.0 * run.hex.distance.relative);
}

TEST(HexOGrid, ATrifurcationGetsTwoCrossingSpines) {
  // Each of the 4 branch ends meets the other three: the junction's centre is where the two
  // spines cross, shared by the 4 blocks' 4 hexes each.
  const HexRun run = meshed(testing::soup_of(synth::make_example("trifurcation").surface));
  expect_block_core(run, 16, "trifurcation");
}

TEST(HexOGrid, UntanglingKeepsEveryPointNearWhereItWas) {
  // This tree's O-grid folds at its root junction (the pipeline then takes the fan). Untangling
  // there once walked an inner point a thousand steps away, 27 units out of a tree 5 across:
  // every point must stay within the input's bounding box.
  const HexRun run = meshed_random_tree(2, 8, 5);
  ASSERT_EQ(run.hex.core, "ogrid");
  const BoundingBox box = bounding_box(run.input.mesh.points);
  const double margin = 0.01 * box.diagonal();
  int outside = 0;
  for (const Vec3& p : run.hex.mesh.points)
    outside += (p.array() < box.min.array() - margin).any() || (p.array() > box.max.array() + margin).any();
  EXPECT_EQ(outside, 0) << "points outside the input's bounding box";
  std::printf("untangled O-grid of random tree 2: %d inverted hexes left (the pipeline takes the fan)\n",
              static_cast<int>(run.hex.quality.inverted));
}

TEST(HexOGrid, AChainOfBifurcationsGetsParallelSpines) {
  // gmsh_aorta2's aortic junction joins 4 branch ends as two bifurcations side by side: the
  // two iliacs' contours meet the aorta's and the middle branch's along 2 segments, those two
  // each other along a band on either side.
  TUBEMESH_REQUIRE_REAL_DATA();
  const HexRun run = meshed(read_polygon_soup(testing::real_data_dir() / "gmsh_aorta2.stl"));
  EXPECT_EQ(run.hex.initial_prisms, 0);
  expect_block_core(run, 12, "gmsh_aorta2's chain");
}

TEST(HexOGrid, TheRadialLayersRefineTheRingAcrossOnly) {
  const HexRun plain = meshed(testing::soup_of(synth::make_example("cylinder").surface));
  HexOptions three;
  three.radial = 3;
  three.levels = plain.hex.levels;
  const HexResult more = build_hex_mesh(plain.surface, plain.decomposition, three);
  EXPECT_EQ(more.radial_layers, 3);
  // One more hex under each of the wall's initial quads, 8^L hexes each after L levels, while
  // the wall's quads are 4^L each: 2^L more hexes per wall quad, and the wall itself unchanged.
  const auto wall_quads = [](const HexResult& hex) {
    return static_cast<std::size_t>(std::count(hex.boundary_patch.begin(), hex.boundary_patch.end(), 0));
  };
  EXPECT_EQ(wall_quads(more), wall_quads(plain.hex));
  EXPECT_EQ(more.mesh.hexes.size() - plain.hex.mesh.hexes.size(),
            wall_quads(plain.hex) * (std::size_t{1} << plain.hex.levels));
  HexOptions bad;
  bad.radial = 65;
  EXPECT_THROW((void)build_hex_mesh(plain.surface, plain.decomposition, bad), InvalidInputError);
}

TEST(HexMendFaces, TheQuadfurcationsFacesThatASolverRefusesAreMended) {
  // With the fan, its last level has warped faces of thin hexes around the 5-way junction's axis
  // point, which OpenFOAM's checkMesh fails ("face tets").
  ParameterizationOptions fan;
  fan.block_core = false;
  const HexRun run = meshed(testing::soup_of(synth::make_example("quadfurcation").surface), {}, fan);
  const MendedFaces& mended = run.hex.mended;
  ASSERT_GT(mended.failing_before, 0) << "the case must start with failing faces";
  EXPECT_EQ(mended.failing_after, 0);
  EXPECT_GT(mended.moved_points, 0);
  EXPECT_EQ(run.hex.faces.negative_face_tets, 0u);
  EXPECT_TRUE(run.hex.defects.empty()) << run.hex.defects.front();
  EXPECT_EQ(run.hex.quality.inverted, 0u);
  std::printf("mend quadfurcation: %d hexes on failing faces -> %d, %d points moved, worst scaled Jacobian %.3f\n",
              mended.failing_before, mended.failing_after, mended.moved_points, run.hex.quality.min);
}

/// The wall layers' measured figures against what was asked, and the mesh still a closed,
/// conforming, uninverted volume with the layers' hexes added.
void expect_layers_as_asked(const HexRun& plain, const HexRun& layered, const WallLayerOptions& asked,
                            double share_within_tenth, const char* name) {
  expect_meets_the_issue(layered.hex, layered.input.ends.size(), name);
  const auto wall_quads =
      static_cast<std::size_t>(std::count(layered.hex.boundary_patch.begin(), layered.hex.boundary_patch.end(), 0));
  EXPECT_EQ(layered.hex.mesh.hexes.size(), plain.hex.mesh.hexes.size() + asked.layers * wall_quads);
  EXPECT_EQ(layered.hex.layers.split_hexes, static_cast<int>(wall_quads));
  EXPECT_NEAR(layered.hex.volume, plain.hex.volume, 1e-9 * plain.hex.volume);
  ASSERT_FALSE(layered.hex.layers.branches.empty());
  for (const BranchLayers& b : layered.hex.layers.branches) {
    SCOPED_TRACE("branch " + std::to_string(b.branch));
    EXPECT_GE(b.within_tenth, share_within_tenth * b.wall_quads);
    EXPECT_NEAR(b.ratio_median, 1.0, 0.02);
    EXPECT_NEAR(b.growth_median, asked.growth, 0.02 * asked.growth);
    std::printf(
        "layers %-12s branch %2d: first layer %.4g / %.4g / %.4g, x requested %.3f / %.3f / %.3f, growth %.3f "
        "/ %.3f / %.3f\n",
        name, b.branch, b.first_min, b.first_median, b.first_max, b.ratio_min, b.ratio_median, b.ratio_max,
        b.growth_min, b.growth_median, b.growth_max);
  }
  const WallLayersResult& layers = layered.hex.layers;
  std::printf(
      "layers %-12s %zu hexes, scaled Jacobian %.3f / %.3f, non-orthogonality max %.1f, first layer within 10 %% "
      "of the request on %d of %d wall quads, %d points deepened, %d squeezed, %zu faces failing face tets\n",
      name, layered.hex.mesh.hexes.size(), layered.hex.quality.min, layered.hex.quality.median,
      layered.hex.faces.max_non_orthogonality, layers.within_tenth, layers.wall_quads, layers.deepened_points,
      layers.squeezed_points, layered.hex.faces.negative_face_tets);
}

TEST(HexLayers, TheCylindersLayersHaveTheThicknessAndGrowthAsked) {
  const PolygonSoup soup = testing::soup_of(synth::make_example("cylinder").surface);
  const HexRun plain = meshed(soup);
  HexOptions options;
  options.layers.layers = 5;
  options.layers.growth = 1.2;
  options.layers.first_layer_radius = 0.01;
  expect_layers_as_asked(plain, meshed(soup, options), options.layers, 1.0, "cylinder");
  // By default the layers and the rest of the wall's hexes grow by the same ratio.
  HexOptions graded;
  graded.layers.layers = 3;
  graded.layers.growth = 1.3;
  expect_layers_as_asked(plain, meshed(soup, graded), graded.layers, 1.0, "cylinder-graded");
  HexOptions absolute;
  absolute.layers.layers = 2;
  absolute.layers.first_layer = 0.02;  // the tube's radius is about 1
  const HexRun run = meshed(soup, absolute);
  for (const BranchLayers& b : run.hex.layers.branches) EXPECT_NEAR(b.first_median, 0.02, 0.002);
}

TEST(HexLayers, AYAndATrifurcationSplitTheirSheetThroughTheJunctions) {
  for (const char* name : {"y", "trifurcation", "stub"}) {
    SCOPED_TRACE(name);
    const PolygonSoup soup = testing::soup_of(synth::make_example(name).surface);
    HexOptions options;
    options.layers.layers = 4;
    options.layers.first_layer_radius = 0.02;
    expect_layers_as_asked(meshed(soup), meshed(soup, options), options.layers, 0.9, name);
  }
}

TEST(HexLayers, TheLocalRadiusSkipsCenterlineNodesWithoutOne) {
  HexRun run = meshed(testing::soup_of(synth::make_example("cylinder").surface));
  HexOptions options;
  options.layers.layers = 2;
  options.layers.first_layer_radius = 0.01;
  // The end nodes without a radius (as openfoam_torus's): the others serve.
  auto& nodes = run.decomposition.centerline.graph.nodes;
  for (CenterlineNode& node : nodes)
    if (node.type == NodeType::vessel_end) node.radius = 0.0;
  const HexResult layered = build_hex_mesh(run.surface, run.decomposition, options);
  for (const BranchLayers& b : layered.layers.branches) EXPECT_NEAR(b.ratio_median, 1.0, 0.02);
  // None with a radius: the fraction of it cannot be honoured, and the run says so.
  for (CenterlineNode& node : nodes) node.radius = 0.0;
  EXPECT_THROW((void)build_hex_mesh(run.surface, run.decomposition, options), NotMeshableError);
}

TEST(HexLayers, OptionsOutOfRangeAreRefused) {
  const HexRun run = meshed(testing::soup_of(synth::make_example("cylinder").surface));
  for (const auto& change : std::vector<void (*)(WallLayerOptions&)>{
           [](WallLayerOptions& o) { o.layers = -1; }, [](WallLayerOptions& o) { o.growth = 0.5; },
           [](WallLayerOptions& o) { o.first_layer = -1.0; }, [](WallLayerOptions& o) { o.first_layer_radius = 1.5; },
           [](WallLayerOptions& o) {
             o.first_layer = 0.1;
             o.first_layer_radius = 0.1;
           }}) {
    HexOptions bad;
    bad.layers.layers = 2;
    change(bad.layers);
    EXPECT_THROW((void)build_hex_mesh(run.surface, run.decomposition, bad), InvalidInputError);
  }
}

TEST(HexLayers, TheCarotidsFirstLayerIsWithinATenthOfTheRequestAlmostEverywhere) {
  TUBEMESH_REQUIRE_REAL_DATA();
  const PolygonSoup soup = read_polygon_soup(testing::real_data_dir() / "gmsh_carotid.stl");
  HexOptions options;
  options.layers.layers = 5;
  options.layers.growth = 1.2;
  options.layers.first_layer_radius = 0.01;
  expect_layers_as_asked(meshed(soup), meshed(soup, options), options.layers, 0.99, "gmsh_carotid");
}

TEST(Hex, RealModelsMeetTheIssuesFigures) {
  TUBEMESH_REQUIRE_REAL_DATA();
  for (const std::string& file : testing::real_mesh_files()) {
    SCOPED_TRACE(file);
    const HexRun run = meshed(read_polygon_soup(testing::real_data_dir() / file));
    expect_meets_the_issue(run.hex, run.input.ends.size(), file.c_str());
  }
}

/// A unit cube whose top face (z = 1) is vessel end 1 and the rest wall; with `obstacle`, a
/// second cube of wall 3 above it.
SubdividedMesh cube_with_an_end(bool obstacle) {
  SubdividedMesh mesh;
  const std::vector<std::array<int, 4>> faces = {{4, 5, 6, 7}, {0, 3, 2, 1}, {0, 1, 5, 4},
                                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (int cube = 0; cube < (obstacle ? 2 : 1); ++cube) {
    const int first = 8 * cube;
    for (int k = 0; k < 8; ++k) {
      const int x = (k == 1 || k == 2 || k == 5 || k == 6) ? 1 : 0, y = (k % 4 >= 2) ? 1 : 0, z = k >= 4 ? 1 : 0;
      mesh.points.emplace_back(x, y, z + 4.0 * cube);
      mesh.point_label.push_back(cube == 0 && k >= 4 ? kRimPoint : 0);
    }
    mesh.hexes.push_back({first, first + 1, first + 2, first + 3, first + 4, first + 5, first + 6, first + 7});
    mesh.hex_branch.push_back(cube + 1);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      mesh.boundary.quads.push_back(
          {first + faces[f][0], first + faces[f][1], first + faces[f][2], first + faces[f][3]});
      mesh.boundary_patch.push_back(cube == 0 && f == 0 ? 1 : 0);
    }
  }
  return mesh;
}

HexResult as_result(const SubdividedMesh& mesh) {
  HexResult hex;
  hex.mesh.points = mesh.points;
  hex.mesh.hexes = mesh.hexes;
  hex.boundary.quads = mesh.boundary.quads;
  return hex;
}

TEST(HexExtensions, AnEndIsSweptStraightAlongItsNormalInGrowingSteps) {
  SubdividedMesh mesh = cube_with_an_end(false);
  FlowExtensionOptions options;
  options.length = 5.0;
  const FlowExtensionsResult extension = add_flow_extensions(mesh, 1, options);
  ASSERT_EQ(extension.ends.size(), 1u);
  const EndExtension& end = extension.ends[0];
  const double diameter = 2.0 / std::sqrt(std::numbers::pi);  // of the unit square's area
  EXPECT_NEAR(end.length, 5.0 * diameter, 1e-12);
  EXPECT_TRUE(end.shortened.empty());
  // Steps 1, 1.1, 1.21, ... (the wall's edges leaving the rim are 1), scaled to the length: 5.
  EXPECT_EQ(end.layers, 5);
  EXPECT_EQ(extension.hexes, 5);
  ASSERT_EQ(mesh.hexes.size(), 6u);
  const HexResult hex = as_result(mesh);
  expect_conforming(hex);
  for (double sj : scaled_jacobians(hex.mesh)) EXPECT_GT(sj, 0.99);
  for (int branch : mesh.hex_branch) EXPECT_EQ(branch, 1);
  // Straight: every new point is a corner of the end moved along z; the new end at z = 1 + L.
  for (std::size_t v = 8; v < mesh.points.size(); ++v) {
    const Vec3& p = mesh.points[v];
    EXPECT_TRUE((p.x() == 0.0 || p.x() == 1.0) && (p.y() == 0.0 || p.y() == 1.0)) << v;
    EXPECT_GT(p.z(), 1.0);
  }
  int end_quads = 0;
  for (std::size_t q = extension.first_quad; q < mesh.boundary.quads.size(); ++q) {
    if (mesh.boundary_patch[q] != 1) continue;
    ++end_quads;
    for (int v : mesh.boundary.quads[q]) {
      EXPECT_NEAR(mesh.points[v].z(), 1.0 + end.length, 1e-12);
      EXPECT_EQ(mesh.point_label[v], kRimPoint);
    }
  }
  EXPECT_EQ(end_quads, 1);
  EXPECT_EQ(extension.first_quad, 5u);  // the cube's wall faces stay first
  for (int v = 4; v < 8; ++v) EXPECT_EQ(mesh.point_label[v], 0) << "the old rim is wall";
}

TEST(HexExtensions, AnExtensionThatWouldRunIntoTheVesselIsShortenedAndSaysWhere) {
  SubdividedMesh mesh = cube_with_an_end(true);
  FlowExtensionOptions options;
  options.per_end = {{1, 5.0}};
  const FlowExtensionsResult extension = add_flow_extensions(mesh, 1, options);
  const EndExtension& end = extension.ends.at(0);
  // The other cube's face is 3 ahead; half the end's radius (sqrt(1/2)) is kept from it.
  EXPECT_NEAR(end.length, 3.0 - 0.5 * std::sqrt(0.5), 1e-12);
  EXPECT_NE(end.shortened.find("(0, 0, 4)"), std::string::npos) << end.shortened;
  EXPECT_NE(end.shortened.find("shortened"), std::string::npos) << end.shortened;
  expect_conforming(as_result(mesh));
  // Asked for more than fits in half a step: not built, and said.
  SubdividedMesh tight = cube_with_an_end(true);
  tight.points.resize(8);  // (the obstacle's points kept, moved to just above the end)
  for (int v = 0; v < 8; ++v) tight.points.emplace_back(mesh.points[v] + Vec3(0.0, 0.0, 1.5));
  const FlowExtensionsResult none = add_flow_extensions(tight, 1, options);
  EXPECT_EQ(none.ends.at(0).length, 0.0);
  EXPECT_EQ(none.hexes, 0);
  EXPECT_NE(none.ends.at(0).shortened.find("not built"), std::string::npos) << none.ends.at(0).shortened;
}

TEST(HexExtensions, OptionsOutOfRangeAreRefused) {
  for (const auto& change : std::vector<void (*)(FlowExtensionOptions&)>{
           [](FlowExtensionOptions& o) { o.length = -1.0; }, [](FlowExtensionOptions& o) { o.length = 101.0; },
           [](FlowExtensionOptions& o) {
             o.per_end = {{0, 1.0}};
           },
           [](FlowExtensionOptions& o) {
             o.per_end = {{3, 1.0}};
           },
           [](FlowExtensionOptions& o) {
             o.per_end = {{1, 1.0}, {1, 2.0}};
           },
           [](FlowExtensionOptions& o) {
             o.per_end = {{1, std::nan("")}};
           }}) {
    FlowExtensionOptions options;
    change(options);
    EXPECT_THROW(options.validate(2), InvalidInputError);
  }
}

TEST(HexExtensions, TheCylindersExtensionsCarryItsCrossSectionAndLayers) {
  const PolygonSoup soup = testing::soup_of(synth::make_example("cylinder").surface);
  HexOptions options;
  options.layers.layers = 3;
  options.layers.first_layer_radius = 0.02;
  const HexRun plain = meshed(soup, options);
  options.extensions.per_end = {{1, 2.0}, {2, 4.0}};
  const HexRun run = meshed(soup, options);
  const HexResult& hex = run.hex;
  expect_conforming(hex);
  EXPECT_EQ(hex.quality.inverted, 0u);
  EXPECT_EQ(hex.quality.min, plain.hex.quality.min);  // the swept cells are as good as the end's
  EXPECT_EQ(hex.distance.relative, plain.hex.distance.relative);
  EXPECT_EQ(hex.volume, plain.hex.volume);
  EXPECT_TRUE(hex.defects.empty());
  ASSERT_EQ(hex.extensions.ends.size(), 2u);
  std::size_t added = 0;
  for (const EndExtension& e : hex.extensions.ends) {
    const EndPatch& before = plain.hex.ends.at(e.patch - 1);
    const EndPatch& after = hex.ends.at(e.patch - 1);
    const double diameter = 2.0 * std::sqrt(before.area / std::numbers::pi);
    EXPECT_NEAR(e.length, (e.patch == 1 ? 2.0 : 4.0) * diameter, 1e-9);
    EXPECT_TRUE(e.shortened.empty()) << e.shortened;
    EXPECT_EQ(after.quads, before.quads);
    EXPECT_NEAR(after.area, before.area, 1e-9 * before.area);
    EXPECT_LT((after.normal - before.normal).norm(), 1e-9);
    EXPECT_LT((after.centre - (before.centre + e.length * before.normal)).norm(), 1e-6 * e.length);
    added += static_cast<std::size_t>(e.layers * before.quads);
  }
  EXPECT_EQ(hex.mesh.hexes.size(), plain.hex.mesh.hexes.size() + added);
  EXPECT_EQ(hex.extensions.hexes, static_cast<int>(added));
  // Straight and congruent: every new point lies on a line along its end's normal through a
  // point of the end (its own column), within 1e-6 of the extension's length.
  const std::size_t old_points = plain.hex.mesh.points.size();
  for (std::size_t v = old_points; v < hex.mesh.points.size(); ++v) {
    const Vec3& p = hex.mesh.points[v];
    const EndPatch& end = hex.ends[p.z() < 5.0 ? 0 : 1];
    const EndExtension& e = hex.extensions.ends[p.z() < 5.0 ? 0 : 1];
    const EndPatch& before = plain.hex.ends.at(end.patch - 1);
    const double along = (p - before.centre).dot(before.normal);
    ASSERT_GT(along, 0.0);
    ASSERT_LE(along, e.length * (1.0 + 1e-12));
    const Vec3 foot = p - along * before.normal;
    double nearest = 1e300;
    for (std::size_t q = 0; q < plain.hex.boundary.quads.size(); ++q)
      if (plain.hex.boundary_patch[q] == end.patch)
        for (int w : plain.hex.boundary.quads[q]) nearest = std::min(nearest, (plain.hex.mesh.points[w] - foot).norm());
    ASSERT_LT(nearest, 1e-6 * e.length) << v;
  }
  std::printf("hex cylinder-extended %zu hexes (%zu without), layers along %d and %d, scaled Jacobian %.3f\n",
              hex.mesh.hexes.size(), plain.hex.mesh.hexes.size(), hex.extensions.ends[0].layers,
              hex.extensions.ends[1].layers, hex.quality.min);
}

/// The issue's figures for a vessel wall on `lumen`: conforming, no inverted hex, scaled
/// Jacobian >= 0.3, the thickness within 2 %, every lumen wall point one of its points, the
/// lumen's branches, and a flat ring at every end.
void expect_wall_as_asked(const HexResult& lumen, const VesselWallResult& wall, int layers, const char* name) {
  HexResult as_hex;
  as_hex.mesh = wall.mesh;
  as_hex.boundary = wall.boundary;
  expect_conforming(as_hex);
  EXPECT_EQ(wall.quality.inverted, 0u);
  EXPECT_GE(wall.quality.min, 0.3);
  EXPECT_NEAR(wall.ratio_min, 1.0, 0.02);
  EXPECT_NEAR(wall.ratio_max, 1.0, 0.02);
  EXPECT_EQ(wall.thinned_points, 0);
  EXPECT_TRUE(wall.defects.empty());
  std::size_t lumen_wall_quads = 0;
  std::vector<char> on_wall(lumen.mesh.points.size(), 0);
  for (std::size_t q = 0; q < lumen.boundary.quads.size(); ++q)
    if (lumen.boundary_patch[q] == 0) {
      ++lumen_wall_quads;
      for (int v : lumen.boundary.quads[q]) on_wall[v] = 1;
    }
  EXPECT_EQ(wall.mesh.hexes.size(), lumen_wall_quads * static_cast<std::size_t>(layers));
  // Shared: each lumen wall point is a wall point at exactly its position.
  std::vector<char> shared(lumen.mesh.points.size(), 0);
  for (std::size_t v = 0; v < wall.mesh.points.size(); ++v)
    if (const int l = wall.lumen_point[v]; l >= 0) {
      ASSERT_EQ(wall.mesh.points[v], lumen.mesh.points[l]);
      shared[l] = 1;
    }
  EXPECT_EQ(std::count(shared.begin(), shared.end(), 1), std::count(on_wall.begin(), on_wall.end(), 1));
  EXPECT_EQ(wall.shared_points, std::count(on_wall.begin(), on_wall.end(), 1));
  std::vector<int> lumen_branches = lumen.hex_branch, wall_branches = wall.hex_branch;
  for (auto* branches : {&lumen_branches, &wall_branches}) {
    std::sort(branches->begin(), branches->end());
    branches->erase(std::unique(branches->begin(), branches->end()), branches->end());
  }
  EXPECT_EQ(wall_branches, lumen_branches);
  std::map<int, int> ring_quads;
  for (std::size_t q = 0; q < wall.boundary.quads.size(); ++q) {
    const int patch = wall.boundary_patch[q];
    if (patch <= kWallOuter) continue;
    ++ring_quads[patch];
    const EndPatch& end = lumen.ends.at(patch - 2);
    for (int v : wall.boundary.quads[q])
      ASSERT_LT(std::abs((wall.mesh.points[v] - end.centre).dot(end.normal)), 1e-9 * lumen.diagonal) << patch;
  }
  EXPECT_EQ(ring_quads.size(), lumen.ends.size());
  std::printf(
      "wall %-22s %7zu hexes, %d layers, thickness %.4f .. %.4f asked, measured %.4f .. %.4f of it (inner "
      "points %.4f .. %.4f), scaled Jacobian %.3f / %.3f\n",
      name, wall.mesh.hexes.size(), layers, wall.requested_min, wall.requested_max, wall.ratio_min, wall.ratio_max,
      wall.inner_ratio_min, wall.inner_ratio_max, wall.quality.min, wall.quality.median);
}

TEST(HexVesselWall, TheWallIsSweptFromTheLumensWallToTheThicknessAsked) {
  const HexRun cylinder = meshed(testing::soup_of(synth::make_example("cylinder").surface));
  VesselWallOptions options;
  options.thickness = 0.2;
  options.layers = 4;
  const VesselWallResult wall = build_vessel_wall(cylinder.hex, cylinder.decomposition.centerline.graph, options);
  expect_wall_as_asked(cylinder.hex, wall, 4, "cylinder 0.2");
  EXPECT_DOUBLE_EQ(wall.requested_min, 0.2);
  EXPECT_DOUBLE_EQ(wall.requested_max, 0.2);
  // Junctions and a blind end, by the local radius.
  for (const char* name : {"y", "stub"}) {
    SCOPED_TRACE(name);
    const HexRun run = meshed(testing::soup_of(synth::make_example(name).surface));
    // A tenth of the radius: at 0.15 the y's crotch, as tight as its quads resolve it, brings a
    // wall hex under 0.3 and the wall thins there (ATooThickWall... below).
    VesselWallOptions relative;
    relative.thickness_radius = 0.1;
    const VesselWallResult by_radius = build_vessel_wall(run.hex, run.decomposition.centerline.graph, relative);
    expect_wall_as_asked(run.hex, by_radius, relative.layers, name);
    // The y's children are narrower than its parent (radius 1): so is their wall.
    EXPECT_LT(by_radius.requested_min, 0.1 * 0.9);
    EXPECT_GT(by_radius.requested_max, 0.1 * 0.9);
  }
}

TEST(HexVesselWall, AWallOnTheExtensionsToo) {
  HexOptions options;
  options.extensions.length = 2.0;
  const HexRun run = meshed(testing::soup_of(synth::make_example("y").surface), options);
  VesselWallOptions wall_options;
  wall_options.thickness = 0.05;
  wall_options.layers = 2;
  expect_wall_as_asked(run.hex, build_vessel_wall(run.hex, run.decomposition.centerline.graph, wall_options), 2,
                       "y extended");
}

TEST(HexVesselWall, ATooThickWallThinsWhereItWouldFoldAndSaysWhere) {
  const HexRun run = meshed(testing::soup_of(synth::make_example("y").surface));
  VesselWallOptions options;
  options.thickness_radius = 0.5;  // beyond the crotch's curvature
  const VesselWallResult wall = build_vessel_wall(run.hex, run.decomposition.centerline.graph, options);
  EXPECT_EQ(wall.quality.inverted, 0u);
  EXPECT_GE(wall.quality.min, 0.3);
  EXPECT_GT(wall.thinned_points, 0);
  EXPECT_LT(wall.ratio_min, 0.98);
  // Thinned, not off where it could be as asked; in the gap between the children at the
  // crotch the two children's walls meet and overlap, and are counted.
  for (const std::string& defect : wall.defects) EXPECT_NE(defect.find("overlap"), std::string::npos) << defect;
  ASSERT_EQ(wall.warnings.size(), 1u);
  EXPECT_NE(wall.warnings[0].find("thinned"), std::string::npos) << wall.warnings[0];
  std::printf(
      "wall y at 0.5r: %d of %d points thinned, to %.3f of the request at the thinnest, scaled Jacobian %.3f, "
      "%d outer points overlapping\n",
      wall.thinned_points, wall.shared_points, wall.ratio_min, wall.quality.min, wall.overlapping_points);
}

TEST(HexVesselWall, AWallThatRunsIntoAnotherVesselIsADefect) {
  // Two copies of the cylinder (radius about 1), their axes 2.1 apart: a wall of 0.2 overlaps.
  const HexRun run = meshed(testing::soup_of(synth::make_example("cylinder").surface));
  HexResult twins = run.hex;
  const int offset = static_cast<int>(twins.mesh.points.size());
  for (const Vec3& p : run.hex.mesh.points) twins.mesh.points.push_back(p + Vec3(2.1, 0.0, 0.0));
  for (auto hex : run.hex.mesh.hexes) {
    for (int& v : hex) v += offset;
    twins.mesh.hexes.push_back(hex);
  }
  twins.hex_branch.insert(twins.hex_branch.end(), run.hex.hex_branch.begin(), run.hex.hex_branch.end());
  for (std::size_t q = 0; q < run.hex.boundary.quads.size(); ++q) {
    auto quad = run.hex.boundary.quads[q];
    for (int& v : quad) v += offset;
    twins.boundary.quads.push_back(quad);
    twins.boundary_patch.push_back(run.hex.boundary_patch[q]);
  }
  twins.boundary.points = twins.mesh.points;
  VesselWallOptions options;
  options.thickness = 0.2;
  const VesselWallResult wall = build_vessel_wall(twins, run.decomposition.centerline.graph, options);
  EXPECT_GT(wall.overlapping_points, 0);
  ASSERT_FALSE(wall.defects.empty());
  EXPECT_NE(wall.defects[0].find("overlap"), std::string::npos) << wall.defects[0];
  // Where it overlaps, x is between the two: 1 < x < 1.1.
  EXPECT_GT(wall.first_overlap_at.x(), 0.9);
  EXPECT_LT(wall.first_overlap_at.x(), 1.2);
}

TEST(HexVesselWall, OptionsOutOfRangeAreRefused) {
  for (const auto& change : std::vector<void (*)(VesselWallOptions&)>{
           [](VesselWallOptions& o) { o.thickness = -1.0; }, [](VesselWallOptions& o) { o.thickness_radius = 1.0; },
           [](VesselWallOptions& o) { o.thickness = std::nan(""); },
           [](VesselWallOptions& o) {
             o.thickness = 0.1;
             o.thickness_radius = 0.1;
           },
           [](VesselWallOptions& o) { o.layers = 0; }, [](VesselWallOptions& o) { o.layers = 65; }}) {
    VesselWallOptions options;
    change(options);
    EXPECT_THROW(options.validate(), InvalidInputError);
  }
}

}  // namespace
}  // namespace tubemesh
