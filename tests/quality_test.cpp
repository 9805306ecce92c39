// SPDX-License-Identifier: GPL-3.0-or-later
// Quality stage: scaled Jacobians checked cell by cell against the installed vtkMeshQuality,
// exact values on known shapes, Hausdorff distances on shapes with known answers, summaries.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDataArray.h>
#include <vtkDataSet.h>
#include <vtkMeshQuality.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include "tubemesh/core/error.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/quality/face_checks.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {
namespace {

using Hex = std::array<Vec3, 8>;
using Quad = std::array<Vec3, 4>;

// ---------------------------------------------------------------------------------------------
// vtkMeshQuality as the judge

template <std::size_t N>
std::vector<double> vtk_quality(const std::vector<std::array<Vec3, N>>& cells) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();  // the default float points would round the corners
  std::vector<vtkIdType> ids(N);
  vtkSmartPointer<vtkDataSet> data;
  auto quality = vtkSmartPointer<vtkMeshQuality>::New();
  if constexpr (N == 8) {
    auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
    grid->Allocate(static_cast<vtkIdType>(cells.size()));
    for (const auto& cell : cells) {
      for (std::size_t k = 0; k < N; ++k) ids[k] = points->InsertNextPoint(cell[k].data());
      grid->InsertNextCell(VTK_HEXAHEDRON, static_cast<vtkIdType>(N), ids.data());
    }
    grid->SetPoints(points);
    data = grid;
    quality->SetHexQualityMeasureToScaledJacobian();
  } else {
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->AllocateEstimate(static_cast<vtkIdType>(cells.size()), 4);
    for (const auto& cell : cells) {
      for (std::size_t k = 0; k < N; ++k) ids[k] = points->InsertNextPoint(cell[k].data());
      poly->InsertNextCell(VTK_QUAD, static_cast<vtkIdType>(N), ids.data());
    }
    poly->SetPoints(points);
    data = poly;
    quality->SetQuadQualityMeasureToScaledJacobian();
  }
  quality->SetInputData(data);
  quality->Update();
  vtkDataArray* values = quality->GetOutput()->GetCellData()->GetArray("Quality");
  EXPECT_NE(values, nullptr);
  std::vector<double> out;
  if (values == nullptr) return out;
  for (vtkIdType i = 0; i < values->GetNumberOfTuples(); ++i) out.push_back(values->GetTuple1(i));
  return out;
}

struct Comparison {
  std::size_t compared = 0;
  std::size_t bit_identical = 0;
  double max_difference = 0.0;
};

template <std::size_t N, typename Measure>
Comparison compare_with_vtk(const std::vector<std::array<Vec3, N>>& cells, Measure ours) {
  const std::vector<double> theirs = vtk_quality(cells);
  Comparison c;
  EXPECT_EQ(theirs.size(), cells.size());
  if (theirs.size() != cells.size()) return c;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const double mine = ours(cells[i]);
    const double difference = std::abs(mine - theirs[i]);  // 1e30 - 1e30 is 0 as well
    ++c.compared;
    if (mine == theirs[i]) ++c.bit_identical;
    c.max_difference = std::max(c.max_difference, difference);
    EXPECT_LT(difference, 1e-9) << "cell " << i << ": ours " << mine << ", vtk " << theirs[i];
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// Random cells

const Hex kUnitCube = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0),
                       Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(1, 1, 1), Vec3(0, 1, 1)};
const Quad kUnitSquare = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};

