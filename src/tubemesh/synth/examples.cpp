// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/synth/examples.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "tubemesh/core/error.h"
#include "tubemesh/synth/tube_tree.h"

namespace tubemesh::synth {

namespace {

using detail::TubeTree;

int add_key(TubeTree& tree, const Vec3& position, NodeType type) {
  tree.key_nodes.push_back({position, type});
  return static_cast<int>(tree.key_nodes.size()) - 1;
}

std::function<Vec3(double)> line(const Vec3& a, const Vec3& b) {
  return [a, b](double t) { return Vec3((1.0 - t) * a + t * b); };
}

// A straight child from `start` along `direction`, ending at a new vessel-end key node.
void add_straight_child(TubeTree& tree, int start, const Vec3& direction, double length, double r0, double r1) {
  const Vec3 a = tree.key_nodes[static_cast<std::size_t>(start)].position;
  const int end = add_key(tree, a + length * direction.normalized(), NodeType::vessel_end);
  tree.branches.push_back(
      detail::curve_branch(line(a, tree.key_nodes[static_cast<std::size_t>(end)].position), r0, r1, start, end));
}

// Parent tube along +z ending at the origin: the junction every n-furcation example grows from.
int add_parent(TubeTree& tree, double length) {
  const int inlet = add_key(tree, Vec3(0.0, 0.0, -length), NodeType::vessel_end);
  const int junction = add_key(tree, Vec3::Zero(), NodeType::junction);
  tree.branches.push_back(detail::curve_branch(line(Vec3(0.0, 0.0, -length), Vec3::Zero()), 1.0, 1.0, inlet, junction));
  return junction;
}

TubeTree cylinder() {
  TubeTree tree;
  const int a = add_key(tree, Vec3::Zero(), NodeType::vessel_end);
  const int b = add_key(tree, Vec3(0.0, 0.0, 10.0), NodeType::vessel_end);
  tree.branches.push_back(detail::curve_branch(line(Vec3::Zero(), Vec3(0.0, 0.0, 10.0)), 1.0, 1.0, a, b));
  return tree;
}

TubeTree bent() {
  // Straight leg up z, a quarter circle of radius 3 r, straight leg along x; slight taper.
  constexpr double leg1 = 5.0, bend = 3.0, leg2 = 5.0;
  const double arc = 0.5 * M_PI * bend;
  const double total = leg1 + arc + leg2;
  auto curve = [=](double t) -> Vec3 {
    const double s = t * total;
    if (s <= leg1) return {0.0, 0.0, s - leg1};
    if (s <= leg1 + arc) {
      const double phi = (s - leg1) / bend;
      return {bend * (1.0 - std::cos(phi)), 0.0, bend * std::sin(phi)};
    }
    return {bend + (s - leg1 - arc), 0.0, bend};
  };
  TubeTree tree;
  const int a = add_key(tree, curve(0.0), NodeType::vessel_end);
  const int b = add_key(tree, curve(1.0), NodeType::vessel_end);
  tree.branches.push_back(detail::curve_branch(curve, 1.0, 0.9, a, b));
  return tree;
}

TubeTree tortuous() {
  // Curvature radius stays above ~2 r, so the swept tube never folds; whole half-periods end both
  // sines at zero curvature, so the ends are straight where they are cut.
  auto curve = [](double t) -> Vec3 {
    const double x = 20.0 * t;
    return {x, 1.5 * std::sin(0.15 * M_PI * x), 1.0 * std::sin(0.2 * M_PI * x)};
  };
  TubeTree tree;
  const int a = add_key(tree, curve(0.0), NodeType::vessel_end);
  const int b = add_key(tree, curve(1.0), NodeType::vessel_end);
  tree.branches.push_back(detail::curve_branch(curve, 0.8, 0.7, a, b));
  return tree;
}

// Murray-optimal angle between the parent axis and a child of radius r1 whose sibling has r2.
double murray_angle(double r0, double r1, double r2) {
  return std::acos(
      std::clamp((std::pow(r0, 4) + std::pow(r1, 4) - std::pow(r2, 4)) / (2.0 * r0 * r0 * r1 * r1), -1.0, 1.0));
}

TubeTree y_bifurcation() {
  TubeTree tree;
  const int junction = add_parent(tree, 8.0);
  // Murray's law with a 0.7 split: r1^3 + r2^3 = 1.
  const double r1 = 1.0 / std::cbrt(1.0 + 0.343), r2 = 0.7 * r1;
  const double a1 = murray_angle(1.0, r1, r2), a2 = murray_angle(1.0, r2, r1);
  add_straight_child(tree, junction, Vec3(-std::sin(a1), 0.0, std::cos(a1)), 8.0, r1, r1);
  add_straight_child(tree, junction, Vec3(std::sin(a2), 0.0, std::cos(a2)), 7.0, r2, r2);
  return tree;
}

// One parent and len(weights) children spread evenly in azimuth, tilted by `tilt`.
TubeTree n_furcation(const std::vector<double>& weights, double tilt) {
  TubeTree tree;
  const int junction = add_parent(tree, 8.0);
  double cubes = 0.0;
  for (double w : weights) cubes += w * w * w;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double phi = 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(weights.size()) + 0.3;
    const Vec3 direction(std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), std::cos(tilt));
    const double r = weights[i] / std::cbrt(cubes);
    add_straight_child(tree, junction, direction, 7.0, r, r);
  }
  return tree;
}

