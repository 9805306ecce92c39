// SPDX-License-Identifier: GPL-3.0-or-later
// Synthetic examples: surfaces must be valid segmentation-like meshes and the centerlines true.
#include <gtest/gtest.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "tubemesh/core/error.h"
#include "tubemesh/synth/examples.h"

namespace {

using namespace tubemesh;
using synth::Example;
using synth::ExampleOptions;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;

const Example& cached_example(const std::string& name, const ExampleOptions& o) {
  static std::map<std::string, Example> cache;
  const std::string key = name + "/" + std::to_string(o.capped) + "/" + std::to_string(o.seed) + "/" +
                          std::to_string(o.branches) + "/" + std::to_string(o.tortuosity) + "/" +
                          std::to_string(o.density) + "/" + std::to_string(o.max_furcation) + "/" +
                          std::to_string(o.loops) + "/" + std::to_string(o.aneurysms);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, synth::make_example(name, o)).first;
  return it->second;
}

Mesh to_cgal(const TriangleMesh& mesh) {
  Mesh out;
  for (const Vec3& p : mesh.points) out.add_vertex(Point(p.x(), p.y(), p.z()));
  for (const auto& t : mesh.triangles)
    out.add_face(Mesh::Vertex_index(t[0]), Mesh::Vertex_index(t[1]), Mesh::Vertex_index(t[2]));
  return out;
}

// Open loops closed by fans to their centroid: a closed surface for inside tests.
TriangleMesh closed_by_fans(const TriangleMesh& mesh) {
  TriangleMesh closed = mesh;
  for (const auto& loop : boundary_loops(mesh, triangle_adjacency(mesh))) {
    Vec3 centre = Vec3::Zero();
    for (int v : loop) centre += mesh.points[static_cast<std::size_t>(v)];
    closed.points.push_back(centre / static_cast<double>(loop.size()));
    const int c = static_cast<int>(closed.points.size()) - 1;
    for (std::size_t i = 0; i < loop.size(); ++i) closed.triangles.push_back({loop[(i + 1) % loop.size()], loop[i], c});
  }
  return closed;
}

std::vector<std::vector<int>> node_neighbours(const CenterlineGraph& g) {
  std::vector<std::vector<int>> n(g.nodes.size());
  for (const auto& [a, b] : g.edges) {
    n[static_cast<std::size_t>(a)].push_back(b);
    n[static_cast<std::size_t>(b)].push_back(a);
  }
  return n;
}

struct EndFrame {
  Vec3 centre;
  Vec3 normal;  // out of the tube
  double radius;
};

std::vector<EndFrame> vessel_end_frames(const CenterlineGraph& g) {
  const auto neighbours = node_neighbours(g);
  std::vector<EndFrame> frames;
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.nodes[i].type != NodeType::vessel_end) continue;
    const Vec3& c = g.nodes[i].position;
    frames.push_back(
        {c, (c - g.nodes[static_cast<std::size_t>(neighbours[i].front())].position).normalized(), g.nodes[i].radius});
  }
  return frames;
}

double min_triangle_angle_degrees(const TriangleMesh& mesh) {
  double smallest = 180.0;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Vec3& a = mesh.points[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      const Vec3 u = mesh.points[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])] - a;
      const Vec3 v = mesh.points[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 2) % 3)])] - a;
      smallest = std::min(smallest, std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI);
    }
  }
  return smallest;
}

// Vertices whose incident triangles do not form exactly one edge-connected fan, plus unused points.
// Corners are half-edges (the corner at their start vertex); corners of one vertex in triangles
// sharing an edge through it are joined; a manifold vertex ends with one group.
int non_manifold_vertices(const TriangleMesh& mesh, const TriangleAdjacency& adjacency) {
  std::vector<int> parent(adjacency.opposite.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    const int o = adjacency.opposite[static_cast<std::size_t>(h)];
    if (o >= 0) parent[static_cast<std::size_t>(find(h))] = find(TriangleAdjacency::next(o));
  }
  std::vector<std::set<int>> groups(mesh.points.size());
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h)
    groups[static_cast<std::size_t>(halfedge_vertices(mesh, h)[0])].insert(find(h));
  int bad = 0;
  for (const auto& g : groups) bad += g.size() == 1 ? 0 : 1;
  return bad;
}

// ---------------------------------------------------------------------------------------------
// Every example (and capped variants, and random trees): surface and centerline invariants.

struct Case {
  std::string name;
  ExampleOptions options;
};

std::string case_label(const ::testing::TestParamInfo<Case>& info) {
  std::string label = info.param.name + (info.param.options.capped ? "_capped" : "_open");
  const ExampleOptions& o = info.param.options;
  if (info.param.name == "random")
    label += "_b" + std::to_string(o.branches) + "_s" + std::to_string(o.seed) + "_f" +
             std::to_string(o.max_furcation) + "_l" + std::to_string(o.loops) + "_a" + std::to_string(o.aneurysms);
  return label;
}