class CellFactory {
 public:
  explicit CellFactory(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int index(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  Vec3 noise(double amplitude) {
    return {uniform(-amplitude, amplitude), uniform(-amplitude, amplitude), uniform(-amplitude, amplitude)};
  }
  Eigen::Matrix3d rotation() {
    Eigen::Quaterniond q(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    return q.normalized().toRotationMatrix();
  }
  // A random similarity (rotation, scale over six decades, translation) applied to all corners.
  template <std::size_t N>
  std::array<Vec3, N> placed(std::array<Vec3, N> cell) {
    const Eigen::Matrix3d r = rotation();
    const double scale = std::pow(10.0, uniform(-3, 3));
    const Vec3 shift = noise(100.0);
    for (Vec3& p : cell) p = scale * (r * p) + shift;
    return cell;
  }

  Hex perturbed_cube(double amplitude) {
    Hex h = kUnitCube;
    for (Vec3& p : h) p += noise(amplitude);
    return placed(h);
  }
  Hex strongly_distorted() {
    Hex h = kUnitCube;
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = uniform(-1, 1);
    for (Vec3& p : h) p = a * p + noise(0.45);
    return placed(h);
  }
  Hex corner_through_opposite_face() {
    Hex h = kUnitCube;
    const int k = index(8);
    const Vec3 centre(0.5, 0.5, 0.5);
    h[static_cast<std::size_t>(k)] += uniform(1.2, 2.5) * (centre - h[static_cast<std::size_t>(k)]);
    for (Vec3& p : h) p += noise(0.05);
    return placed(h);
  }
  Hex mirrored() {
    Hex h = perturbed_cube(0.15);
    for (Vec3& p : h) p.x() = -p.x();
    return h;
  }
  Hex near_degenerate() {
    Hex h = kUnitCube;
    for (Vec3& p : h) p += noise(1e-3);
    switch (index(3)) {
      case 0:  // nearly flat
        for (std::size_t k = 4; k < 8; ++k) h[k].z() = std::pow(10.0, uniform(-12, -3));
        break;
      case 1: {  // one edge nearly collapsed
        const double gap = std::pow(10.0, uniform(-14, -4));
        h[1] = h[0] + Vec3(gap, 0, 0);
        break;
      }
      default:  // one face nearly collapsed to a point
        for (std::size_t k = 4; k < 8; ++k) h[k] = Vec3(0.5, 0.5, 1) + noise(1e-9);
    }
    return placed(h);
  }
  Hex collapsed() {
    Hex h = perturbed_cube(0.2);
    switch (index(4)) {
      case 0: {  // two corners coincide exactly (an edge or a diagonal)
        const int a = index(8);
        int b = index(8);
        if (b == a) b = (a + 1) % 8;
        h[static_cast<std::size_t>(b)] = h[static_cast<std::size_t>(a)];
        break;
      }
      case 1:  // top face collapsed: a pyramid
        for (std::size_t k = 5; k < 8; ++k) h[k] = h[4];
        break;
      case 2:  // everything on one plane
        for (Vec3& p : h) p.z() = 0.0;
        break;
      default:  // all corners coincide
        for (Vec3& p : h) p = h[0];
    }
    return h;
  }
  // Corners near the 1e-30 threshold of Verdict, where the result flips to 1e30.
  Hex at_threshold() {
    Hex h = kUnitCube;
    const double scale = 1e-15 * std::pow(10.0, uniform(-0.3, 0.3));
    for (Vec3& p : h) p = scale * (p + noise(0.3));
    return h;
  }
  Hex random_points() {
    Hex h;
    for (Vec3& p : h) p = noise(1.0);
    return h;
  }

  Quad square_like(double in_plane, double out_of_plane) {
    Quad q = kUnitSquare;
    for (Vec3& p : q)
      p += Vec3(uniform(-in_plane, in_plane), uniform(-in_plane, in_plane), uniform(-out_of_plane, out_of_plane));
    return placed(q);
  }
  Quad concave() {
    Quad q = kUnitSquare;
    const int k = index(4);
    q[static_cast<std::size_t>(k)] =
        Vec3(0.5, 0.5, 0) + uniform(0.0, 0.4) * (kUnitSquare[static_cast<std::size_t>(k)] - Vec3(0.5, 0.5, 0)) +
        noise(0.05);
    return placed(q);
  }
  Quad inverted() {
    Quad q = square_like(0.2, 0.1);
    const int k = index(4);
    std::swap(q[static_cast<std::size_t>(k)], q[static_cast<std::size_t>((k + 1) % 4)]);  // bow tie
    return q;
  }
  Quad collapsed_edge() {
    Quad q = square_like(0.3, 0.2);
    switch (index(5)) {
      case 0:  // Verdict's triangle branch
        q[3] = q[2];
        break;
      case 1:  // triangle branch with a degenerate triangle
        q[3] = q[2];
        q[1] = q[0];
        break;
      case 2:  // zero-length edge elsewhere: 0
        q[1] = q[0];
        break;
      case 3:  // nearly collapsed edge
        q[2] = q[1] + noise(1e-13);
        break;
      default:  // "almost" collapsed: the offset vanishes in rounding, so exactly collapsed
        q[3] = q[2] + noise(1e-300);
        break;
    }
    return q;
  }
  Quad flat_line() {
    Quad q;
    const Vec3 d = noise(1.0);
    for (Vec3& p : q) p = uniform(-1, 1) * d;
    return q;
  }
  Quad quad_at_threshold() {
    Quad q = kUnitSquare;
    const double scale = 1e-30 * std::pow(10.0, uniform(-0.5, 0.5));
    for (Vec3& p : q) p = scale * (p + noise(0.3));
    return q;
  }
  Quad random_quad() {
    Quad q;
    for (Vec3& p : q) p = noise(1.0);
    return q;
  }

 private:
  std::mt19937_64 rng_;
};

std::vector<Hex> random_hexes() {
  CellFactory f(20240611);
  std::vector<Hex> cells;
  for (int i = 0; i < 200; ++i) {
    cells.push_back(f.perturbed_cube(0.1));
    cells.push_back(f.strongly_distorted());
    cells.push_back(f.corner_through_opposite_face());
    cells.push_back(f.mirrored());
    cells.push_back(f.near_degenerate());
    cells.push_back(f.collapsed());
    cells.push_back(f.at_threshold());
    cells.push_back(f.random_points());
  }
  return cells;
}

std::vector<Quad> random_quads() {
  CellFactory f(977);
  std::vector<Quad> cells;
  for (int i = 0; i < 200; ++i) {
    cells.push_back(f.square_like(0.2, 0.0));
    cells.push_back(f.square_like(0.3, 0.4));
    cells.push_back(f.concave());
    cells.push_back(f.inverted());
    cells.push_back(f.collapsed_edge());
    cells.push_back(f.flat_line());
    cells.push_back(f.quad_at_threshold());
    cells.push_back(f.random_quad());
  }
  return cells;
}

// ---------------------------------------------------------------------------------------------

TEST(QualityScaledJacobian, HexMatchesVtkMeshQualityOnRandomCells) {
  const std::vector<Hex> cells = random_hexes();
  const Comparison c = compare_with_vtk(cells, [](const Hex& h) { return hex_scaled_jacobian(h); });
  EXPECT_GE(c.compared, 1000u);
  std::cout << "[ hex  ] compared " << c.compared << " cells with vtkMeshQuality, " << c.bit_identical
            << " bit-identical, max |difference| " << c.max_difference << "\n";
  // The sample must reach every branch: inverted, degenerate (1e30) and regular cells.
  std::size_t inverted = 0, degenerate = 0, good = 0;
  for (const Hex& h : cells) {
    const double v = hex_scaled_jacobian(h);
    inverted += v <= 0.0;
    degenerate += v == kVerdictDegenerate;
    good += v > 0.5 && v <= 1.0;
  }
  EXPECT_GT(inverted, 200u);
  EXPECT_GT(degenerate, 100u);
  EXPECT_GT(good, 200u);
}

TEST(QualityScaledJacobian, QuadMatchesVtkMeshQualityOnRandomCells) {
  const std::vector<Quad> cells = random_quads();
  const Comparison c = compare_with_vtk(cells, [](const Quad& q) { return quad_scaled_jacobian(q); });
  EXPECT_GE(c.compared, 1000u);
  std::cout << "[ quad ] compared " << c.compared << " cells with vtkMeshQuality, " << c.bit_identical
            << " bit-identical, max |difference| " << c.max_difference << "\n";
  std::size_t inverted = 0, zero = 0, good = 0;
  for (const Quad& q : cells) {
    const double v = quad_scaled_jacobian(q);
    inverted += v < 0.0;
    zero += v == 0.0;
    good += v > 0.5;
  }
  EXPECT_GT(inverted, 100u);
  EXPECT_GT(zero, 100u);
  EXPECT_GT(good, 200u);
}

TEST(QualityScaledJacobian, HexExactValues) {
  EXPECT_DOUBLE_EQ(hex_scaled_jacobian(kUnitCube), 1.0);
  // x += s z keeps the volume and tilts the vertical edges: 1 / sqrt(1 + s^2) at every corner.
  for (double s : {0.5, 1.0, 3.0}) {
    Hex sheared = kUnitCube;
    for (std::size_t k = 4; k < 8; ++k) sheared[k].x() += s;
    EXPECT_NEAR(hex_scaled_jacobian(sheared), 1.0 / std::sqrt(1.0 + s * s), 1e-15) << s;
  }
  // A box of any size and aspect is 1; mirrored, -1.
  Hex box = kUnitCube;
  for (Vec3& p : box) p = p.cwiseProduct(Vec3(3.0, 0.01, 200.0));
  EXPECT_NEAR(hex_scaled_jacobian(box), 1.0, 1e-15);
  for (Vec3& p : box) p.y() = -p.y();
  EXPECT_NEAR(hex_scaled_jacobian(box), -1.0, 1e-15);
}

TEST(QualityScaledJacobian, HexVerdictDegenerateCases) {
  // Coincident corners: Verdict gives 1e30 (not 0), even though other corners are fine.
  Hex h = kUnitCube;
  h[6] = h[7];
  EXPECT_EQ(hex_scaled_jacobian(h), kVerdictDegenerate);
  // Top face turned against the bottom so that the centre's vertical axis sums to zero while all
  // 12 edges keep their length: only the centre Jacobian sees it, and it answers 1e30.
  Hex twisted = kUnitCube;
  twisted[4] += Vec3(0.25, 0.125, -0.5);
  twisted[5] += Vec3(-0.125, 0.25, -1.5);
  twisted[6] += Vec3(-0.25, -0.125, -0.5);
  twisted[7] += Vec3(0.125, -0.25, -1.5);
  const Vec3 axis =
      twisted[4] + twisted[5] + twisted[6] + twisted[7] - twisted[0] - twisted[1] - twisted[2] - twisted[3];
  ASSERT_EQ(axis.squaredNorm(), 0.0);
  EXPECT_EQ(hex_scaled_jacobian(twisted), kVerdictDegenerate);
  EXPECT_EQ(vtk_quality(std::vector<Hex>{twisted}).at(0), kVerdictDegenerate);
}

TEST(QualityScaledJacobian, QuadExactValues) {
  EXPECT_DOUBLE_EQ(quad_scaled_jacobian(kUnitSquare), 1.0);
  // A rhombus with a 60 degree angle: sin 60.
  const Quad rhombus = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1.5, std::sqrt(0.75), 0), Vec3(0.5, std::sqrt(0.75), 0)};
  EXPECT_NEAR(quad_scaled_jacobian(rhombus), std::sqrt(0.75), 1e-15);
  // Corner 3 on corner 2: Verdict measures the triangle 0-1-2; equilateral gives 1.
  const Quad triangle = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, std::sqrt(0.75), 0), Vec3(0.5, std::sqrt(0.75), 0)};
  EXPECT_NEAR(quad_scaled_jacobian(triangle), 1.0, 1e-15);
  // Any other zero-length edge gives 0.
  Quad collapsed = kUnitSquare;
  collapsed[1] = collapsed[0];
  EXPECT_EQ(quad_scaled_jacobian(collapsed), 0.0);
  // A symmetric bow tie has no centre normal ((e0 - e2) x (e1 - e3) = 0): Verdict says 0.
  const Quad bow_tie = {kUnitSquare[0], kUnitSquare[2], kUnitSquare[1], kUnitSquare[3]};
  EXPECT_EQ(quad_scaled_jacobian(bow_tie), 0.0);
  // An uneven one is inverted at corners 2 and 3, worst at 3: (1, 0) x (-1, -1) / (1 * sqrt 2).
  const Quad uneven = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)};
  EXPECT_NEAR(quad_scaled_jacobian(uneven), -1.0 / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(vtk_quality(std::vector<Quad>{bow_tie, uneven}),
            (std::vector<double>{quad_scaled_jacobian(bow_tie), quad_scaled_jacobian(uneven)}));
}

