// SPDX-License-Identifier: GPL-3.0-or-later
// Decomposition: every branch a cylinder (a disk cap at a blind end), nothing lost or doubled,
// contours that pair up across junctions, on the synthetic examples, random trees and real models.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "test_support.h"
#include "tubemesh/core/error.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/decomposition/split_triangles.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

struct Topology {
  int components = 0;
  int euler = 0;
  int loops = 0;
};

/// Components, Euler characteristic and boundary loops of the triangles `faces` of `mesh`.
Topology topology_of(const TriangleMesh& mesh, const std::vector<int>& faces) {
  TriangleMesh patch;
  patch.points = mesh.points;
  for (int f : faces) patch.triangles.push_back(mesh.triangles[f]);
  const TriangleAdjacency adjacency = triangle_adjacency(patch);
  std::vector<int> component;
  Topology t;
  t.components = triangle_components(patch, adjacency, component);
  std::map<std::pair<int, int>, int> edges;
  std::vector<bool> used(patch.points.size(), false);
  for (const auto& tri : patch.triangles)
    for (int k = 0; k < 3; ++k) {
      used[tri[k]] = true;
      ++edges[std::minmax(tri[k], tri[(k + 1) % 3])];
    }
  t.euler = static_cast<int>(std::count(used.begin(), used.end(), true)) - static_cast<int>(edges.size()) +
            static_cast<int>(patch.triangles.size());
  t.loops = static_cast<int>(boundary_loops(patch, adjacency).size());
  return t;
}

/// The checks every decomposition must pass; returns the worst junction contour turning (x 2 pi).
double expect_valid(const DecompositionResult& d, const CenterlineResult& centerline) {
  EXPECT_EQ(d.branches.size(), centerline.branches.size());
  std::vector<int> seen(d.mesh.triangles.size(), 0);
  double area = 0.0;
  double worst_turning = 0.0;
  for (int b = 0; b < static_cast<int>(d.branches.size()); ++b) {
    SCOPED_TRACE("branch " + std::to_string(b));
    const BranchPatch& patch = d.branches[b];
    const Topology cylinder = topology_of(d.mesh, patch.triangles);
    EXPECT_EQ(cylinder.components, 1);
    EXPECT_EQ(cylinder.euler, 0);
    EXPECT_EQ(cylinder.loops, 2);
    if (!patch.cap_triangles.empty()) {
      const Topology disk = topology_of(d.mesh, patch.cap_triangles);
      EXPECT_EQ(disk.components, 1);
      EXPECT_EQ(disk.euler, 1);
      EXPECT_EQ(disk.loops, 1);
    }
    for (const auto* faces : {&patch.triangles, &patch.cap_triangles})
      for (int f : *faces) {
        ++seen[f];
        area += 0.5 * triangle_area_normal(d.mesh, f).norm();
        EXPECT_EQ(d.triangle_branch[f], b);
      }
    for (const Contour& c : patch.contours) {
      EXPECT_FALSE(c.segments.empty());
      // Each junction segment has a twin on the neighbouring branch, facing back at this one.
      for (const ContourSegment& s : c.segments) {
        if (c.kind != ContourKind::junction) continue;
        EXPECT_GE(s.neighbour, 0);
        if (s.neighbour < 0) continue;
        bool twin = false;
        for (const Contour& other : d.branches[s.neighbour].contours)
          for (const ContourSegment& t : other.segments) twin |= t.neighbour == b;
        EXPECT_TRUE(twin) << "segment towards branch " << s.neighbour;
      }
      if (c.kind == ContourKind::junction) worst_turning = std::max(worst_turning, c.turning_angle / (2.0 * M_PI));
    }
  }
  for (std::size_t f = 0; f < seen.size(); ++f) EXPECT_EQ(seen[f], 1) << "triangle " << f;
  EXPECT_NEAR(area, d.trimmed_area, 1e-9 * d.trimmed_area) << "patch areas against the trimmed surface";
  return worst_turning;
}