/// A random tree's options with its features given (not chosen from the seed).
ExampleOptions featured(int branches, unsigned seed, int max_furcation, int loops, int aneurysms) {
  ExampleOptions o;
  o.branches = branches;
  o.seed = seed;
  o.max_furcation = max_furcation;
  o.loops = loops;
  o.aneurysms = aneurysms;
  return o;
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const std::string& name : synth::example_names()) {
    if (name == "random") continue;
    ExampleOptions o;
    cases.push_back({name, o});
    if (name == "capped") continue;  // capped whatever the option says
    o.capped = true;
    cases.push_back({name, o});
  }
  for (auto [branches, seed, capped] :
       {std::tuple{5, 1u, false}, {5, 2u, false}, {5, 3u, true}, {20, 1u, false}, {20, 2u, true}, {40, 1u, false}}) {
    ExampleOptions o;
    o.branches = branches;
    o.seed = seed;
    o.capped = capped;
    cases.push_back({"random", o});
  }
  // With 5-way junctions, loops and aneurysms of both kinds.
  for (auto [branches, seed, furcation, loops, aneurysms, capped] :
       {std::tuple{12, 1u, 5, 1, 1, false}, {14, 2u, 4, 1, 2, true}, {21, 4u, 5, 2, 2, false}}) {
    ExampleOptions o = featured(branches, seed, furcation, loops, aneurysms);
    o.capped = capped;
    cases.push_back({"random", o});
  }
  return cases;
}

class SynthExample : public ::testing::TestWithParam<Case> {
 protected:
  const Example& example() const { return cached_example(GetParam().name, GetParam().options); }
  bool capped() const { return GetParam().options.capped || GetParam().name == "capped"; }
};

TEST_P(SynthExample, SurfaceIsOneManifoldComponent) {
  const TriangleMesh& mesh = example().surface;
  const TriangleAdjacency adjacency = triangle_adjacency(mesh);
  std::vector<int> component;
  EXPECT_EQ(triangle_components(mesh, adjacency, component), 1);
  EXPECT_EQ(adjacency.non_manifold_edge_count, 0);
  EXPECT_EQ(non_manifold_vertices(mesh, adjacency), 0);
  EXPECT_GT(min_triangle_angle_degrees(mesh), 3.0) << "sliver triangles";
}

TEST_P(SynthExample, ConsistentlyOrientedOutward) {
  const TriangleMesh& mesh = example().surface;
  const TriangleAdjacency adjacency = triangle_adjacency(mesh);
  int inconsistent = 0;
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    const int o = adjacency.opposite[static_cast<std::size_t>(h)];
    if (o < 0) continue;
    const auto a = halfedge_vertices(mesh, h), b = halfedge_vertices(mesh, o);
    if (a[0] != b[1] || a[1] != b[0]) ++inconsistent;
  }
  EXPECT_EQ(inconsistent, 0);
  EXPECT_GT(enclosed_volume(mesh), 0.0);
}

TEST_P(SynthExample, NoSelfIntersections) {
  EXPECT_FALSE(CGAL::Polygon_mesh_processing::does_self_intersect(to_cgal(example().surface)));
}

TEST_P(SynthExample, BoundaryLoopsAreTheVesselEnds) {
  const Example& e = example();
  const auto loops = boundary_loops(e.surface, triangle_adjacency(e.surface));
  ASSERT_EQ(static_cast<int>(loops.size()), capped() ? 0 : e.vessel_ends);
  const auto frames = vessel_end_frames(e.centerline);
  ASSERT_EQ(static_cast<int>(frames.size()), e.vessel_ends);
  std::set<std::size_t> matched;
  for (const auto& loop : loops) {
    // Area centroid: the vertex mean is biased where the cut put vertices close together.
    Vec3 mean = Vec3::Zero();
    for (int v : loop) mean += e.surface.points[static_cast<std::size_t>(v)];
    mean /= static_cast<double>(loop.size());
    Vec3 centre = Vec3::Zero();
    double area = 0.0;
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Vec3& a = e.surface.points[static_cast<std::size_t>(loop[i])];
      const Vec3& b = e.surface.points[static_cast<std::size_t>(loop[(i + 1) % loop.size()])];
      const double w = (a - mean).cross(b - mean).norm();
      centre += w * (mean + a + b) / 3.0;
      area += w;
    }
    centre /= area;
    std::size_t f = 0;
    while (f < frames.size() && (frames[f].centre - centre).norm() > 0.02 * frames[f].radius) ++f;
    ASSERT_LT(f, frames.size()) << "loop at " << format_position(centre) << " is at no vessel end";
    matched.insert(f);
    double mean_radius = 0.0;
    for (int v : loop) {
      const Vec3 d = e.surface.points[static_cast<std::size_t>(v)] - frames[f].centre;
      EXPECT_NEAR(d.dot(frames[f].normal), 0.0, 1e-9) << "loop vertex off the cut plane";
      mean_radius += d.norm() / static_cast<double>(loop.size());
    }
    EXPECT_NEAR(mean_radius, frames[f].radius, 0.03 * frames[f].radius);
  }
  EXPECT_EQ(matched.size(), loops.size());
}