TEST(QualityScaledJacobian, WholeMeshesInParallel) {
  const std::vector<Hex> cells = random_hexes();
  HexMesh hexes;
  for (const Hex& h : cells) {
    std::array<int, 8> ids{};
    for (std::size_t k = 0; k < 8; ++k) {
      ids[k] = static_cast<int>(hexes.points.size());
      hexes.points.push_back(h[k]);
    }
    hexes.hexes.push_back(ids);
  }
  const std::vector<double> values = scaled_jacobians(hexes);
  ASSERT_EQ(values.size(), cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) EXPECT_EQ(values[i], hex_scaled_jacobian(cells[i]));

  QuadMesh quads;
  quads.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(2, 0, 0), Vec3(2, 1, 0)};
  quads.quads = {{0, 1, 2, 3}, {1, 4, 5, 2}};
  const std::vector<double> q = scaled_jacobians(quads);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_DOUBLE_EQ(q[0], 1.0);
  EXPECT_DOUBLE_EQ(q[1], 1.0);

  quads.quads.push_back({0, 1, 2, 6});
  EXPECT_THROW((void)scaled_jacobians(quads), InvalidInputError);
  hexes.hexes.push_back({0, 1, 2, 3, 4, 5, 6, -1});
  EXPECT_THROW((void)scaled_jacobians(hexes), InvalidInputError);
}