DecompositionResult decomposed(const synth::Example& example, CenterlineResult& centerline) {
  const RepairResult surface = repair_surface(testing::soup_of(example.surface));
  centerline = extract_centerline(surface);
  return decompose(surface, centerline);
}

TEST(Decomposition, EverySyntheticExampleGivesCylinders) {
  for (const char* name : {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "pentafurcation",
                           "loop", "aneurysm", "stub", "capped"}) {
    SCOPED_TRACE(name);
    CenterlineResult centerline;
    const DecompositionResult d = decomposed(synth::make_example(name), centerline);
    const double turning = expect_valid(d, d.centerline);  // the centerline after any merge
    int caps = 0;
    for (const BranchPatch& p : d.branches) caps += p.cap_triangles.empty() ? 0 : 1;
    EXPECT_EQ(caps, node_count(d.centerline.graph, NodeType::blind_end));
    EXPECT_EQ(d.merged_junctions, 0) << "every synthetic junction and dome is far enough apart to cut";
    std::printf("decomposition %-14s %zu patches, worst junction contour turning %.2f x 2 pi\n", name,
                d.branches.size(), turning);
  }
}

TEST(Decomposition, RandomTreesGiveCylinders) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    synth::ExampleOptions options;
    options.seed = seed;
    options.branches = 10 + static_cast<int>(6 * seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    CenterlineResult centerline;
    const DecompositionResult d = decomposed(synth::make_example("random", options), centerline);
    (void)expect_valid(d, d.centerline);
  }
}

// Sweep seed 122: the trimming plane of a short leaf crossed two triangles so close to the vertex
// they share that both cuts snapped to it on their other edges; each then made the same zero-area
// triangle, in reverse, and the leaf's patch was refused (2 components, Euler characteristic -2).
TEST(Decomposition, SweepTreeWhoseEndCutSnapsToACornerGivesCylinders) {
  CenterlineResult centerline;
  const DecompositionResult d = decomposed(synth::make_example("random", synth::sweep_tree(122)), centerline);
  (void)expect_valid(d, d.centerline);
}

TEST(SplitTriangles, ACutSnappedToTheLoneCornerOnOneEdgeLeavesNoZeroAreaTriangle) {
  // Two triangles share the edge a-c; a alone has label 1.  The cuts on a-b and a-e lie within
  // the snap of a, the one on a-c halfway: a keeps no area, and the shorter diagonal of either
  // remaining quad (a-c here) would make a triangle along a-c.
  TriangleMesh mesh;
  mesh.points = {{0, 0, 0}, {3, 0, 0}, {0, 1, 0}, {-3, 0, 0}};  // a, b, c, e
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<int> label = {1, 0, 0, 0};
  const LabelledSurface split = split_triangles(
      mesh, label, [](int a, int b) { return a == 0 && b == 2 ? 0.5 : 0.05; }, 0.1);
  double area = 0.0;
  std::map<std::pair<int, int>, int> uses;
  for (std::size_t f = 0; f < split.mesh.triangles.size(); ++f) {
    const auto& t = split.mesh.triangles[f];
    const double twice = (split.mesh.points[t[1]] - split.mesh.points[t[0]])
                             .cross(split.mesh.points[t[2]] - split.mesh.points[t[0]])
                             .norm();
    EXPECT_GT(twice, 1e-6) << "triangle " << f << " has no area";
    EXPECT_EQ(split.triangle_label[f], 0) << "triangle " << f;
    area += 0.5 * twice;
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  }
  EXPECT_NEAR(area, 3.0, 1e-12);
  for (const auto& [edge, count] : uses) EXPECT_LE(count, 2) << edge.first << "-" << edge.second;
}