TEST_P(SynthExample, NothingBeyondTheCutsAndCapsArePlanarDiscs) {
  const Example& e = example();
  for (const EndFrame& end : vessel_end_frames(e.centerline)) {
    double cap_area = 0.0;
    for (const auto& t : e.surface.triangles) {
      bool near = true, on_plane = true;
      for (int v : t) {
        const Vec3 d = e.surface.points[static_cast<std::size_t>(v)] - end.centre;
        near = near && d.norm() < 3.0 * end.radius;
        on_plane = on_plane && std::abs(d.dot(end.normal)) < 1e-9;
        if (d.norm() < 3.0 * end.radius) {
          EXPECT_LT(d.dot(end.normal), 1e-9) << "surface beyond the cut";
        }
      }
      if (near && on_plane) {
        const Vec3 n =
            (e.surface.points[static_cast<std::size_t>(t[1])] - e.surface.points[static_cast<std::size_t>(t[0])])
                .cross(e.surface.points[static_cast<std::size_t>(t[2])] -
                       e.surface.points[static_cast<std::size_t>(t[0])]);
        EXPECT_GT(n.dot(end.normal), 0.0) << "cap triangle facing inward";
        cap_area += 0.5 * n.norm();
      }
    }
    // A cap is a disc of radius r (the polygon inscribed in the circle loses a little area).
    if (capped()) {
      EXPECT_NEAR(cap_area, M_PI * end.radius * end.radius, 0.04 * M_PI * end.radius * end.radius);
    } else {
      EXPECT_EQ(cap_area, 0.0);
    }
  }
}

TEST_P(SynthExample, CenterlineNodesLieInsideAtTheirRadius) {
  const Example& e = example();
  const Mesh closed = to_cgal(closed_by_fans(e.surface));
  const CGAL::Side_of_triangle_mesh<Mesh, Kernel> side(closed);
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_face_graph_triangle_primitive<Mesh>>>;
  const Mesh wall = to_cgal(e.surface);
  const Tree tree(faces(wall).first, faces(wall).second, wall);
  std::vector<Vec3> special;  // junctions, ends: the radius is not the wall distance near them
  for (const auto& n : e.centerline.nodes)
    if (n.type != NodeType::regular) special.push_back(n.position);
  int checked_radius = 0;
  for (const auto& node : e.centerline.nodes) {
    if (node.type == NodeType::vessel_end) continue;  // on the cut plane by construction
    const Point p(node.position.x(), node.position.y(), node.position.z());
    EXPECT_EQ(side(p), CGAL::ON_BOUNDED_SIDE) << "node at " << format_position(node.position) << " not inside";
    if (node.type != NodeType::regular) continue;
    bool far = true;
    for (const Vec3& s : special) far = far && (s - node.position).norm() > 2.5 * node.radius + 0.5;
    if (!far) continue;
    ++checked_radius;
    EXPECT_NEAR(std::sqrt(tree.squared_distance(p)), node.radius, 0.05 * node.radius)
        << "node at " << format_position(node.position);
  }
  EXPECT_GT(checked_radius, 0);
}

TEST_P(SynthExample, CenterlineIsAWellFormedBranchGraph) {
  const CenterlineGraph& g = example().centerline;
  ASSERT_EQ(g.edges.size(), g.edge_branch.size());
  EXPECT_TRUE(g.vertex_to_node.empty());
  const int branches = branch_count(g);
  std::set<int> ids(g.edge_branch.begin(), g.edge_branch.end());
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), branches - 1);
  const auto neighbours = node_neighbours(g);
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const std::size_t degree = neighbours[i].size();
    switch (g.nodes[i].type) {
      case NodeType::regular:
        EXPECT_EQ(degree, 2u);
        break;
      case NodeType::vessel_end:
      case NodeType::blind_end:
        EXPECT_EQ(degree, 1u);
        break;
      case NodeType::junction:
        EXPECT_GE(degree, 3u);
        break;
    }
    EXPECT_GT(g.nodes[i].radius, 0.0);
  }
  // Each branch: a chain of edges whose two end nodes are non-regular; spacing ~ r / 2.
  std::vector<std::vector<int>> node_count_of_branch(static_cast<std::size_t>(branches));
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    const auto& [a, b] = g.edges[k];
    const double r = std::min(g.nodes[static_cast<std::size_t>(a)].radius, g.nodes[static_cast<std::size_t>(b)].radius);
    EXPECT_LE((g.nodes[static_cast<std::size_t>(a)].position - g.nodes[static_cast<std::size_t>(b)].position).norm(),
              0.55 * r);
    for (int v : {a, b})
      if (g.nodes[static_cast<std::size_t>(v)].type != NodeType::regular)
        node_count_of_branch[static_cast<std::size_t>(g.edge_branch[k])].push_back(v);
  }
  for (const auto& ends : node_count_of_branch) EXPECT_EQ(ends.size(), 2u) << "a branch must have two end nodes";
  EXPECT_EQ(node_count(g, NodeType::vessel_end), example().vessel_ends);
  EXPECT_EQ(node_count(g, NodeType::blind_end), example().blind_ends);
}