/// Two unit cubes stacked along z, sharing the face z = 1; `top_shift` moves the upper cube's top face.
HexMesh stacked_cubes(const Vec3& top_shift = Vec3::Zero()) {
  HexMesh mesh;
  for (int z = 0; z <= 2; ++z)
    for (const auto& [x, y] : {std::pair{0, 0}, std::pair{1, 0}, std::pair{1, 1}, std::pair{0, 1}})
      mesh.points.push_back(Vec3(x, y, z) + (z == 2 ? top_shift : Vec3::Zero()));
  mesh.hexes = {{0, 1, 2, 3, 4, 5, 6, 7}, {4, 5, 6, 7, 8, 9, 10, 11}};
  return mesh;
}

TEST(QualityFaceChecks, TwoCubesShareOneOrthogonalFace) {
  const FaceChecks checks = check_faces(stacked_cubes());
  EXPECT_EQ(checks.internal_faces, 1u);
  EXPECT_EQ(checks.boundary_faces, 10u);
  EXPECT_EQ(checks.non_manifold_faces, 0u);
  EXPECT_NEAR(checks.max_non_orthogonality, 0.0, 1e-9);
  EXPECT_EQ(checks.negative_face_tets, 0u);
  EXPECT_EQ(checks.concave_cells, 0u);
  // One face between them each: checkMesh's determinant is 0 for a cell with fewer than 2.
  EXPECT_EQ(checks.small_determinant_cells, 2u);
}

