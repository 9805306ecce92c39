// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "test_support.h"
#include "tubemesh/core/error.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

using testing::open_cylinder;
using testing::soup_of;

int count_kind(const RepairResult& r, VesselEnd::Kind kind) {
  return static_cast<int>(
      std::count_if(r.ends.begin(), r.ends.end(), [&](const VesselEnd& e) { return e.kind == kind; }));
}

const RepairRecord* find_repair(const RepairResult& r, const std::string& kind) {
  for (const auto& record : r.repairs)
    if (record.kind == kind) return &record;
  return nullptr;
}

TEST(Repair, CleanCylinderHasTwoOpenEndsAtItsRims) {
  const RepairResult r = repair_surface(soup_of(open_cylinder(12, 16, 1.0, 4.0)));
  EXPECT_TRUE(r.repairs.empty());
  ASSERT_EQ(r.ends.size(), 2u);
  EXPECT_EQ(r.genus, 0);
  for (const VesselEnd& end : r.ends) {
    EXPECT_EQ(end.kind, VesselEnd::Kind::open);
    EXPECT_EQ(end.rim.size(), 16u);
    EXPECT_NEAR(std::abs(end.centre.z() - 2.0), 2.0, 1e-9);
    // Outward normal: away from the tube, along the axis.
    EXPECT_NEAR(end.normal.z(), end.centre.z() > 2.0 ? 1.0 : -1.0, 1e-9);
    // A regular 16-gon inscribed in the unit circle has area 8 sin(2 pi / 16).
    EXPECT_NEAR(end.radius, std::sqrt(8.0 * std::sin(2.0 * M_PI / 16.0) / M_PI), 1e-9);
  }
}

TEST(Repair, MergesCoincidentVerticesOfASoup) {
  const TriangleMesh mesh = open_cylinder();
  PolygonSoup soup;
  for (const auto& t : mesh.triangles) {  // every triangle with its own three points, as in STL
    std::vector<int> polygon;
    for (int v : t) {
      polygon.push_back(static_cast<int>(soup.points.size()));
      soup.points.push_back(mesh.points[v] + Vec3::Constant(1e-9));
    }
    soup.polygons.push_back(polygon);
  }
  const RepairResult r = repair_surface(soup);
  EXPECT_EQ(r.mesh.points.size(), mesh.points.size());
  EXPECT_EQ(r.mesh.triangles.size(), mesh.triangles.size());
  const RepairRecord* merge = find_repair(r, "merge_vertices");
  ASSERT_NE(merge, nullptr);
  EXPECT_EQ(merge->count, soup.points.size() - mesh.points.size());
  EXPECT_EQ(r.ends.size(), 2u);
}

TEST(Repair, DoesNotMergeVerticesFartherThanTheTolerance) {
  RepairOptions options;
  options.merge_tolerance = 1e-9;
  PolygonSoup soup = soup_of(open_cylinder());
  soup.points.push_back(soup.points[0] + Vec3(1e-3, 0, 0));  // unused point near point 0
  const RepairResult r = repair_surface(soup, options);
  EXPECT_EQ(find_repair(r, "merge_vertices"), nullptr);
  ASSERT_NE(find_repair(r, "drop_unused_points"), nullptr);
}

TEST(Repair, DropsDegenerateAndDuplicateFaces) {
  PolygonSoup soup = soup_of(open_cylinder());
  soup.polygons.push_back({0, 0, 1});
  soup.polygons.push_back(soup.polygons[3]);
  soup.polygons.push_back({5, 6});
  const RepairResult r = repair_surface(soup);
  EXPECT_EQ(r.mesh.triangles.size(), open_cylinder().triangles.size());
  EXPECT_NE(find_repair(r, "drop_degenerate_faces"), nullptr);
  EXPECT_NE(find_repair(r, "drop_duplicate_faces"), nullptr);
}