TEST_P(SynthExample, TrianglesAreIrregularAndSizedByRadius) {
  const Example& e = example();
  const TriangleMesh& mesh = e.surface;
  std::map<int, int> valence_histogram;
  std::vector<int> valence(mesh.points.size(), 0);
  const TriangleAdjacency adjacency = triangle_adjacency(mesh);
  for (std::size_t h = 0; h < adjacency.opposite.size(); ++h)
    ++valence[static_cast<std::size_t>(halfedge_vertices(mesh, static_cast<int>(h))[0])];
  for (int v : valence) ++valence_histogram[v];
  EXPECT_GE(valence_histogram.size(), 4u);
  EXPECT_LT(valence_histogram[6], static_cast<int>(0.7 * static_cast<double>(mesh.points.size())));
  // Edge length over the radius of the nearest centerline node: ~0.3, spread like a segmentation mesh.
  std::vector<double> ratio;
  for (std::size_t h = 0; h < adjacency.opposite.size(); h += 7) {
    const auto [a, b] = halfedge_vertices(mesh, static_cast<int>(h));
    const Vec3 mid = 0.5 * (mesh.points[static_cast<std::size_t>(a)] + mesh.points[static_cast<std::size_t>(b)]);
    double best = std::numeric_limits<double>::infinity(), radius = 1.0;
    for (const auto& n : e.centerline.nodes) {
      const double d = (n.position - mid).norm();
      if (d < best) best = d, radius = n.radius;
    }
    ratio.push_back((mesh.points[static_cast<std::size_t>(a)] - mesh.points[static_cast<std::size_t>(b)]).norm() /
                    radius);
  }
  const double mean = std::accumulate(ratio.begin(), ratio.end(), 0.0) / static_cast<double>(ratio.size());
  double variance = 0.0;
  for (double x : ratio) variance += (x - mean) * (x - mean) / static_cast<double>(ratio.size());
  EXPECT_GT(mean, 0.2);
  EXPECT_LT(mean, 0.45);
  EXPECT_GT(std::sqrt(variance) / mean, 0.12) << "edge lengths too uniform for a segmentation-like mesh";
}

INSTANTIATE_TEST_SUITE_P(SynthAll, SynthExample, ::testing::ValuesIn(all_cases()), case_label);

// ---------------------------------------------------------------------------------------------
// Per-example topology of the true centerline.

struct Expected {
  int branches, junctions, vessel_ends, blind_ends, loops, max_junction_degree;
};

TEST(SynthCenterline, CountsPerExample) {
  const std::map<std::string, Expected> expected{{"cylinder", {1, 0, 2, 0, 0, 0}},
                                                 {"bent", {1, 0, 2, 0, 0, 0}},
                                                 {"tortuous", {1, 0, 2, 0, 0, 0}},
                                                 {"y", {3, 1, 3, 0, 0, 3}},
                                                 {"trifurcation", {4, 1, 4, 0, 0, 4}},
                                                 {"quadfurcation", {5, 1, 5, 0, 0, 5}},
                                                 {"pentafurcation", {6, 1, 6, 0, 0, 6}},
                                                 {"loop", {4, 2, 2, 0, 1, 3}},
                                                 {"aneurysm", {3, 1, 2, 1, 0, 3}},
                                                 {"capped", {3, 1, 3, 0, 0, 3}},
                                                 {"stub", {3, 1, 2, 1, 0, 3}}};
  for (const auto& [name, x] : expected) {
    SCOPED_TRACE(name);
    const Example& e = cached_example(name, {});
    const CenterlineGraph& g = e.centerline;
    EXPECT_EQ(branch_count(g), x.branches);
    EXPECT_EQ(node_count(g, NodeType::junction), x.junctions);
    EXPECT_EQ(node_count(g, NodeType::vessel_end), x.vessel_ends);
    EXPECT_EQ(e.vessel_ends, x.vessel_ends);
    EXPECT_EQ(node_count(g, NodeType::blind_end), x.blind_ends);
    EXPECT_EQ(e.blind_ends, x.blind_ends);
    EXPECT_EQ(loop_count(g), x.loops);
    std::size_t degree = 0;
    const auto neighbours = node_neighbours(g);
    for (std::size_t i = 0; i < g.nodes.size(); ++i)
      if (g.nodes[i].type == NodeType::junction) degree = std::max(degree, neighbours[i].size());
    EXPECT_EQ(static_cast<int>(degree), x.max_junction_degree);
  }
}

TEST(SynthCenterline, YChildRadiiAreUnequalAndFollowMurray) {
  const CenterlineGraph& g = cached_example("y", {}).centerline;
  const auto neighbours = node_neighbours(g);
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.nodes[i].type != NodeType::junction) continue;
    std::vector<double> r;
    for (int n : neighbours[i]) r.push_back(g.nodes[static_cast<std::size_t>(n)].radius);
    std::sort(r.begin(), r.end());
    EXPECT_NEAR(std::pow(r[2], 3), std::pow(r[0], 3) + std::pow(r[1], 3), 1e-6);
    EXPECT_LT(r[0], 0.9 * r[1]);
  }
}