TubeTree loop() {
  TubeTree tree;
  const Vec3 j1(0.0, 0.0, 0.0), j2(10.0, 0.0, 0.0);
  const int inlet = add_key(tree, Vec3(-7.0, 0.0, 0.0), NodeType::vessel_end);
  const int a = add_key(tree, j1, NodeType::junction);
  const int b = add_key(tree, j2, NodeType::junction);
  const int outlet = add_key(tree, Vec3(17.0, 0.0, 0.0), NodeType::vessel_end);
  tree.branches.push_back(detail::curve_branch(line(Vec3(-7.0, 0.0, 0.0), j1), 1.0, 1.0, inlet, a));
  auto upper = [](double t) { return Vec3(10.0 * t, 3.5 * std::sin(M_PI * t), 0.8 * std::sin(2.0 * M_PI * t)); };
  auto lower = [](double t) { return Vec3(10.0 * t, -2.8 * std::sin(M_PI * t), 0.6 * std::sin(M_PI * t)); };
  tree.branches.push_back(detail::curve_branch(upper, 0.8, 0.8, a, b));
  tree.branches.push_back(detail::curve_branch(lower, 0.65, 0.65, a, b));
  tree.branches.push_back(detail::curve_branch(line(j2, Vec3(17.0, 0.0, 0.0)), 1.0, 1.0, b, outlet));
  return tree;
}

TubeTree closed_stub() {
  // The y with its smaller child closed by the tube's own round end: a blind end at the centre of
  // the hemisphere, where the child's axis stops.
  TubeTree tree = y_bifurcation();
  tree.key_nodes.back().type = NodeType::blind_end;
  return tree;
}

TubeTree aneurysm() {
  // Straight tube with a sphere on its side; the true centerline has a stub from the axis to the
  // dome centre (a blind end), which is not part of the implicit surface.
  TubeTree tree;
  const int inlet = add_key(tree, Vec3(-8.0, 0.0, 0.0), NodeType::vessel_end);
  const int junction = add_key(tree, Vec3::Zero(), NodeType::junction);
  const int outlet = add_key(tree, Vec3(8.0, 0.0, 0.0), NodeType::vessel_end);
  const Vec3 dome(0.0, 0.0, 2.3);
  const int blind = add_key(tree, dome, NodeType::blind_end);
  tree.branches.push_back(detail::curve_branch(line(Vec3(-8.0, 0.0, 0.0), Vec3::Zero()), 1.0, 1.0, inlet, junction));
  tree.branches.push_back(detail::curve_branch(line(Vec3::Zero(), Vec3(8.0, 0.0, 0.0)), 1.0, 1.0, junction, outlet));
  tree.branches.push_back(detail::curve_branch(line(Vec3::Zero(), dome), 1.0, 1.5, junction, blind));
  tree.branches.back().in_surface = false;
  tree.branches[0].surface_group = tree.branches[1].surface_group = 0;  // one straight tube, no bulge at x = 0
  tree.spheres.push_back({dome, 1.5});
  return tree;
}

