// SPDX-License-Identifier: GPL-3.0-or-later
// Centerline topology on synthetic tubes with known answers and on the real models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.h"
#include "tubemesh/centerline/centerline.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh {
namespace {

struct Expected {
  const char* example;
  int branches;
  int junctions;
  int ends;
  int loops;
  int max_valence;
  int blind_ends = 0;
};

RepairResult repaired(const synth::Example& example) {
  return repair_surface(testing::soup_of(example.surface));
}

int max_valence(const CenterlineResult& result) {
  return result.junction_valences.empty() ? 0 : result.junction_valences.rbegin()->first;
}

TEST(Centerline, TopologyOfTheSyntheticExamples) {
  for (const Expected& e :
       {Expected{"cylinder", 1, 0, 2, 0, 0}, Expected{"bent", 1, 0, 2, 0, 0}, Expected{"tortuous", 1, 0, 2, 0, 0},
        Expected{"y", 3, 1, 3, 0, 3}, Expected{"trifurcation", 4, 1, 4, 0, 4}, Expected{"quadfurcation", 5, 1, 5, 0, 5},
        Expected{"pentafurcation", 6, 1, 6, 0, 6}, Expected{"loop", 4, 2, 2, 1, 3}, Expected{"capped", 3, 1, 3, 0, 3},
        Expected{"aneurysm", 3, 1, 2, 0, 3, 1}, Expected{"stub", 3, 1, 2, 0, 3, 1}}) {
    SCOPED_TRACE(e.example);
    const CenterlineResult c = extract_centerline(repaired(synth::make_example(e.example)));
    EXPECT_EQ(static_cast<int>(c.branches.size()), e.branches);
    EXPECT_EQ(node_count(c.graph, NodeType::junction), e.junctions);
    EXPECT_EQ(node_count(c.graph, NodeType::vessel_end), e.ends);
    EXPECT_EQ(loop_count(c.graph), e.loops);
    EXPECT_EQ(max_valence(c), e.max_valence);
    EXPECT_EQ(node_count(c.graph, NodeType::blind_end), e.blind_ends);
  }
}

TEST(Centerline, EveryVertexMapsToANodeAndEveryEndToItsCentre) {
  const RepairResult surface = repaired(synth::make_example("y"));
  const CenterlineResult c = extract_centerline(surface);
  ASSERT_EQ(c.graph.vertex_to_node.size(), surface.mesh.points.size());
  for (int node : c.graph.vertex_to_node) EXPECT_GE(node, 0);
  ASSERT_EQ(c.end_node_of_vessel_end.size(), surface.ends.size());
  for (std::size_t k = 0; k < surface.ends.size(); ++k)
    EXPECT_LT((c.graph.nodes[c.end_node_of_vessel_end[k]].position - surface.ends[k].centre).norm(), 1e-12);
  for (const CenterlineBranch& b : c.branches) {
    EXPECT_GT(b.length, 0.0);
    EXPECT_EQ(b.tangents.size(), b.nodes.size());
  }
}

TEST(Centerline, RandomTreesHaveTheirTrueTopology) {
  // Twenty trees of 10 to 40 branches (issue 3's figure).
  for (unsigned seed = 1; seed <= 20; ++seed) {
    synth::ExampleOptions options;
    options.seed = seed;
    options.branches = 10 + static_cast<int>(7 * seed % 31);
    const synth::Example example = synth::make_example("random", options);
    SCOPED_TRACE("seed " + std::to_string(seed));
    const CenterlineResult c = extract_centerline(repaired(example));
    EXPECT_EQ(static_cast<int>(c.branches.size()), options.branches);
    EXPECT_EQ(node_count(c.graph, NodeType::vessel_end), example.vessel_ends);
    EXPECT_EQ(node_count(c.graph, NodeType::junction), node_count(example.centerline, NodeType::junction));
    EXPECT_EQ(node_count(c.graph, NodeType::blind_end), 0);
    EXPECT_EQ(loop_count(c.graph), 0);
  }
}

TEST(Centerline, BifurcationAneurysmsTheSkeletonContractsIntoTheJunctionGetTheirBlindEnd) {
  // Sweep seed 76 (50 branches): the flow contracts the sac over a bifurcation into the
  // junction's node, so no twig reaches it and the node's vertices reach out into the sac.
  const synth::Example example = synth::make_example("random", synth::sweep_tree(76));
  ASSERT_EQ(node_count(example.centerline, NodeType::blind_end), 1);
  const CenterlineResult c = extract_centerline(repaired(example));
  EXPECT_EQ(c.raw_skeleton_ends, example.vessel_ends);  // the skeleton has no twig into the sac
  ASSERT_EQ(node_count(c.graph, NodeType::blind_end), 1);
  const auto is_blind = [](const CenterlineNode& n) { return n.type == NodeType::blind_end; };
  const CenterlineNode& found = *std::find_if(c.graph.nodes.begin(), c.graph.nodes.end(), is_blind);
  const CenterlineNode& truth =
      *std::find_if(example.centerline.nodes.begin(), example.centerline.nodes.end(), is_blind);
  EXPECT_LT((found.position - truth.position).norm(), 0.5 * truth.radius);  // inside the sac
}

TEST(Centerline, SideAneurysmsTheSkeletonContractsStillGetTheirBlindEnd) {
  // Trees of the robustness sweep (16 and 23 branches) whose side aneurysm the flow contracts into
  // its vessel's axis: no twig reaches the sac.
  for (const unsigned seed : {94u, 143u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const synth::Example example = synth::make_example("random", synth::sweep_tree(seed));
    const CenterlineResult c = extract_centerline(repaired(example));
    EXPECT_EQ(c.raw_skeleton_ends, example.vessel_ends);  // the skeleton has no twig into the sac
    EXPECT_EQ(node_count(c.graph, NodeType::blind_end), node_count(example.centerline, NodeType::blind_end));
    EXPECT_EQ(branch_count(c.graph), branch_count(example.centerline));
    // The blind end lies inside its sac: nearer the true one than the sac's radius.
    for (const CenterlineNode& found : c.graph.nodes) {
      if (found.type != NodeType::blind_end) continue;
      double nearest = std::numeric_limits<double>::infinity(), radius = 0.0;
      for (const CenterlineNode& truth : example.centerline.nodes)
        if (truth.type == NodeType::blind_end && (truth.position - found.position).norm() < nearest) {
          nearest = (truth.position - found.position).norm();
          radius = truth.radius;
        }
      EXPECT_LT(nearest, 0.5 * radius);
    }
  }
}

TEST(Centerline, RealModelsHaveOneEndPerVesselEnd) {
  TUBEMESH_REQUIRE_REAL_DATA();
  struct Model {
    const char* file;
    int branches;
    int junctions;
    int loops;  // from the manifest's genus
    int blind_ends;
  };
  // Branches and junctions counted by eye on renders of the models.  aorta2: the arch and three
  // supra-aortic branches, two of which leave the arch within one arch radius of each other (one
  // 4-furcation).  v4a: the T and its aneurysm dome (one 4-furcation and a blind end).  sv_mel
  // shows no outpouching on the renders, and its skeleton's side twigs are a few hundredths of a
  // radius long: a plain bifurcation, no blind end.
  const Model models[] = {{"gmsh_carotid.stl", 3, 1, 0, 0},
                          {"gmsh_bypass.stl", 4, 2, 1, 0},
                          {"gmsh_bypass_v2012a.stl", 4, 2, 1, 0},
                          {"vmtk_aorta-surface.stl", 3, 1, 0, 0},
                          {"vmtk_aorta-surface-open-ends.stl", 3, 1, 0, 0},
                          {"sv_demo_aorta_iliac.vtp", 3, 1, 0, 0},
                          {"sv_mel_bifurcation_aneurysm.vtp", 3, 1, 0, 0},
                          {"v4a_aneurysm_vascular_model.stl", 4, 1, 0, 1},
                          {"vampy_aneurisk_C0015_artery.vtp", 3, 1, 0, 0},
                          {"vampy_artery_tiny.stl", 3, 1, 0, 0},
                          {"openfoam_torus.obj", 1, 0, 0, 0},
                          {"openfoam_pipeWall.obj", 1, 0, 0, 0},
                          {"gmsh_cerebral.stl", 14, 6, 0, 0},
                          {"gmsh_aorta2.stl", 6, 2, 0, 0},
                          {"xray_phantom_coronary_TRI3_coarse.stl", 11, 5, 0, 0}};
  for (const Model& m : models) {
    SCOPED_TRACE(m.file);
    const RepairResult surface = repair_surface(read_polygon_soup(testing::real_data_dir() / m.file));
    const CenterlineResult c = extract_centerline(surface);
    EXPECT_EQ(node_count(c.graph, NodeType::vessel_end), static_cast<int>(surface.ends.size()));
    EXPECT_EQ(static_cast<int>(c.branches.size()), m.branches);
    EXPECT_EQ(node_count(c.graph, NodeType::junction), m.junctions);
    EXPECT_EQ(loop_count(c.graph), m.loops);
    EXPECT_EQ(node_count(c.graph, NodeType::blind_end), m.blind_ends);
  }
}

/// Distance from `p` to the polyline edges of `graph`, and the radius interpolated there.
std::pair<double, double> distance_to_graph(const CenterlineGraph& graph, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  double radius = 0.0;
  for (const auto& [a, b] : graph.edges) {
    const Vec3& pa = graph.nodes[a].position;
    const Vec3 ab = graph.nodes[b].position - pa;
    const double t = std::clamp((p - pa).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const double d = (pa + t * ab - p).norm();
    if (d < best) {
      best = d;
      radius = (1 - t) * graph.nodes[a].radius + t * graph.nodes[b].radius;
    }
  }
  return {best, radius};
}

TEST(Centerline, FollowsTheTrueCenterlineAndJunctions) {
  for (const char* name :
       {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "loop", "aneurysm", "stub"}) {
    SCOPED_TRACE(name);
    const synth::Example example = synth::make_example(name);
    const CenterlineResult c = extract_centerline(repaired(example));
    const CenterlineGraph& truth = example.centerline;
    double sum = 0.0;
    int count = 0;
    for (const CenterlineNode& node : c.graph.nodes) {
      bool near_junction = false;
      for (const CenterlineNode& t : truth.nodes)
        near_junction |= t.type == NodeType::junction && (t.position - node.position).norm() < 2.0 * t.radius;
      if (near_junction || node.type == NodeType::vessel_end) continue;
      const auto [distance, radius] = distance_to_graph(truth, node.position);
      sum += distance / radius;
      ++count;
    }
    ASSERT_GT(count, 5);
    EXPECT_LT(sum / count, 0.05) << "mean distance to the true centerline, relative to the radius";
    double worst_junction = 0.0;
    for (const CenterlineNode& t : truth.nodes) {
      if (t.type != NodeType::junction && t.type != NodeType::blind_end) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (const CenterlineNode& node : c.graph.nodes)
        if (node.type == t.type) nearest = std::min(nearest, (node.position - t.position).norm());
      EXPECT_LT(nearest, 0.5 * t.radius) << "junction or blind end at " << t.position.transpose();
      worst_junction = std::max(worst_junction, nearest / t.radius);
    }
    std::printf("centerline %-14s mean distance %.4f r, worst junction or blind-end offset %.3f r\n", name, sum / count,
                worst_junction);
  }
}

TEST(Centerline, ContractingABranchMergesItsJunctionsOrDropsItsBlindEnd) {
  synth::ExampleOptions options;
  options.seed = 3;
  options.branches = 12;
  const RepairResult tree = repaired(synth::make_example("random", options));
  const CenterlineResult c = extract_centerline(tree);
  int inner = -1;
  for (int b = 0; b < static_cast<int>(c.branches.size()) && inner < 0; ++b)
    if (c.graph.nodes[c.branches[b].nodes.front()].type == NodeType::junction &&
        c.graph.nodes[c.branches[b].nodes.back()].type == NodeType::junction)
      inner = b;
  ASSERT_GE(inner, 0);
  const CenterlineResult merged = merge_junctions_along(c, tree, inner);
  EXPECT_EQ(merged.branches.size(), c.branches.size() - 1);
  EXPECT_EQ(node_count(merged.graph, NodeType::junction), node_count(c.graph, NodeType::junction) - 1);
  EXPECT_EQ(node_count(merged.graph, NodeType::vessel_end), node_count(c.graph, NodeType::vessel_end));
  for (int node : merged.graph.vertex_to_node) EXPECT_GE(node, 0);

  const RepairResult aneurysm = repaired(synth::make_example("aneurysm"));
  const CenterlineResult with_dome = extract_centerline(aneurysm);
  int stub = -1;
  for (int b = 0; b < static_cast<int>(with_dome.branches.size()); ++b)
    if (with_dome.graph.nodes[with_dome.branches[b].nodes.back()].type == NodeType::blind_end ||
        with_dome.graph.nodes[with_dome.branches[b].nodes.front()].type == NodeType::blind_end)
      stub = b;
  ASSERT_GE(stub, 0);
  const CenterlineResult without = merge_junctions_along(with_dome, aneurysm, stub);
  EXPECT_EQ(without.branches.size(), 1u);
  EXPECT_EQ(node_count(without.graph, NodeType::blind_end), 0);
  EXPECT_EQ(node_count(without.graph, NodeType::junction), 0);
  EXPECT_THROW((void)merge_junctions_along(without, aneurysm, 0), InternalError);
}

TEST(Centerline, ASideBranchHungFromAnotherBranchMakesAJunctionThere) {
  const RepairResult tree = repaired(synth::make_example("trifurcation"));
  const CenterlineResult c = extract_centerline(tree);
  ASSERT_EQ(node_count(c.graph, NodeType::junction), 1);
  ASSERT_EQ(c.branches.size(), 4u);  // every branch runs from the junction to a vessel end
  const int side = 1, host = 2;
  const auto& host_nodes = c.branches[host].nodes;
  ASSERT_GE(host_nodes.size(), 5u);
  const Vec3 opening = c.graph.nodes[host_nodes[host_nodes.size() / 2]].position;
  const CenterlineResult moved = reattach_branch(c, tree, side, host, opening);
  EXPECT_EQ(node_count(moved.graph, NodeType::junction), 2) << "the old 4-branch junction keeps three";
  EXPECT_EQ(moved.branches.size(), 5u) << "the host is split in two at the new junction";
  EXPECT_EQ(node_count(moved.graph, NodeType::vessel_end), 4);
  double nearest = std::numeric_limits<double>::infinity();
  for (const CenterlineNode& node : moved.graph.nodes)
    if (node.type == NodeType::junction) nearest = std::min(nearest, (node.position - opening).norm());
  EXPECT_LT(nearest, 0.5 * c.graph.nodes[host_nodes[host_nodes.size() / 2]].radius);
  for (int node : moved.graph.vertex_to_node) EXPECT_GE(node, 0);
  EXPECT_THROW((void)reattach_branch(c, tree, side, side, opening), InternalError);
}

TEST(Centerline, TheSkeletonDoesNotDependOnTheHeap) {
  // CGAL's contraction orders its edge collapses by the handles' addresses; before the
  // allocation-order arena, the same input gave another skeleton after other allocations.
  const RepairResult surface = repaired(synth::make_example("y"));
  const CenterlineResult first = extract_centerline(surface);
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    // Leave the heap fragmented: blocks of many sizes, every other one freed.
    std::vector<std::unique_ptr<char[]>> blocks;
    for (int k = 0; k < 20000; ++k)
      blocks.emplace_back(new char[static_cast<std::size_t>(16 + (k * 37 + round * 11) % 400)]);
    for (std::size_t k = 0; k < blocks.size(); k += 2) blocks[k].reset();
    const CenterlineResult again = extract_centerline(surface);
    ASSERT_EQ(again.graph.nodes.size(), first.graph.nodes.size());
    for (std::size_t n = 0; n < first.graph.nodes.size(); ++n)
      EXPECT_EQ(again.graph.nodes[n].position, first.graph.nodes[n].position) << "node " << n;
    EXPECT_EQ(again.graph.edges, first.graph.edges);
    EXPECT_EQ(again.graph.vertex_to_node, first.graph.vertex_to_node);
  }
}

TEST(Centerline, AClosedBlobIsNotTubular) {
  RepairResult blob;  // no vessel end at all
  blob.mesh = testing::open_cylinder();
  EXPECT_THROW((void)extract_centerline(blob), NotMeshableError);
}

}  // namespace
}  // namespace tubemesh