TEST(SynthCenterline, AneurysmTubeIsRoundOppositeTheDome) {
  // The tube is split into two branches at the stub; they must not blend into a bulge there.
  const Example& e = cached_example("aneurysm", {});
  int checked = 0;
  for (const Vec3& p : e.surface.points) {
    if (p.z() > -0.5 || std::abs(p.x()) > 1.5) continue;
    ++checked;
    EXPECT_NEAR(p.tail<2>().norm(), 1.0, 0.01) << format_position(p);
  }
  EXPECT_GT(checked, 20);
}

TEST(SynthCenterline, CylinderIsStraightWithItsLength) {
  const CenterlineGraph& g = cached_example("cylinder", {}).centerline;
  double length = 0.0;
  for (const auto& [a, b] : g.edges)
    length += (g.nodes[static_cast<std::size_t>(a)].position - g.nodes[static_cast<std::size_t>(b)].position).norm();
  EXPECT_NEAR(length, 10.0, 1e-9);
  for (const auto& n : g.nodes) EXPECT_NEAR(n.position.head<2>().norm(), 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Random trees.

struct RandomTreeFacts {
  int degree4_junctions = 0;
  int other_bad_junctions = 0;
  double worst_murray_error = 0.0;
  double most_unequal_split = 1.0;  // smallest child-radius ratio seen
};

RandomTreeFacts random_tree_facts(const CenterlineGraph& g) {
  RandomTreeFacts facts;
  const auto neighbours = node_neighbours(g);
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.nodes[i].type != NodeType::junction) continue;
    std::vector<double> r;
    for (int n : neighbours[i]) r.push_back(g.nodes[static_cast<std::size_t>(n)].radius);
    std::sort(r.rbegin(), r.rend());
    if (r.size() == 4)
      ++facts.degree4_junctions;
    else if (r.size() != 3)
      ++facts.other_bad_junctions;
    double children = 0.0;
    for (std::size_t k = 1; k < r.size(); ++k) children += std::pow(r[k], 3);
    facts.worst_murray_error =
        std::max(facts.worst_murray_error, std::abs(std::pow(r[0], 3) - children) / std::pow(r[0], 3));
    facts.most_unequal_split = std::min(facts.most_unequal_split, r.back() / r[1]);
  }
  return facts;
}

TEST(SynthRandom, ExactBranchCountMurrayRadiiAndTreeTopology) {
  for (int branches : {5, 8, 20, 40}) {
    SCOPED_TRACE(branches);
    ExampleOptions o;
    o.branches = branches;
    const Example& e = cached_example("random", o);
    const CenterlineGraph& g = e.centerline;
    EXPECT_EQ(branch_count(g), branches);
    EXPECT_EQ(loop_count(g), 0);
    const int junctions = node_count(g, NodeType::junction);
    EXPECT_EQ(e.vessel_ends, branches + 1 - junctions);
    EXPECT_EQ(e.blind_ends, 0);
    const RandomTreeFacts facts = random_tree_facts(g);
    EXPECT_EQ(facts.degree4_junctions, branches % 2 == 0 ? 1 : 0) << "an even count needs one trifurcation";
    EXPECT_EQ(facts.other_bad_junctions, 0);
    EXPECT_LT(facts.worst_murray_error, 1e-9);
    EXPECT_LT(facts.most_unequal_split, 0.9);
  }
}

TEST(SynthRandom, NonAdjacentBranchesKeepTheirDistance) {
  for (auto [branches, seed] : {std::pair{20, 1u}, {40, 1u}, {20, 2u}}) {
    ExampleOptions o;
    o.branches = branches;
    o.seed = seed;
    const CenterlineGraph& g = cached_example("random", o).centerline;
    // Nodes per branch, and the key (non-regular) nodes each branch touches.
    const int count = branch_count(g);
    std::vector<std::vector<int>> nodes(static_cast<std::size_t>(count));
    std::vector<std::set<int>> keys(static_cast<std::size_t>(count));
    for (std::size_t k = 0; k < g.edges.size(); ++k) {
      for (int v : g.edges[k]) {
        nodes[static_cast<std::size_t>(g.edge_branch[k])].push_back(v);
        if (g.nodes[static_cast<std::size_t>(v)].type != NodeType::regular)
          keys[static_cast<std::size_t>(g.edge_branch[k])].insert(v);
      }
    }
    double worst = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      for (int j = i + 1; j < count; ++j) {
        std::vector<int> shared;
        std::set_intersection(keys[static_cast<std::size_t>(i)].begin(), keys[static_cast<std::size_t>(i)].end(),
                              keys[static_cast<std::size_t>(j)].begin(), keys[static_cast<std::size_t>(j)].end(),
                              std::back_inserter(shared));
        if (!shared.empty()) continue;
        for (int a : nodes[static_cast<std::size_t>(i)])
          for (int b : nodes[static_cast<std::size_t>(j)]) {
            const auto& na = g.nodes[static_cast<std::size_t>(a)];
            const auto& nb = g.nodes[static_cast<std::size_t>(b)];
            worst = std::min(worst, (na.position - nb.position).norm() / (na.radius + nb.radius));
          }
      }
    }
    EXPECT_GT(worst, 1.5 * 0.95) << branches << " branches, seed " << seed;
  }
}