TEST(QualityFaceChecks, ABlocksCellsSpanSpaceUntilALayerIsFlattened) {
  HexMesh block;
  auto id = [](int i, int j, int k) { return (k * 4 + j) * 4 + i; };
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) block.points.emplace_back(i, j, k);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        block.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  const FaceChecks checks = check_faces(block);
  EXPECT_EQ(checks.internal_faces, 54u);
  EXPECT_EQ(checks.small_determinant_cells, 0u);
  // Flatten the middle layer to a thousandth: its corner cells' inner faces are nearly parallel.
  for (Vec3& p : block.points)
    if (p.z() == 2.0) p.z() = 1.001;
  EXPECT_GT(check_faces(block).small_determinant_cells, 0u);
}

TEST(QualityFaceChecks, ADentedHexIsConcave) {
  HexMesh mesh = stacked_cubes();
  EXPECT_FALSE(is_concave(mesh.points, mesh.hexes[0]));
  mesh.points[6] = Vec3(0.2, 0.2, 0.2);  // the lower cube's far top corner pushed in past its centre
  EXPECT_TRUE(is_concave(mesh.points, mesh.hexes[0]));
  EXPECT_GE(check_faces(mesh).concave_cells, 1u);
}

TEST(QualityFaceChecks, ShearingTheUpperCubeTiltsTheLineBetweenTheCentres) {
  // The sheared cube is a parallelepiped: its centre moves by half the shift.
  const FaceChecks mild = check_faces(stacked_cubes(Vec3(1.0, 0.0, 0.0)));
  EXPECT_NEAR(mild.max_non_orthogonality, std::atan(0.5) * 180.0 / M_PI, 1e-9);
  EXPECT_NEAR(mild.mean_non_orthogonality, mild.max_non_orthogonality, 1e-9);
  EXPECT_EQ(mild.severely_non_orthogonal, 0u);
  EXPECT_TRUE(mild.worst_non_orthogonal_at.isApprox(Vec3(0.5, 0.5, 1.0), 1e-12));
  const FaceChecks severe = check_faces(stacked_cubes(Vec3(6.0, 0.0, 0.0)));
  EXPECT_NEAR(severe.max_non_orthogonality, std::atan(3.0) * 180.0 / M_PI, 1e-9);
  EXPECT_EQ(severe.severely_non_orthogonal, 1u);
  EXPECT_EQ(severe.non_orthogonality_errors, 0u);
}

TEST(QualityFaceChecks, TheShearedCubesTopIsAsSkewAsItIsShifted) {
  // The top face's centre lies s off the normal through the cell's centre, whose reach in that
  // direction is 0.5: OpenFOAM's skewness s / 0.5 / 2 = s; the shared face's s / 4 over 0.5.
  const FaceChecks mild = check_faces(stacked_cubes(Vec3(1.0, 0.0, 0.0)));
  EXPECT_NEAR(mild.max_skewness, 1.0, 1e-9);
  EXPECT_EQ(mild.skewed_faces, 0u);
  const FaceChecks severe = check_faces(stacked_cubes(Vec3(6.0, 0.0, 0.0)));
  EXPECT_NEAR(severe.max_skewness, 6.0, 1e-9);
  EXPECT_EQ(severe.skewed_faces, 1u);
  EXPECT_TRUE(severe.most_skewed_at.isApprox(Vec3(6.5, 0.5, 2.0), 1e-12));
  EXPECT_NEAR(check_faces(stacked_cubes()).max_skewness, 0.0, 1e-12);
}

TEST(QualityFaceChecks, AnInsideOutHexOrAButterflyFaceIsCaught) {
  HexMesh inside_out = stacked_cubes();
  inside_out.hexes[1] = {4, 7, 6, 5, 8, 11, 10, 9};  // uses the shared face in the lower cube's sense
  EXPECT_EQ(check_faces(inside_out).non_manifold_faces, 1u);
  HexMesh butterfly = stacked_cubes();
  std::swap(butterfly.points[5], butterfly.points[6]);  // the shared face crosses itself
  const FaceChecks checks = check_faces(butterfly);
  EXPECT_GE(checks.negative_face_tets, 1u);
  HexMesh bad = stacked_cubes();
  bad.hexes[0][3] = 12;
  EXPECT_THROW((void)check_faces(bad), InvalidInputError);
}

