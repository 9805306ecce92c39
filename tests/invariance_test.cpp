// SPDX-License-Identifier: GPL-3.0-or-later
// The mesh must not depend on where the model sits or on its units: a scan in scanner
// coordinates, far from the origin, or in metres instead of millimetres, is meshed as the same
// model at the origin; and its size follows the vessel, not how the surface was triangulated.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>

#include "test_support.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/pipeline/pipeline.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

/// The hex mesh's points in the input's frame, mapped by `back` into the first model's.
template <typename Back>
std::vector<Vec3> input_frame_points(const PipelineResult& result, Back back) {
  std::vector<Vec3> points;
  for (const Vec3& p : result.hex->mesh.points) points.push_back(back(result.frame.to_input(p)));
  return points;
}

struct Comparison {
  double largest_move = 0.0;  ///< relative to the diagonal
  double jacobian_difference = 0.0;
};

Comparison compare(const PipelineResult& a, const std::vector<Vec3>& a_points, const PipelineResult& b,
                   const std::vector<Vec3>& b_points, double diagonal) {
  Comparison c;
  for (std::size_t i = 0; i < a_points.size(); ++i)
    c.largest_move = std::max(c.largest_move, (a_points[i] - b_points[i]).norm() / diagonal);
  c.jacobian_difference = std::abs(a.hex->quality.min - b.hex->quality.min);
  return c;
}

/// The turn by `degrees` about the axis (1, 2, 3).
Eigen::Matrix3d turn(double degrees) {
  return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, Vec3(1.0, 2.0, 3.0).normalized()).toRotationMatrix();
}

TEST(Invariance, AModelFarFromTheOriginTurnedOrInOtherUnitsIsMeshedAsTheSameModel) {
  const std::filesystem::path dir = testing::fresh_temp_dir("invariance");
  const TriangleMesh near = synth::make_example("y").surface;
  const double diagonal = bounding_box(near.points).diagonal();
  // 1e4 diagonals away (a 5 cm vessel 500 m off), turned by 37 degrees, and in units a thousand
  // times smaller.
  const Vec3 shift = 1e4 * diagonal * Vec3(1.0, 0.6, 0.3);
  const Eigen::Matrix3d rotation = turn(37.0);
  const double scale = 1000.0;
  TriangleMesh far = near, turned = near, scaled = near;
  for (Vec3& p : far.points) p += shift;
  for (Vec3& p : turned.points) p = rotation * p;
  for (Vec3& p : scaled.points) p *= scale;
  write_vtp(dir / "near.vtp", near);  // doubles: the files keep every digit
  write_vtp(dir / "far.vtp", far);
  write_vtp(dir / "turned.vtp", turned);
  write_vtp(dir / "scaled.vtp", scaled);

  Progress quiet(true);
  const PipelineResult a = run_pipeline(dir / "near.vtp", dir / "near", {}, quiet);
  const std::vector<Vec3> a_points = input_frame_points(a, [](const Vec3& p) { return p; });
  const auto same_model = [&](const char* name, const auto& back) {
    const PipelineResult b = run_pipeline(dir / (std::string(name) + ".vtp"), dir / name, {}, quiet);
    ASSERT_TRUE(a.hex && b.hex);
    ASSERT_EQ(b.hex->mesh.hexes.size(), a.hex->mesh.hexes.size()) << name;
    ASSERT_EQ(b.hex->mesh.points.size(), a.hex->mesh.points.size()) << name;
    const Comparison c = compare(a, a_points, b, input_frame_points(b, back), diagonal);
    std::printf("%zu hexes; %s: points within %.2g of the diagonal, worst scaled Jacobian %.2g apart\n",
                a.hex->mesh.hexes.size(), name, c.largest_move, c.jacobian_difference);
    EXPECT_LT(c.largest_move, 1e-9) << name;
    EXPECT_LT(c.jacobian_difference, 1e-6) << name;
  };
  same_model("far", [&](const Vec3& p) { return Vec3(p - shift); });
  same_model("turned", [&](const Vec3& p) { return Vec3(rotation.transpose() * p); });
  same_model("scaled", [&](const Vec3& p) { return Vec3(p / scale); });
}

/// The polygons of `mesh`'s triangles.
std::vector<std::vector<int>> polygons_of(const TriangleMesh& mesh) {
  std::vector<std::vector<int>> polygons;
  for (const auto& t : mesh.triangles) polygons.push_back({t[0], t[1], t[2]});
  return polygons;
}