TEST(SynthRandom, ReproducibleForEqualSeedsDifferentOtherwise) {
  ExampleOptions o;
  o.branches = 7;
  o.seed = 11;
  const Example a = synth::make_example("random", o);
  const Example b = synth::make_example("random", o);
  EXPECT_EQ(a.surface.points, b.surface.points);
  EXPECT_EQ(a.surface.triangles, b.surface.triangles);
  ASSERT_EQ(a.centerline.nodes.size(), b.centerline.nodes.size());
  for (std::size_t i = 0; i < a.centerline.nodes.size(); ++i)
    EXPECT_EQ(a.centerline.nodes[i].position, b.centerline.nodes[i].position);
  o.seed = 12;
  const Example c = synth::make_example("random", o);
  EXPECT_EQ(branch_count(c.centerline), 7);
  EXPECT_NE(c.centerline.nodes.back().position, a.centerline.nodes.back().position);
}

TEST(SynthRandom, TortuosityBendsBranches) {
  auto max_deviation = [](const CenterlineGraph& g) {
    // Largest distance of a node from the chord of its branch, over the branch radius.
    std::map<int, std::vector<int>> chain;
    for (std::size_t k = 0; k < g.edges.size(); ++k)
      for (int v : g.edges[k]) chain[g.edge_branch[k]].push_back(v);
    double worst = 0.0;
    for (const auto& [branch, ids] : chain) {
      std::vector<Vec3> ends;
      for (int v : ids)
        if (g.nodes[static_cast<std::size_t>(v)].type != NodeType::regular)
          ends.push_back(g.nodes[static_cast<std::size_t>(v)].position);
      const Vec3 axis = (ends[1] - ends[0]).normalized();
      for (int v : ids) {
        const Vec3 d = g.nodes[static_cast<std::size_t>(v)].position - ends[0];
        worst = std::max(worst, (d - d.dot(axis) * axis).norm() / g.nodes[static_cast<std::size_t>(v)].radius);
      }
    }
    return worst;
  };
  ExampleOptions o;
  o.branches = 5;
  o.tortuosity = 0.0;
  EXPECT_LT(max_deviation(cached_example("random", o).centerline), 1e-9);
  o.tortuosity = 0.8;
  EXPECT_GT(max_deviation(cached_example("random", o).centerline), 0.3);
}

TEST(SynthRandom, SixtyBranchesStayModerate) {
  ExampleOptions o;
  o.branches = 60;
  o.seed = 5;
  const Example& e = cached_example("random", o);
  EXPECT_EQ(branch_count(e.centerline), 60);
  EXPECT_EQ(static_cast<int>(boundary_loops(e.surface, triangle_adjacency(e.surface)).size()), e.vessel_ends);
  o.branches = 40;
  o.seed = 1;
  EXPECT_LT(cached_example("random", o).surface.triangles.size(), 60000u);
}

// Junction valence (branches meeting there) -> junctions of that valence.
std::map<std::size_t, int> junction_valences(const CenterlineGraph& g) {
  std::map<std::size_t, int> valences;
  const auto neighbours = node_neighbours(g);
  for (std::size_t i = 0; i < g.nodes.size(); ++i)
    if (g.nodes[i].type == NodeType::junction) ++valences[neighbours[i].size()];
  return valences;
}

// Genus of the surface with its open ends closed: V - E + F = 2 - 2 g.
int genus(const TriangleMesh& open) {
  const TriangleMesh mesh = closed_by_fans(open);
  std::set<std::pair<int, int>> edges;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(t[static_cast<std::size_t>(k)], t[(k + 1) % 3]));
  const auto euler = static_cast<long>(mesh.points.size()) - static_cast<long>(edges.size()) +
                     static_cast<long>(mesh.triangles.size());
  return static_cast<int>((2 - euler) / 2);
}

TEST(SynthRandom, MaxFurcationIsTheLargestJunction) {
  for (int furcation : {3, 4, 5}) {
    for (unsigned seed = 1; seed <= 6; ++seed) {
      SCOPED_TRACE("max_furcation " + std::to_string(furcation) + ", seed " + std::to_string(seed));
      const CenterlineGraph g = synth::example_centerline("random", featured(16, seed, furcation, 0, 0));
      EXPECT_EQ(branch_count(g), 16);
      EXPECT_EQ(loop_count(g), 0);
      EXPECT_EQ(node_count(g, NodeType::blind_end), 0);
      const auto valences = junction_valences(g);
      // A split into k children is a junction of valence k + 1.
      EXPECT_EQ(valences.rbegin()->first, static_cast<std::size_t>(furcation + 1));
      EXPECT_EQ(valences.begin()->first, 3u);
      EXPECT_LT(random_tree_facts(g).worst_murray_error, 1e-9) << "Murray's law at every junction";
    }
  }
}