TEST(QualitySummary, KnownVectors) {
  const QualitySummary even = summarize({0.9, -0.2, 0.6, 0.4, 1.0, 0.0});
  EXPECT_EQ(even.count, 6u);
  EXPECT_DOUBLE_EQ(even.min, -0.2);
  EXPECT_DOUBLE_EQ(even.max, 1.0);
  EXPECT_DOUBLE_EQ(even.median, 0.5);
  EXPECT_DOUBLE_EQ(even.fraction_above_half, 0.5);
  EXPECT_EQ(even.inverted, 2u);

  const QualitySummary odd = summarize({0.7, 0.5, 0.3});
  EXPECT_EQ(odd.count, 3u);
  EXPECT_DOUBLE_EQ(odd.median, 0.5);
  EXPECT_DOUBLE_EQ(odd.fraction_above_half, 1.0 / 3.0);  // 0.5 itself is not above half
  EXPECT_EQ(odd.inverted, 0u);

  const QualitySummary empty = summarize({});
  EXPECT_EQ(empty.count, 0u);
  EXPECT_EQ(empty.min, 0.0);
  EXPECT_EQ(empty.median, 0.0);
  EXPECT_EQ(empty.max, 0.0);
  EXPECT_EQ(empty.fraction_above_half, 0.0);
  EXPECT_EQ(empty.inverted, 0u);

  EXPECT_THROW((void)summarize({0.5, std::numeric_limits<double>::quiet_NaN()}), InvalidInputError);
}

// ---------------------------------------------------------------------------------------------
// Distances

// Latitude-longitude sphere: closed, every vertex on the sphere.
TriangleMesh uv_sphere(double radius, int rings, int segments) {
  constexpr double kPi = 3.14159265358979323846;
  TriangleMesh m;
  m.points.emplace_back(0, 0, radius);
  for (int i = 1; i < rings; ++i) {
    const double theta = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * kPi * j / segments;
      m.points.emplace_back(radius * std::sin(theta) * std::cos(phi), radius * std::sin(theta) * std::sin(phi),
                            radius * std::cos(theta));
    }
  }
  m.points.emplace_back(0, 0, -radius);
  const int south = static_cast<int>(m.points.size()) - 1;
  const auto at = [&](int ring, int j) { return 1 + (ring - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, at(1, j), at(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  for (int j = 0; j < segments; ++j) m.triangles.push_back({south, at(rings - 1, j + 1), at(rings - 1, j)});
  return m;
}

TEST(QualityDistance, ConcentricSpheresAreRadiusDifferenceApart) {
  const TriangleMesh inner = uv_sphere(1.0, 96, 192);
  const TriangleMesh outer = uv_sphere(1.1, 96, 192);
  const DistanceResult d = symmetric_hausdorff(inner, outer);
  EXPECT_NEAR(d.hausdorff, 0.1, 0.001);
  EXPECT_NEAR(d.forward, 0.1, 0.001);
  EXPECT_NEAR(d.backward, 0.1, 0.001);
  EXPECT_DOUBLE_EQ(d.hausdorff, std::max(d.forward, d.backward));
  EXPECT_NEAR(d.relative, d.hausdorff / (2.2 * std::sqrt(3.0)), 1e-9);

  // A sample cap far below the default still gives the answer (vertices are always sampled).
  DistanceOptions coarse;
  coarse.max_samples = 20000;
  EXPECT_NEAR(symmetric_hausdorff(inner, outer, coarse).hausdorff, 0.1, 0.001);
}

TEST(QualityDistance, MeshAgainstItselfIsZero) {
  const TriangleMesh sphere = uv_sphere(2.0, 40, 80);
  const DistanceResult d = symmetric_hausdorff(sphere, sphere);
  EXPECT_LT(d.hausdorff, 1e-12);
  EXPECT_LT(d.relative, 1e-12);
}

TEST(QualityDistance, OneVertexMovedByD) {
  const TriangleMesh reference = uv_sphere(1.0, 40, 80);
  TriangleMesh moved = reference;
  const double d = 0.05;
  Vec3& p = moved.points[1 + 19 * 80 + 7];  // a vertex on the equator
  p += d * p.normalized();
  // The sphere's hull lies behind the tangent plane at every vertex: the moved vertex is exactly
  // d from the reference, and no reference point is farther than d from the moved mesh.
  const DistanceResult r = symmetric_hausdorff(moved, reference);
  EXPECT_NEAR(r.forward, d, 1e-12);
  EXPECT_LE(r.backward, d + 1e-12);
  EXPECT_NEAR(r.hausdorff, d, 1e-12);
}

TEST(QualityDistance, SamplesFaceInteriorsNotOnlyVertices) {
  // Flat unit square (two triangles) against the same square as a pyramid with apex height 0.1:
  // the square's vertices all lie on the pyramid, yet its centre is 0.05 / sqrt(0.26) away.
  TriangleMesh flat;
  flat.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
  flat.triangles = {{0, 1, 2}, {0, 2, 3}};
  TriangleMesh pyramid;
  pyramid.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0.5, 0.5, 0.1)};
  pyramid.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  const DistanceResult r = symmetric_hausdorff(flat, pyramid);
  EXPECT_NEAR(r.forward, 0.05 / std::sqrt(0.26), 1e-12);
  EXPECT_NEAR(r.backward, 0.1, 1e-12);
  EXPECT_NEAR(r.hausdorff, 0.1, 1e-12);
}