TEST(Invariance, TheWorkingFrameTurnsWithTheModelAndKeepsASymmetricOnesAxes) {
  const TriangleMesh y = synth::make_example("y").surface;
  const Eigen::Matrix3d rotation = turn(37.0);
  TriangleMesh turned = y;
  for (Vec3& p : turned.points) p = rotation * p + Vec3(5.0, -3.0, 2.0);
  const WorkingFrame a = working_frame(y.points, polygons_of(y));
  const WorkingFrame b = working_frame(turned.points, polygons_of(turned));
  EXPECT_LT((b.axes - rotation * a.axes).norm(), 1e-12);
  EXPECT_NEAR(std::abs(a.axes.determinant() - 1.0), 0.0, 1e-12);
  double largest_difference = 0.0;
  for (std::size_t i = 0; i < y.points.size(); ++i)
    largest_difference =
        std::max(largest_difference, (a.to_working(y.points[i]) - b.to_working(turned.points[i])).norm());
  EXPECT_LT(largest_difference, 1e-12);
  // An octagonal prism's cross-section has two moments equal to round-off: its axes are not set
  // by the surface, so the input's stay; only the origin moves.
  TriangleMesh prism;
  for (int k = 0; k < 8; ++k)
    for (double z : {0.0, 10.0})
      prism.points.emplace_back(std::cos(k * std::numbers::pi / 4.0), std::sin(k * std::numbers::pi / 4.0), z);
  for (int k = 0; k < 8; ++k) {
    const int a = 2 * k, b = 2 * ((k + 1) % 8);
    prism.triangles.push_back({a, b, b + 1});
    prism.triangles.push_back({a, b + 1, a + 1});
  }
  const WorkingFrame c = working_frame(prism.points, polygons_of(prism));
  EXPECT_EQ(c.axes, Eigen::Matrix3d::Identity());
  EXPECT_EQ(c.origin, centring_origin(bounding_box(prism.points)));
  // Polygons naming no point are skipped, and an empty input keeps the input's frame.
  EXPECT_EQ(working_frame(y.points, {{0, 1, static_cast<int>(y.points.size())}}).axes, Eigen::Matrix3d::Identity());
  EXPECT_EQ(working_frame({}, {}).origin, Vec3::Zero());
}

TEST(Invariance, ARealModelTurnedAndMovedIsMeshedAsTheSameModel) {
  // The cerebral tree turned by 37 degrees used to lose 8 % of its hexes and a quarter of its
  // worst scaled Jacobian: its tolerances followed the axis-aligned bounding box, and a grid
  // point relaxed onto its neighbour took the round-off's quality.
  TUBEMESH_REQUIRE_REAL_DATA();
  const std::filesystem::path dir = testing::fresh_temp_dir("invariance-turned");
  const TriangleMesh original = repair_surface(read_polygon_soup(testing::real_data_dir() / "gmsh_cerebral.stl")).mesh;
  const double diagonal = bounding_box(original.points).diagonal();
  const Eigen::Matrix3d rotation = turn(37.0);
  const Vec3 shift = 10.0 * diagonal * Vec3(0.6, -0.48, 0.64);
  TriangleMesh turned = original;
  for (Vec3& p : turned.points) p = rotation * p + shift;
  write_vtp(dir / "original.vtp", original);
  write_vtp(dir / "turned.vtp", turned);
  Progress quiet(true);
  const PipelineResult a = run_pipeline(dir / "original.vtp", dir / "original", {}, quiet);
  const PipelineResult b = run_pipeline(dir / "turned.vtp", dir / "turned", {}, quiet);
  ASSERT_TRUE(a.hex && b.hex);
  ASSERT_EQ(b.hex->mesh.hexes.size(), a.hex->mesh.hexes.size());
  ASSERT_EQ(b.hex->mesh.points.size(), a.hex->mesh.points.size());
  const Comparison c =
      compare(a, input_frame_points(a, [](const Vec3& p) { return p; }), b,
              input_frame_points(b, [&](const Vec3& p) { return Vec3(rotation.transpose() * (p - shift)); }), diagonal);
  std::printf(
      "gmsh_cerebral, %zu hexes, turned by 37 degrees and moved: points within %.2g of the diagonal, worst "
      "scaled Jacobian %.3f, %.2g apart\n",
      a.hex->mesh.hexes.size(), c.largest_move, a.hex->quality.min, c.jacobian_difference);
  EXPECT_LT(c.largest_move, 1e-9);
  EXPECT_LT(c.jacobian_difference, 1e-6);
}