TEST(Repair, OrientsFacesConsistentlyAndOutward) {
  PolygonSoup soup = soup_of(open_cylinder());
  for (std::size_t f = 0; f < soup.polygons.size(); f += 3) std::swap(soup.polygons[f][1], soup.polygons[f][2]);
  const RepairResult r = repair_surface(soup);
  EXPECT_NE(find_repair(r, "orient_faces"), nullptr);
  EXPECT_GT(enclosed_volume(r.mesh), 0.0);
  const TriangleAdjacency adjacency = triangle_adjacency(r.mesh);
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    const int o = adjacency.opposite[h];
    if (o >= 0) {
      EXPECT_EQ(halfedge_vertices(r.mesh, h)[0], halfedge_vertices(r.mesh, o)[1]);
    }
  }
}

TEST(Repair, TriangulatesQuadsAndPolygons) {
  PolygonSoup soup;
  const int segments = 16;
  const int rings = 6;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j)
      soup.points.emplace_back(std::cos(2 * M_PI * j / segments), std::sin(2 * M_PI * j / segments), i);
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments;
      soup.polygons.push_back({a, b, b + segments, a + segments});
    }
  std::vector<int> cap;  // a 16-gon closing one end
  for (int j = segments - 1; j >= 0; --j) cap.push_back(j);
  soup.polygons.push_back(cap);
  const RepairResult r = repair_surface(soup);
  EXPECT_EQ(r.mesh.triangles.size(), 2u * (rings - 1) * segments + (segments - 2));
  ASSERT_NE(find_repair(r, "triangulate_polygons"), nullptr);
  EXPECT_EQ(find_repair(r, "triangulate_polygons")->count, static_cast<std::size_t>((rings - 1) * segments + 1));
}

TEST(Repair, RefusesNonFiniteCoordinatesNamingThePoint) {
  PolygonSoup soup = soup_of(open_cylinder());
  soup.points[7].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    (void)repair_surface(soup);
    FAIL() << "NaN accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("point 7"), std::string::npos) << e.what();
    EXPECT_EQ(e.stage(), "repair");
  }
  soup.points[7].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)repair_surface(soup), InvalidInputError);
}

TEST(Repair, RefusesNonManifoldEdgesWithCountAndPosition) {
  PolygonSoup soup = soup_of(open_cylinder());
  soup.points.emplace_back(0.0, 0.0, 10.0);
  const auto& t = soup.polygons[0];
  soup.polygons.push_back({t[1], t[2], static_cast<int>(soup.points.size() - 1)});  // third face on interior edge t1-t2
  try {
    (void)repair_surface(soup);
    FAIL() << "non-manifold edge accepted";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1 non-manifold edge"), std::string::npos) << what;
    EXPECT_NE(what.find(" at ("), std::string::npos) << what;
  }
}

TEST(Repair, RefusesNonManifoldVertices) {
  PolygonSoup soup = soup_of(open_cylinder());
  const Vec3 apex = soup.points[0];
  const int base = static_cast<int>(soup.points.size());
  // A closed tetrahedron-like fan touching the tube only at point 0.
  soup.points.push_back(apex + Vec3(0.5, 0.0, -1.0));
  soup.points.push_back(apex + Vec3(0.5, 0.5, -1.0));
  soup.points.push_back(apex + Vec3(0.5, -0.5, -1.2));
  soup.polygons.push_back({0, base, base + 1});
  soup.polygons.push_back({0, base + 1, base + 2});
  soup.polygons.push_back({0, base + 2, base});
  soup.polygons.push_back({base, base + 2, base + 1});
  try {
    (void)repair_surface(soup);
    FAIL() << "non-manifold vertex accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-manifold vertex"), std::string::npos) << e.what();
  }
}