TEST(SynthRandom, LoopsAreCyclesOfTheCenterlineAndHandlesOfTheSurface) {
  for (int loops : {1, 2, 4}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      SCOPED_TRACE(std::to_string(loops) + " loops, seed " + std::to_string(seed));
      const CenterlineGraph g = synth::example_centerline("random", featured(17, seed, 3, loops, 0));
      EXPECT_EQ(branch_count(g), 17);
      EXPECT_EQ(loop_count(g), loops);
      EXPECT_EQ(node_count(g, NodeType::blind_end), 0);
      // The joined tips leave no node behind.
      for (const auto& neighbours : node_neighbours(g)) EXPECT_FALSE(neighbours.empty());
    }
  }
  const Example& one = cached_example("random", featured(12, 1, 3, 1, 0));
  EXPECT_EQ(loop_count(one.centerline), 1);
  EXPECT_EQ(genus(one.surface), 1);
  const Example& two = cached_example("random", featured(21, 4, 5, 2, 2));
  EXPECT_EQ(loop_count(two.centerline), 2);
  EXPECT_EQ(genus(two.surface), 2);
}

TEST(SynthRandom, AneurysmsAreSphericalDomesAtTheEndOfAStub) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const CenterlineGraph g = synth::example_centerline("random", featured(13, seed, 3, 0, 3));
    EXPECT_EQ(branch_count(g), 13);
    EXPECT_EQ(node_count(g, NodeType::blind_end), 3);
    EXPECT_EQ(loop_count(g), 0);
  }
  // On the surface: most points near a dome centre lie on the sphere of the blind end's radius.
  for (const ExampleOptions& o : {featured(12, 1, 5, 1, 1), featured(21, 4, 5, 2, 2)}) {
    const Example& e = cached_example("random", o);
    ASSERT_EQ(e.blind_ends, o.aneurysms);
    for (const auto& node : e.centerline.nodes) {
      if (node.type != NodeType::blind_end) continue;
      int near = 0, on_sphere = 0;
      for (const Vec3& p : e.surface.points) {
        const double d = (p - node.position).norm();
        if (d > 1.25 * node.radius) continue;
        ++near;
        if (std::abs(d - node.radius) < 0.03 * node.radius) ++on_sphere;
      }
      EXPECT_GT(near, 100) << "dome at " << format_position(node.position);
      EXPECT_GT(on_sphere, 0.7 * near) << "dome at " << format_position(node.position);
    }
  }
}

TEST(SynthRandom, FeaturesKeepTheirDistance) {
  // Nodes of branches that share no key node, stubs aside, as for the plain trees; the dome
  // centres from every node not on a branch at the stub's junction.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const CenterlineGraph g = synth::example_centerline("random", featured(30, seed, 5, 2, 2));
    const int count = branch_count(g);
    std::vector<std::vector<int>> nodes(static_cast<std::size_t>(count));
    std::vector<std::set<int>> keys(static_cast<std::size_t>(count));
    for (std::size_t k = 0; k < g.edges.size(); ++k)
      for (int v : g.edges[k]) {
        nodes[static_cast<std::size_t>(g.edge_branch[k])].push_back(v);
        if (g.nodes[static_cast<std::size_t>(v)].type != NodeType::regular)
          keys[static_cast<std::size_t>(g.edge_branch[k])].insert(v);
      }
    auto is_stub = [&](int b) {
      for (int v : keys[static_cast<std::size_t>(b)])
        if (g.nodes[static_cast<std::size_t>(v)].type == NodeType::blind_end) return true;
      return false;
    };
    auto share = [&](int i, int j) {
      for (int v : keys[static_cast<std::size_t>(i)])
        if (keys[static_cast<std::size_t>(j)].count(v) > 0) return true;
      return false;
    };
    double tubes = std::numeric_limits<double>::infinity(), domes = tubes;
    for (int i = 0; i < count; ++i)
      for (int j = 0; j < count; ++j) {
        if (i == j || share(i, j)) continue;
        for (int a : nodes[static_cast<std::size_t>(i)])
          for (int b : nodes[static_cast<std::size_t>(j)]) {
            const auto& na = g.nodes[static_cast<std::size_t>(a)];
            const auto& nb = g.nodes[static_cast<std::size_t>(b)];
            const double ratio = (na.position - nb.position).norm() / (na.radius + nb.radius);
            if (!is_stub(i) && !is_stub(j)) tubes = std::min(tubes, ratio);
            if (is_stub(i) && na.type == NodeType::blind_end && !is_stub(j)) domes = std::min(domes, ratio);
          }
      }
    EXPECT_GT(tubes, 1.5 * 0.95) << "seed " << seed;
    EXPECT_GT(domes, 1.5 * 0.95) << "seed " << seed;
    EXPECT_TRUE(std::isfinite(domes)) << "no dome checked";
  }
}

