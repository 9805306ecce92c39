// SPDX-License-Identifier: GPL-3.0-or-later
// The mesh must not depend on where the model sits or on its units: a scan in scanner
// coordinates, far from the origin, or in metres instead of millimetres, is meshed as the same
// model at the origin; and its size follows the vessel, not how the surface was triangulated.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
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
  for (const Vec3& p : result.hex->mesh.points) points.push_back(back(p + result.origin));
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

TEST(Invariance, AModelFarFromTheOriginOrInOtherUnitsIsMeshedAsTheSameModel) {
  const std::filesystem::path dir = testing::fresh_temp_dir("invariance");
  const TriangleMesh near = synth::make_example("y").surface;
  const double diagonal = bounding_box(near.points).diagonal();
  // 1e4 diagonals away (a 5 cm vessel 500 m off), and in units a thousand times smaller.
  const Vec3 shift = 1e4 * diagonal * Vec3(1.0, 0.6, 0.3);
  const double scale = 1000.0;
  TriangleMesh far = near, scaled = near;
  for (Vec3& p : far.points) p += shift;
  for (Vec3& p : scaled.points) p *= scale;
  write_vtp(dir / "near.vtp", near);  // doubles: the files keep every digit
  write_vtp(dir / "far.vtp", far);
  write_vtp(dir / "scaled.vtp", scaled);

  Progress quiet(true);
  const PipelineResult a = run_pipeline(dir / "near.vtp", dir / "near", {}, quiet);
  const PipelineResult b = run_pipeline(dir / "far.vtp", dir / "far", {}, quiet);
  const PipelineResult c = run_pipeline(dir / "scaled.vtp", dir / "scaled", {}, quiet);
  ASSERT_TRUE(a.hex && b.hex && c.hex);
  ASSERT_EQ(b.hex->mesh.hexes.size(), a.hex->mesh.hexes.size());
  ASSERT_EQ(c.hex->mesh.hexes.size(), a.hex->mesh.hexes.size());
  ASSERT_EQ(b.hex->mesh.points.size(), a.hex->mesh.points.size());
  ASSERT_EQ(c.hex->mesh.points.size(), a.hex->mesh.points.size());

  const std::vector<Vec3> a_points = input_frame_points(a, [](const Vec3& p) { return p; });
  const Comparison moved =
      compare(a, a_points, b, input_frame_points(b, [&](const Vec3& p) { return Vec3(p - shift); }), diagonal);
  const Comparison rescaled =
      compare(a, a_points, c, input_frame_points(c, [&](const Vec3& p) { return Vec3(p / scale); }), diagonal);
  std::printf(
      "%zu hexes; moved 1e4 diagonals: points within %.2g of the diagonal, worst scaled Jacobian %.2g "
      "apart; scaled x%g: %.2g, %.2g\n",
      a.hex->mesh.hexes.size(), moved.largest_move, moved.jacobian_difference, scale, rescaled.largest_move,
      rescaled.jacobian_difference);
  EXPECT_LT(moved.largest_move, 1e-9);
  EXPECT_LT(moved.jacobian_difference, 1e-6);
  EXPECT_LT(rescaled.largest_move, 1e-9);
  EXPECT_LT(rescaled.jacobian_difference, 1e-6);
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
    // The aim is 3 %; the integer counts (12 or 14 around a branch is 36 % in its hexes)
    // leave a little more on some models (the carotid split in four: 3.1 %).
    EXPECT_LE(std::abs(finer), 0.05) << name;
    EXPECT_LE(std::abs(noisy), 0.05) << name;
  }
}

}  // namespace
}  // namespace tubemesh