TEST(QualityDistance, SurfaceSamplesCoverTheSurfaceOnceEach) {
  TriangleMesh square;
  square.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(5, 5, 5)};  // last unused
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const double spacing = 0.1;
  const SurfaceSamples samples = sample_surface(square, spacing);
  ASSERT_EQ(samples.points.size(), samples.triangle.size());
  // Every point of the square lies within one spacing of a sample.
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      const Vec3 p(i / 20.0, j / 20.0, 0.0);
      double nearest = 1e9;
      for (const Vec3& s : samples.points) nearest = std::min(nearest, (s - p).norm());
      EXPECT_LE(nearest, spacing) << "at " << p.transpose();
    }
  // No sample twice (a shared edge or vertex is measured once), the unused point never, and
  // every sample on the triangle it names.
  for (std::size_t a = 0; a < samples.points.size(); ++a) {
    EXPECT_LT(samples.points[a].z(), 1e-12);
    EXPECT_TRUE(samples.triangle[a] == 0 || samples.triangle[a] == 1);
    const Vec3& p = samples.points[a];
    const bool on_first = p.x() >= p.y() - 1e-12;  // triangle 0 is below the diagonal
    if (std::abs(p.x() - p.y()) > 1e-12) {
      EXPECT_EQ(samples.triangle[a], on_first ? 0 : 1) << p.transpose();
    }
    for (std::size_t b = a + 1; b < samples.points.size(); ++b)
      EXPECT_GT((samples.points[a] - samples.points[b]).norm(), 1e-9) << a << " and " << b;
  }
  // Without the vertices: four fewer.
  EXPECT_EQ(sample_surface(square, spacing, 2'000'000, false).points.size(), samples.points.size() - 4);
  EXPECT_THROW((void)sample_surface(square, 0.0), InvalidInputError);
}

TEST(QualityDistance, DegenerateReferenceTrianglesAreHarmless) {
  TriangleMesh flat;
  flat.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0.5, 0, 0)};
  flat.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 4, 1}, {2, 2, 2}};  // a sliver and a point
  TriangleMesh lifted = flat;
  for (Vec3& p : lifted.points) p.z() = 0.01;
  const DistanceResult r = symmetric_hausdorff(lifted, flat);
  EXPECT_NEAR(r.hausdorff, 0.01, 1e-12);
}

TEST(QualityDistance, TheLocatorFindsTheNearestPointAndTriangleWithOrWithoutHints) {
  // The unit square z = 0 as two triangles; points above it project straight down.
  TriangleMesh square;
  square.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const SurfaceLocator locator(square);
  const std::vector<Vec3> points = {{0.8, 0.2, 0.5}, {0.2, 0.8, -0.3}, {2.0, 0.5, 0.0}};
  const std::vector<SurfacePoint> found = locator.nearest(points);
  ASSERT_EQ(found.size(), 3U);
  EXPECT_LT((found[0].point - Vec3(0.8, 0.2, 0.0)).norm(), 1e-12);
  EXPECT_EQ(found[0].triangle, 0);
  EXPECT_LT((found[1].point - Vec3(0.2, 0.8, 0.0)).norm(), 1e-12);
  EXPECT_EQ(found[1].triangle, 1);
  EXPECT_LT((found[2].point - Vec3(1.0, 0.5, 0.0)).norm(), 1e-12);
  const std::vector<double> distance = locator.distances(points);
  EXPECT_NEAR(distance[0], 0.5, 1e-12);
  EXPECT_NEAR(distance[2], 1.0, 1e-12);
  // Hints (even poor ones) give the same answers.
  const std::vector<SurfacePoint> hints(3, SurfacePoint{Vec3(0.0, 0.0, 0.0), 1});
  const std::vector<SurfacePoint> hinted = locator.nearest(points, &hints);
  for (std::size_t i = 0; i < points.size(); ++i) EXPECT_LT((hinted[i].point - found[i].point).norm(), 1e-12);
  const std::vector<SurfacePoint> too_few(2);
  EXPECT_THROW((void)locator.nearest(points, &too_few), InvalidInputError);
  const std::vector<SurfacePoint> out_of_range(3, SurfacePoint{Vec3::Zero(), 2});
  EXPECT_THROW((void)locator.nearest(points, &out_of_range), InvalidInputError);
}