struct Entry {
  const char* description;
  std::function<TubeTree(const ExampleOptions&)> build;
  bool force_capped = false;
};

const std::map<std::string, Entry>& registry() {
  static const std::map<std::string, Entry> entries{
      {"cylinder", {"straight tube, radius 1, length 10", [](const ExampleOptions&) { return cylinder(); }}},
      {"bent", {"tube with a 90-degree bend of radius 3", [](const ExampleOptions&) { return bent(); }}},
      {"tortuous", {"wiggly 3-D tube", [](const ExampleOptions&) { return tortuous(); }}},
      {"y",
       {"bifurcation with unequal child radii (Murray's law)", [](const ExampleOptions&) { return y_bifurcation(); }}},
      {"trifurcation",
       {"one parent, three children at one point (4-branch junction)",
        [](const ExampleOptions&) {
          return n_furcation({1.0, 0.85, 0.7}, 0.7);
        }}},
      {"quadfurcation",
       {"one parent, four children at one point (5-branch junction)",
        [](const ExampleOptions&) {
          return n_furcation({1.0, 0.9, 0.8, 0.7}, 0.8);
        }}},
      {"pentafurcation",
       {"one parent, five children at one point (6-branch junction)",
        [](const ExampleOptions&) {
          return n_furcation({1.0, 0.9, 0.85, 0.8, 0.7}, 0.85);
        }}},
      {"loop",
       {"inlet, two branches rejoining at a second junction, outlet (1 loop)",
        [](const ExampleOptions&) { return loop(); }}},
      {"aneurysm",
       {"tube with a saccular side aneurysm (blind-end stub in the dome)",
        [](const ExampleOptions&) { return aneurysm(); }}},
      {"stub",
       {"the y with one child closed by a round end (a blind end)",
        [](const ExampleOptions&) { return closed_stub(); }}},
      {"capped", {"the y with flat end caps", [](const ExampleOptions&) { return y_bifurcation(); }, true}},
      {"random",
       {"random tree: --seed, --branches, --tortuosity, --max-furcation, --loops, --aneurysms; Murray radii, no "
        "self-contact",
        [](const ExampleOptions& o) { return detail::random_tree(o); }}},
  };
  return entries;
}

const Entry& find_entry(const std::string& name) {
  const auto& entries = registry();
  const auto it = entries.find(name);
  if (it != entries.end()) return it->second;
  std::string known;
  for (const std::string& n : example_names()) known += (known.empty() ? "" : ", ") + n;
  throw InvalidInputError("example", "unknown example '" + name + "'; known: " + known);
}

}  // namespace

std::vector<std::string> example_names() {
  return {"cylinder",       "bent", "tortuous", "y",    "trifurcation", "quadfurcation",
          "pentafurcation", "loop", "aneurysm", "stub", "capped",       "random"};
}

std::string example_description(const std::string& name) {
  return find_entry(name).description;
}

Example make_example(const std::string& name, const ExampleOptions& options) {
  const Entry& entry = find_entry(name);
  if (!(options.density > 0.05 && options.density <= 8.0))
    throw InvalidInputError("example", "density " + std::to_string(options.density) + " outside (0.05, 8]");
  ExampleOptions effective = options;
  effective.capped = options.capped || entry.force_capped;
  return detail::build_example(entry.build(effective), effective);
}

CenterlineGraph example_centerline(const std::string& name, const ExampleOptions& options) {
  return detail::true_centerline(find_entry(name).build(options));
}

}  // namespace tubemesh::synth