TEST(Repair, RefusesTwoComponentsUnlessAskedForTheLargest) {
  const TriangleMesh small = open_cylinder(6, 12, 0.5, 2.0);
  PolygonSoup soup = soup_of(open_cylinder());
  const int offset = static_cast<int>(soup.points.size());
  for (const Vec3& p : small.points) soup.points.push_back(p + Vec3(5.0, 0.0, 0.0));
  for (const auto& t : small.triangles) soup.polygons.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  try {
    (void)repair_surface(soup);
    FAIL() << "two components accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 connected components"), std::string::npos) << e.what();
  }
  RepairOptions options;
  options.largest_component = true;
  const RepairResult r = repair_surface(soup, options);
  EXPECT_EQ(r.mesh.triangles.size(), open_cylinder().triangles.size());
  EXPECT_NE(find_repair(r, "keep_largest_component"), nullptr);
}

TEST(Repair, RefusesASurfaceThatIntersectsItselfSayingHowOftenAndWhere) {
  // One wall point of a tube pushed through the opposite wall: its triangles cross it.
  TriangleMesh tube = open_cylinder(12, 16, 1.0, 4.0);
  std::size_t pushed = 0;
  for (std::size_t v = 0; v < tube.points.size(); ++v)
    if (std::abs(tube.points[v].z() - 2.0) < 0.2 && tube.points[v].x() > 0.99) pushed = v;
  ASSERT_GT(tube.points[pushed].x(), 0.99);
  tube.points[pushed].x() = -1.5;
  try {
    (void)repair_surface(soup_of(tube));
    FAIL() << "a self-intersecting surface accepted";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("intersects itself"), std::string::npos) << what;
    EXPECT_NE(what.find("pair(s) of triangles"), std::string::npos) << what;
    EXPECT_NE(what.find("near ("), std::string::npos) << what;
  }
  // Untouched, it passes.
  EXPECT_NO_THROW((void)repair_surface(soup_of(open_cylinder(12, 16, 1.0, 4.0))));
}

TEST(Repair, RefusesAHoleInTheWallWithItsSizeAndPlace) {
  // Five triangles around a wall vertex halfway up the tube: a hole of about one edge.
  TriangleMesh tube = open_cylinder(24, 32, 1.0, 8.0);
  int centre = -1;
  for (int v = 0; v < static_cast<int>(tube.points.size()); ++v)
    if (std::abs(tube.points[v].z() - 4.0) < 0.2 && tube.points[v].x() > 0.99) centre = v;
  ASSERT_GE(centre, 0);
  std::vector<std::array<int, 3>> kept;
  int dropped = 0;
  for (const auto& t : tube.triangles)
    if (std::find(t.begin(), t.end(), centre) != t.end() && dropped < 5)
      ++dropped;
    else
      kept.push_back(t);
  tube.triangles = kept;
  try {
    (void)repair_surface(soup_of(tube));
    FAIL() << "a tube with a hole of " << dropped << " triangles accepted";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    std::printf("%s\n", what.c_str());
    EXPECT_NE(what.find("1 hole(s) in the wall"), std::string::npos) << what;
    EXPECT_NE(what.find("radius 0."), std::string::npos) << what;
    EXPECT_NE(what.find("the smallest vessel end has radius"), std::string::npos) << what;
  }
  // The tube's own two ends reach the wall within about a radius.
  for (const VesselEnd& end : repair_surface(soup_of(open_cylinder(24, 32, 1.0, 8.0))).ends)
    EXPECT_LT(end.wall_reach, 1.5);
}

TEST(Repair, RefusesASingleTriangle) {
  PolygonSoup soup;
  soup.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  soup.polygons = {{0, 1, 2}};
  EXPECT_THROW((void)repair_surface(soup), InvalidInputError);
}

TEST(Repair, IsScaleFree) {
  const RepairResult reference = repair_surface(soup_of(open_cylinder()));
  for (const double scale : {1e-6, 1e8}) {
    PolygonSoup soup = soup_of(open_cylinder());
    for (Vec3& p : soup.points) p *= scale;
    const RepairResult r = repair_surface(soup);
    EXPECT_EQ(r.mesh.triangles.size(), reference.mesh.triangles.size()) << scale;
    ASSERT_EQ(r.ends.size(), 2u) << scale;
    EXPECT_NEAR(r.ends[0].radius / scale, reference.ends[0].radius, 1e-9) << scale;
    EXPECT_NEAR(r.bbox_diagonal / scale, reference.bbox_diagonal, 1e-9) << scale;
  }
}