TEST(QualityDistance, TheLocatorsDistanceToATriangleIsExactInEveryRegionAndOnDegenerateOnes) {
  // Points all around single triangles (beyond each corner, each edge, above the face), and
  // triangles that are slivers, needles, segments and points; the judge is CGAL's exact kernel.
  using Exact = CGAL::Exact_predicates_exact_constructions_kernel;
  const auto exact = [](const Vec3& p) { return Exact::Point_3(p.x(), p.y(), p.z()); };
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const auto any = [&] { return Vec3(unit(random), unit(random), unit(random)); };
  for (int t = 0; t < 300; ++t) {
    TriangleMesh triangle;
    const Vec3 a = any(), b = any();
    switch (t % 5) {
      case 0:
        triangle.points = {a, b, any()};
        break;
      case 1:
        triangle.points = {a, b, a + 0.5 * (b - a) + 1e-9 * any()};
        break;  // a sliver
      case 2:
        triangle.points = {a, b, a + 2.0 * (b - a)};
        break;  // collinear
      case 3:
        triangle.points = {a, a, b};
        break;  // two corners coincide
      default:
        triangle.points = {a, a, a};
        break;  // a point
    }
    triangle.triangles = {{0, 1, 2}};
    const SurfaceLocator locator(triangle);
    std::vector<Vec3> points;
    for (int k = 0; k < 40; ++k) points.push_back(2.0 * any());
    const std::vector<double> distance = locator.distances(points);
    const std::vector<SurfacePoint> nearest = locator.nearest(points);
    const Exact::Triangle_3 judge(exact(triangle.points[0]), exact(triangle.points[1]), exact(triangle.points[2]));
    for (std::size_t k = 0; k < points.size(); ++k) {
      const double truth = std::sqrt(CGAL::to_double(CGAL::squared_distance(exact(points[k]), judge)));
      EXPECT_NEAR(distance[k], truth, 1e-12) << "triangle " << t << ", point " << k;
      EXPECT_NEAR((nearest[k].point - points[k]).norm(), truth, 1e-12) << "triangle " << t << ", point " << k;
      EXPECT_LT(CGAL::to_double(CGAL::squared_distance(exact(nearest[k].point), judge)), 1e-24)
          << "the nearest point lies off the triangle: triangle " << t << ", point " << k;
    }
  }
}

TEST(QualityDistance, RejectsEmptyAndInvalidMeshes) {
  const TriangleMesh sphere = uv_sphere(1.0, 8, 16);
  EXPECT_THROW((void)symmetric_hausdorff(TriangleMesh{}, sphere), InvalidInputError);
  EXPECT_THROW((void)symmetric_hausdorff(sphere, TriangleMesh{}), InvalidInputError);
  TriangleMesh broken = sphere;
  broken.triangles.push_back({0, 1, 9999});
  EXPECT_THROW((void)symmetric_hausdorff(broken, sphere), InvalidInputError);
  broken = sphere;
  broken.points[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)symmetric_hausdorff(sphere, broken), InvalidInputError);
  try {
    (void)symmetric_hausdorff(sphere, TriangleMesh{});
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "quality");
  }
  // A reference indexed beforehand gives the same answer; a locator of another surface is refused.
  const TriangleMesh outer = uv_sphere(1.1, 8, 16);
  const SurfaceLocator outer_locator(outer);
  EXPECT_EQ(symmetric_hausdorff(sphere, outer, outer_locator).hausdorff, symmetric_hausdorff(sphere, outer).hausdorff);
  const SurfaceLocator finer_locator(uv_sphere(1.1, 12, 24));
  EXPECT_THROW((void)symmetric_hausdorff(sphere, outer, finer_locator), InvalidInputError);
}

TEST(QualityDistance, TriangulatedSplitsAlongTheShorterDiagonal) {
  QuadMesh quads;
  // Quad 0: diagonal 1-3 is shorter; quad 1: diagonal 0-2 is shorter.
  quads.points = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(3, 1, 0), Vec3(1, 1, 0),
                  Vec3(0, 3, 0), Vec3(1, 3, 0), Vec3(0, 4, 0), Vec3(-1, 4, 0)};
  quads.quads = {{0, 1, 2, 3}, {4, 5, 6, 7}};
  const TriangleMesh t = triangulated(quads);
  ASSERT_EQ(t.triangles.size(), 4u);
  EXPECT_EQ(t.points.size(), quads.points.size());
  EXPECT_EQ(t.triangles[0], (std::array<int, 3>{0, 1, 3}));
  EXPECT_EQ(t.triangles[1], (std::array<int, 3>{1, 2, 3}));
  EXPECT_EQ(t.triangles[2], (std::array<int, 3>{4, 5, 6}));
  EXPECT_EQ(t.triangles[3], (std::array<int, 3>{4, 6, 7}));
  double area = 0.0;
  for (const auto& tri : t.triangles) {
    const Vec3& a = t.points[static_cast<std::size_t>(tri[0])];
    area += 0.5 *
            (t.points[static_cast<std::size_t>(tri[1])] - a).cross(t.points[static_cast<std::size_t>(tri[2])] - a).z();
  }
  EXPECT_NEAR(area, 2.0 + 1.0, 1e-12);  // counter-clockwise triangles, area kept
  quads.quads.push_back({0, 1, 2, 8});
  EXPECT_THROW((void)triangulated(quads), InvalidInputError);
}

}  // namespace
}  // namespace tubemesh