TEST(Decomposition, FlatCapsAreTrimmedAway) {
  const synth::Example example = synth::make_example("capped");
  const RepairResult surface = repair_surface(testing::soup_of(example.surface));
  const CenterlineResult centerline = extract_centerline(surface);
  DecompositionOptions at_the_rim;
  at_the_rim.end_margin = 0.0;
  const DecompositionResult d = decompose(surface, centerline, at_the_rim);
  double cap_area = 0.0, band_area = 0.0;
  for (const VesselEnd& end : surface.ends) {
    for (int f : end.cap_triangles) cap_area += 0.5 * triangle_area_normal(surface.mesh, f).norm();
    band_area += 2.0 * M_PI * end.radius * DecompositionOptions{}.end_margin * end.radius;
  }
  EXPECT_GT(cap_area, 0.0);
  EXPECT_NEAR(d.removed_area, cap_area, 0.02 * cap_area);
  // By default a band of the margin's width goes too.
  const DecompositionResult with_margin = decompose(surface, centerline);
  EXPECT_NEAR(with_margin.removed_area, cap_area + band_area, 0.02 * (cap_area + band_area));
  DecompositionOptions bad;
  bad.end_margin = -0.1;
  EXPECT_THROW((void)decompose(surface, centerline, bad), InvalidInputError);
  bad.end_margin = 1.5;
  EXPECT_THROW((void)decompose(surface, centerline, bad), InvalidInputError);
  int open_contours = 0;
  for (const BranchPatch& p : d.branches)
    for (const Contour& c : p.contours) open_contours += c.kind == ContourKind::vessel_end ? 1 : 0;
  EXPECT_EQ(open_contours, 3);
}

TEST(Decomposition, AnEndWhoseWallRollsInIsTrimmedPastTheLip) {
  // The cylinder (radius 1, z from 0 to 10) with its top end rolled in over its last 0.6, as
  // capping tools leave it: the radius falls to 0.5 at the rim, where the wall tilts 59 degrees
  // from the axis. It tilts 40 degrees at z = 9.70; a triangle (0.15 here) lower, the
  // wall meets the cut at a good angle.
  synth::ExampleOptions fine;
  fine.density = 2.0;
  synth::Example example = synth::make_example("cylinder", fine);
  for (Vec3& p : example.surface.points) {
    const double into_lip = (p.z() - 9.4) / 0.6;
    if (into_lip > 0.0) p.head<2>() *= 1.0 - 0.5 * into_lip * into_lip;
  }
  const RepairResult surface = repair_surface(testing::soup_of(example.surface));
  const CenterlineResult centerline = extract_centerline(surface);
  const DecompositionResult d = decompose(surface, centerline);
  ASSERT_EQ(d.end_depths.size(), 2u);
  for (std::size_t k = 0; k < surface.ends.size(); ++k) {
    if (surface.ends[k].centre.z() > 5.0) continue;
    EXPECT_DOUBLE_EQ(d.end_depths[k], DecompositionOptions{}.end_margin) << "a straight end keeps the margin";
  }
  int top_points = 0;
  for (const BranchPatch& patch : d.branches)
    for (const Contour& contour : patch.contours)
      for (int v : contour.loop) {
        const double z = d.mesh.points[v].z();
        if (z < 5.0) continue;
        ++top_points;
        EXPECT_LE(z, 9.71) << "the cut stops inside the lip, at end point " << v;
        EXPECT_GE(z, 9.55) << "the cut goes deeper than the lip needs, at end point " << v;
      }
  EXPECT_GT(top_points, 0);
  std::printf("lipped end: cut %.2f of its radius inside the rim\n",
              d.end_depths[surface.ends[0].centre.z() > 5.0 ? 0 : 1]);
}