TEST(Repair, RefusesExtentsLostInTheCoordinatesPrecision) {
  PolygonSoup soup = soup_of(open_cylinder());
  for (Vec3& p : soup.points) p = p * 1e-3 + Vec3::Constant(1e8);
  EXPECT_THROW((void)repair_surface(soup), InvalidInputError);
}

TEST(Repair, FindsFlatCapsAsVesselEnds) {
  // Close both ends of the cylinder with planar fans through a centre point, at a sharp crease.
  PolygonSoup soup = soup_of(open_cylinder(12, 16, 1.0, 4.0));
  const int rings = 12, segments = 16;
  for (int end = 0; end < 2; ++end) {
    const int centre = static_cast<int>(soup.points.size());
    soup.points.emplace_back(0.0, 0.0, end == 0 ? 0.0 : 4.0);
    // Inner ring for a cap made of more than a fan, like a meshed disc.
    const int ring0 = end == 0 ? 0 : (rings - 1) * segments;
    const int inner = static_cast<int>(soup.points.size());
    for (int j = 0; j < segments; ++j) {
      const Vec3& p = soup.points[ring0 + j];
      soup.points.emplace_back(0.5 * p.x(), 0.5 * p.y(), p.z());
    }
    for (int j = 0; j < segments; ++j) {
      const int a = ring0 + j, b = ring0 + (j + 1) % segments, c = inner + j, d = inner + (j + 1) % segments;
      if (end == 0) {
        soup.polygons.push_back({a, c, b});
        soup.polygons.push_back({b, c, d});
        soup.polygons.push_back({c, centre, d});
      } else {
        soup.polygons.push_back({a, b, c});
        soup.polygons.push_back({b, d, c});
        soup.polygons.push_back({c, d, centre});
      }
    }
  }
  const RepairResult r = repair_surface(soup);
  EXPECT_EQ(count_kind(r, VesselEnd::Kind::open), 0);
  ASSERT_EQ(count_kind(r, VesselEnd::Kind::cap), 2);
  for (const VesselEnd& cap : r.ends) {
    EXPECT_EQ(cap.cap_triangles.size(), 3u * segments);
    EXPECT_NEAR(std::abs(cap.normal.z()), 1.0, 1e-9);
    EXPECT_NEAR(cap.normal.z(), cap.centre.z() > 2.0 ? 1.0 : -1.0, 1e-9);
    EXPECT_NEAR(cap.centre.x(), 0.0, 1e-9);
  }
}

TEST(Repair, AClosedBoxHasNoCaps) {
  // Six flat faces meeting at sharp creases: flat, but no face closes a tube.
  PolygonSoup soup;
  for (int i = 0; i < 8; ++i) soup.points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) soup.polygons.push_back({q[0], q[1], q[2], q[3]});
  RepairOptions options;
  options.minimum_triangles = 12;
  const RepairResult r = repair_surface(soup, options);
  EXPECT_TRUE(r.ends.empty());
}

}  // namespace
}  // namespace tubemesh

namespace tubemesh {
namespace {

TEST(Repair, FindsExactlyTheVesselEndsOfEverySyntheticExample) {
  for (const std::string& name : synth::example_names()) {
    for (const bool capped : {false, true}) {
      synth::ExampleOptions options;
      options.capped = capped;
      const synth::Example example = synth::make_example(name, options);
      SCOPED_TRACE(name + (capped ? " capped" : " open"));
      const RepairResult r = repair_surface(testing::soup_of(example.surface));
      EXPECT_TRUE(r.repairs.empty());
      EXPECT_EQ(static_cast<int>(r.ends.size()), example.vessel_ends);
      const bool all_caps = capped || name == "capped";
      for (const VesselEnd& end : r.ends) EXPECT_EQ(end.kind, all_caps ? VesselEnd::Kind::cap : VesselEnd::Kind::open);
    }
  }
}

}  // namespace
}  // namespace tubemesh