TEST(Invariance, FloatCoordinatesTooCoarseForTheSurfaceAreRefusedAtRepairWithTheFigure) {
  const std::filesystem::path dir = testing::fresh_temp_dir("invariance-floats");
  TriangleMesh far = synth::make_example("y").surface;
  const double diagonal = bounding_box(far.points).diagonal();
  const auto write_at = [&](double diagonals) {
    TriangleMesh moved = far;
    for (Vec3& p : moved.points) p += diagonals * diagonal * Vec3(1.0, 0.6, 0.3);
    const auto path = dir / ("at-" + std::to_string(static_cast<int>(diagonals)) + ".stl");
    write_surface(path, moved);  // STL: 32-bit floats
    return path;
  };
  // Near the origin floats resolve the Y to a hundred-thousandth of its edges; 1e4 diagonals away
  // to a few of them.
  EXPECT_NO_THROW((void)repair_surface(read_polygon_soup(write_at(0.0))));
  const PolygonSoup coarse = read_polygon_soup(write_at(1e4));
  try {
    (void)repair_surface(coarse);
    FAIL() << "a surface resolved in steps of " << coarse.resolution << " was repaired";
  } catch (const InvalidInputError& error) {
    const std::string message = error.what();
    std::printf("%s\n", message.c_str());
    EXPECT_NE(message.find("repair"), std::string::npos) << message;
    EXPECT_NE(message.find("median edge"), std::string::npos) << message;
  }
}

/// Every triangle split in four at its edges' midpoints: the same surface, four times the triangles.
TriangleMesh split_in_four(const TriangleMesh& mesh) {
  TriangleMesh finer;
  finer.points = mesh.points;
  std::map<std::pair<int, int>, int> midpoint;
  const auto middle = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto [it, added] = midpoint.try_emplace(key, static_cast<int>(finer.points.size()));
    if (added) finer.points.push_back(0.5 * (mesh.points[a] + mesh.points[b]));
    return it->second;
  };
  for (const auto& [a, b, c] : mesh.triangles) {
    const int ab = middle(a, b), bc = middle(b, c), ca = middle(c, a);
    finer.triangles.push_back({a, ab, ca});
    finer.triangles.push_back({ab, b, bc});
    finer.triangles.push_back({ca, bc, c});
    finer.triangles.push_back({ab, bc, ca});
  }
  return finer;
}

/// Every point moved by `fraction` of the median edge in a random direction (a fixed seed).
TriangleMesh with_noise(TriangleMesh mesh, double fraction) {
  std::vector<double> edges;
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) edges.push_back((mesh.points[t[i]] - mesh.points[t[(i + 1) % 3]]).norm());
  std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
  std::mt19937 random(1);
  std::normal_distribution<double> normal;
  for (Vec3& p : mesh.points) {
    const Vec3 direction = Vec3(normal(random), normal(random), normal(random)).normalized();
    p += fraction * edges[edges.size() / 2] * direction;
  }
  return mesh;
}

TEST(Invariance, TheElementSizeFollowsTheVesselNotItsTriangles) {
  // The counts come from each branch's circumference as a tube (its area over its length), which
  // the triangles hardly move; the junctions' contours, which they do move, used to set them
  // (sv_demo_aorta_iliac with 1 % noise: 53 % more hexes).
  TUBEMESH_REQUIRE_REAL_DATA();
  const std::filesystem::path dir = testing::fresh_temp_dir("invariance-size");
  for (const std::string name : {"sv_demo_aorta_iliac", "gmsh_carotid"}) {
    const std::filesystem::path file = testing::real_data_dir() / (name + (name[0] == 's' ? ".vtp" : ".stl"));
    const TriangleMesh original = repair_surface(read_polygon_soup(file)).mesh;
    write_vtp(dir / (name + ".vtp"), original);
    write_vtp(dir / (name + "-finer.vtp"), split_in_four(original));
    write_vtp(dir / (name + "-noisy.vtp"), with_noise(original, 0.01));
    Progress quiet(true);
    const PipelineResult a = run_pipeline(dir / (name + ".vtp"), dir / name, {}, quiet);
    const PipelineResult b = run_pipeline(dir / (name + "-finer.vtp"), dir / (name + "-finer"), {}, quiet);
    const PipelineResult c = run_pipeline(dir / (name + "-noisy.vtp"), dir / (name + "-noisy"), {}, quiet);
    ASSERT_TRUE(a.hex && b.hex && c.hex);
    const double hexes = static_cast<double>(a.hex->mesh.hexes.size());
    const double finer = static_cast<double>(b.hex->mesh.hexes.size()) / hexes - 1.0;
    const double noisy = static_cast<double>(c.hex->mesh.hexes.size()) / hexes - 1.0;
    std::printf("%s: %.0f hexes; every triangle split in four: %+.2f %%; 1 %% of an edge's noise: %+.2f %%\n",
                name.c_str(), hexes, 100.0 * finer, 100.0 * noisy);
    // The aim is 3 %; the integer counts leave more where a branch's target lies near a
    // half (14 or 16 around a branch is 31 % in its hexes): the carotid split in four -8.6 %, its
    // internal carotid 16 -> 14 around for a circumference 1.6 % shorter.
    EXPECT_LE(std::abs(finer), 0.10) << name;
    EXPECT_LE(std::abs(noisy), 0.10) << name;
  }
}

}  // namespace
}  // namespace tubemesh