/// Turning (x 2 pi) of the true junction curves of the synthetic Y traced on the same triangles:
/// each vertex labelled by the tube whose wall it is nearest (distance to the true axis minus the
/// radius), the label boundary cut where two such distances are equal.
double true_junction_turning(const synth::Example& example, const RepairResult& surface) {
  const CenterlineGraph& truth = example.centerline;
  const int branches = branch_count(truth);
  auto wall_distance = [&](const Vec3& p, int branch) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < truth.edges.size(); ++e) {
      if (truth.edge_branch[e] != branch) continue;
      const auto& a = truth.nodes[truth.edges[e][0]];
      const auto& b = truth.nodes[truth.edges[e][1]];
      const Vec3 ab = b.position - a.position;
      const double t = std::clamp((p - a.position).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a.position + t * ab - p).norm() - ((1 - t) * a.radius + t * b.radius));
    }
    return best;
  };
  const TriangleMesh& mesh = surface.mesh;
  std::vector<std::vector<double>> distance(mesh.points.size(), std::vector<double>(branches));
  std::vector<int> label(mesh.points.size());
  for (std::size_t v = 0; v < mesh.points.size(); ++v) {
    for (int b = 0; b < branches; ++b) distance[v][b] = wall_distance(mesh.points[v], b);
    label[v] = static_cast<int>(std::min_element(distance[v].begin(), distance[v].end()) - distance[v].begin());
  }
  const LabelledSurface split = split_triangles(
      mesh, label,
      [&](int a, int b) {
        const double da = distance[a][label[a]] - distance[a][label[b]];
        const double db = distance[b][label[a]] - distance[b][label[b]];
        return da == db ? 0.5 : da / (da - db);
      },
      0.0);
  double worst = 0.0;
  for (int b = 0; b < branches; ++b) {
    TriangleMesh patch;
    patch.points = split.mesh.points;
    for (std::size_t f = 0; f < split.mesh.triangles.size(); ++f)
      if (split.triangle_label[f] == b) patch.triangles.push_back(split.mesh.triangles[f]);
    for (const auto& loop : boundary_loops(patch, triangle_adjacency(patch))) {
      double turning = 0.0;
      bool open_end = true;
      for (std::size_t i = 0; i < loop.size(); ++i) {
        const Vec3& p = patch.points[loop[i]];
        const Vec3 in = p - patch.points[loop[(i + loop.size() - 1) % loop.size()]];
        const Vec3 out = patch.points[loop[(i + 1) % loop.size()]] - p;
        if (in.norm() > 0 && out.norm() > 0)
          turning += std::acos(std::clamp(in.normalized().dot(out.normalized()), -1.0, 1.0));
        open_end &= loop[i] < static_cast<int>(mesh.points.size());  // an end rim: input vertices only
      }
      if (!open_end) worst = std::max(worst, turning / (2.0 * M_PI));
    }
  }
  return worst;
}

TEST(Decomposition, JunctionContoursAreAsSmoothAsTheTrueJunctionCurve) {
  const synth::Example example = synth::make_example("y");
  const RepairResult surface = repair_surface(testing::soup_of(example.surface));
  const CenterlineResult centerline = extract_centerline(surface);
  const DecompositionResult d = decompose(surface, centerline);
  const double ours = expect_valid(d, d.centerline);
  const double truth = true_junction_turning(example, surface);
  std::printf(
      "Y junction contours: worst total turning %.2f x 2 pi; true junction curve on the same mesh %.2f x 2 pi\n", ours,
      truth);
  EXPECT_GT(truth, 1.0);
  EXPECT_LT(ours, 1.5 * truth) << "a staircase along triangle edges turns far more than the true curve";
}

TEST(Decomposition, RealModelsGiveCylinders) {
  TUBEMESH_REQUIRE_REAL_DATA();
  const std::vector<std::string> files = testing::real_mesh_files();
  ASSERT_EQ(files.size(), 15u) << "the manifest's mesh files";
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const RepairResult surface = repair_surface(read_polygon_soup(testing::real_data_dir() / file));
    const CenterlineResult centerline = extract_centerline(surface);
    const DecompositionResult d = decompose(surface, centerline);
    const double turning = expect_valid(d, d.centerline);  // the centerline after any merge
    std::printf(
        "decomposition %-38s %2zu patches, worst junction contour turning %.2f x 2 pi, trimmed %.2g%% of the area\n",
        file.c_str(), d.branches.size(), turning, 100.0 * d.removed_area / (d.removed_area + d.trimmed_area));
  }
}

}  // namespace
}  // namespace tubemesh