TEST(SynthRandom, SeededFeaturesAreFixedBySeedAndVary) {
  ExampleOptions o;
  o.branches = 28;
  o.seed = 2;
  // Pinned: the command line's `random --seed 2 --branches 28` must stay this tree everywhere.
  const ExampleOptions a = synth::with_seeded_features(o);
  EXPECT_EQ(a.max_furcation, 3);
  EXPECT_EQ(a.loops, 0);
  EXPECT_EQ(a.aneurysms, 1);
  EXPECT_EQ(a.branches, 28);
  EXPECT_EQ(a.tortuosity, o.tortuosity);
  std::set<int> furcations, loops, aneurysms;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    o.seed = seed;
    o.branches = 5;  // room for one feature only
    const ExampleOptions small = synth::with_seeded_features(o);
    EXPECT_LE(small.loops + small.aneurysms, 1);
    o.branches = 40;
    const ExampleOptions b = synth::with_seeded_features(o);
    furcations.insert(b.max_furcation);
    loops.insert(b.loops);
    aneurysms.insert(b.aneurysms);
  }
  EXPECT_EQ(furcations, (std::set<int>{3, 4, 5}));
  EXPECT_EQ(loops, (std::set<int>{0, 1, 2}));
  EXPECT_EQ(aneurysms, (std::set<int>{0, 1, 2}));
  // The same options give the same surface, point for point.
  const ExampleOptions f = featured(12, 1, 5, 1, 1);
  const Example first = synth::make_example("random", f);
  const Example& again = cached_example("random", f);
  EXPECT_EQ(first.surface.points, again.surface.points);
  EXPECT_EQ(first.surface.triangles, again.surface.triangles);
  const CenterlineGraph other = synth::example_centerline("random", featured(12, 2, 5, 1, 1));
  EXPECT_NE(other.nodes.back().position, first.centerline.nodes.back().position);
}

// ---------------------------------------------------------------------------------------------
// Options and errors.

TEST(SynthOptions, NamesAndDescriptions) {
  const auto names = synth::example_names();
  EXPECT_EQ(names.size(), 12u);
  for (const char* name : {"cylinder", "bent", "tortuous", "y", "trifurcation", "quadfurcation", "pentafurcation",
                           "loop", "aneurysm", "stub", "capped", "random"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    EXPECT_FALSE(synth::example_description(name).empty());
  }
}

TEST(SynthOptions, UnknownNameAndImpossibleOptionsThrow) {
  try {
    (void)synth::make_example("nope");
    FAIL() << "no exception";
  } catch (const InvalidInputError& error) {
    EXPECT_EQ(error.stage(), "example");
    EXPECT_NE(std::string(error.what()).find("unknown example 'nope'"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("cylinder"), std::string::npos) << "should list the known names";
  }
  EXPECT_THROW((void)synth::example_description("nope"), InvalidInputError);
  ExampleOptions o;
  o.branches = 2;
  EXPECT_THROW((void)synth::make_example("random", o), InvalidInputError);
  o.branches = 5;
  o.tortuosity = -1.0;
  EXPECT_THROW((void)synth::make_example("random", o), InvalidInputError);
  o.tortuosity = 0.3;
  o.density = 0.0;
  EXPECT_THROW((void)synth::make_example("cylinder", o), InvalidInputError);
  auto refused = [](const ExampleOptions& options, const std::string& expected) {
    try {
      (void)synth::example_centerline("random", options);
      ADD_FAILURE() << "no exception, expected " << expected;
    } catch (const InvalidInputError& error) {
      EXPECT_EQ(error.stage(), "example");
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  };
  refused(featured(12, 1, 2, 0, 0), "max_furcation (children at a junction) 2 outside 3 to 5");
  refused(featured(12, 1, 6, 0, 0), "max_furcation (children at a junction) 6 outside 3 to 5");
  refused(featured(40, 1, 3, 5, 0), "loops 5 outside 0 to 4");
  refused(featured(40, 1, 3, -1, 0), "loops -1 outside 0 to 4");
  refused(featured(40, 1, 3, 0, 5), "aneurysms 5 outside 0 to 4");
  refused(featured(8, 1, 3, 1, 1), "1 loop(s) and 1 aneurysm(s) need at least 9 branches, not 8");
  refused(featured(1, 1, 3, 0, 1), "need at least 5 branches, not 1");
  EXPECT_EQ(branch_count(synth::example_centerline("random", featured(9, 1, 3, 1, 1))), 9);
  EXPECT_EQ(branch_count(synth::example_centerline("random", featured(5, 1, 3, 0, 1))), 5);
  EXPECT_EQ(branch_count(synth::example_centerline("random", featured(5, 1, 3, 1, 0))), 5);
}

TEST(SynthOptions, DensityScalesTriangleCount) {
  ExampleOptions o;
  const auto coarse = cached_example("cylinder", o).surface.triangles.size();
  o.density = 2.0;
  const auto fine = cached_example("cylinder", o).surface.triangles.size();
  const double ratio = static_cast<double>(fine) / static_cast<double>(coarse);
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.0);
}

TEST(SynthOptions, YHasModerateSize) {
  const auto n = cached_example("y", {}).surface.triangles.size();
  EXPECT_GT(n, 3000u);
  EXPECT_LT(n, 10000u);
}

}  // namespace
