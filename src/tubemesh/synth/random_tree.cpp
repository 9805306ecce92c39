// SPDX-License-Identifier: GPL-3.0-or-later
// Random vessel trees: grown tip by tip, radii by Murray's law, candidates that come too close to
// a non-adjacent branch are regrown.  Features on request: splits into up to five children;
// saccular aneurysms placed while growing (a sphere over a bifurcation or on the side of a new
// branch, with a centerline-only stub from the axis to its centre, as in the `aneurysm` example);
// loops closed once the tree is grown (a branch joining two tips).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <tuple>

#include "tubemesh/core/error.h"
#include "tubemesh/synth/tube_tree.h"

namespace tubemesh::synth {

namespace {

constexpr double kClearance = 1.5;  // centerlines of non-adjacent shapes stay this x (r_i + r_j) apart
constexpr double kExtension = 1.5;  // as in the implicit field: open ends continue 1.5 r
constexpr int kAttemptsPerTip = 12;
constexpr int kRestarts = 16;
constexpr int kFeatureBranches = 4;  // branches a tree needs per loop or aneurysm (see random_tree)
constexpr double kMinBend = 2.0;     // loop connectors bend no tighter than 2 r (the `tortuous` example)
constexpr double kEndZone = 4.5;     // end_cut works within 4 r of a vessel end: features stay outside
constexpr double kNeck = 0.85;       // dome centre at r + 0.85 R from the axis (the `aneurysm` example: 2.3)

// mt19937 is specified exactly by the standard, the library distributions are not: scale by hand
// so a seed gives the same tree everywhere.
class Random {
 public:
  explicit Random(unsigned seed) : engine_(seed) {}
  double uniform(double a, double b) { return a + (b - a) * (static_cast<double>(engine_()) / 4294967296.0); }
  int index(int n) { return std::min(n - 1, static_cast<int>(uniform(0.0, n))); }

 private:
  std::mt19937 engine_;
};

}  // namespace

namespace detail {

namespace {

Vec3 perpendicular(const Vec3& d, double angle) {
  const Vec3 helper = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = d.cross(helper).normalized();
  return std::cos(angle) * u + std::sin(angle) * d.cross(u);
}

// A point of a branch (with its end extensions) for the clearance test.
struct Probe {
  Vec3 position;
  double radius;
};

std::vector<Probe> probes(const TubeBranch& branch, bool extend_from, bool extend_to) {
  std::vector<Probe> out;
  auto extend = [&](const Vec3& p, const Vec3& t, double r) {
    for (int i = 1; i <= 6; ++i) out.push_back({p + (kExtension * r * i / 6.0) * t, r});
  };
  for (std::size_t i = 0; i < branch.points.size(); ++i) out.push_back({branch.points[i], branch.radii[i]});
  if (extend_from) extend(branch.points.front(), end_tangent(branch, branch.from), branch.radii.front());
  if (extend_to) extend(branch.points.back(), end_tangent(branch, branch.to), branch.radii.back());
  return out;
}

// The shapes around a candidate: probes of each one, and whether it meets the candidate.
struct Scene {
  std::vector<std::vector<Probe>> shapes;
  std::vector<bool> adjacent;
};

// A sphere keeps clearance: shapes meeting it at `anchor` never come nearer its centre than the
// anchor does and, beyond `near` of the anchor, keep the full clearance; the others keep it everywhere.
bool sphere_clear(const Sphere& sphere, const Vec3& anchor, double near, const Scene& scene) {
  const double neck = (anchor - sphere.centre).norm();
  for (std::size_t o = 0; o < scene.shapes.size(); ++o) {
    for (const Probe& q : scene.shapes[o]) {
      const double d = (q.position - sphere.centre).norm();
      if (scene.adjacent[o] && d < 0.95 * neck) return false;
      if (scene.adjacent[o] && (q.position - anchor).norm() < near) continue;
      if (d < kClearance * (sphere.radius + q.radius)) return false;
    }
  }
  return true;
}

// A vessel end: its node and radius.
struct EndZone {
  Vec3 centre;
  double radius;
};

// No surface of a feature (a sphere, or a tube point of radius `radius`) within kEndZone radii of an end.
bool clear_of_ends(const Vec3& centre, double radius, const std::vector<EndZone>& ends) {
  return std::all_of(ends.begin(), ends.end(), [&](const EndZone& end) {
    return (centre - end.centre).norm() - radius >= kEndZone * end.radius;
  });
}

// Local bend radius over the branch radius, smallest along the polyline.
double tightest_bend(const std::vector<Vec3>& points, const std::vector<double>& radii) {
  double tightest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    const Vec3 a = points[i] - points[i - 1], b = points[i + 1] - points[i];
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
    if (angle > 0.0) tightest = std::min(tightest, 0.5 * (a.norm() + b.norm()) / angle / radii[i]);
  }
  return tightest;
}

enum class Dome { none, junction, side };

// One split: `children` new branches at a tip, and maybe an aneurysm: over the junction (adds its
// stub) or on the side of one child (adds the stub and the child's second half).
struct SplitPlan {
  int children = 2;
  Dome dome = Dome::none;
  [[nodiscard]] int added() const { return children + (dome == Dome::junction ? 1 : dome == Dome::side ? 2 : 0); }
};

// Features still to place while growing.
struct Pending {
  int junction_domes = 0;
  int side_domes = 0;
  bool big = false;  // a split into max_furcation children
  [[nodiscard]] int branches(int big_children) const {
    return 3 * junction_domes + 4 * side_domes + (big ? big_children : 0);
  }
  void placed(const SplitPlan& plan, int big_children) {
    if (plan.dome == Dome::junction) --junction_domes;
    if (plan.dome == Dome::side) --side_domes;
    if (plan.children == big_children) big = false;
  }
};

class TreeGrower {
 public:
  TreeGrower(const ExampleOptions& options, unsigned seed) : options_(options), random_(seed) {}
  bool grow();
  TubeTree tree;

 private:
  [[nodiscard]] std::vector<double> child_radii(double parent, int count);
  [[nodiscard]] std::vector<Vec3> child_directions(const Vec3& d, double parent, const std::vector<double>& radii,
                                                   double& azimuth);
  [[nodiscard]] TubeBranch wiggly_branch(const Vec3& start, const Vec3& direction, double length, double radius);
  [[nodiscard]] Scene scene(const std::vector<TubeBranch>& children, int parent) const;
  [[nodiscard]] bool clear(const std::vector<TubeBranch>& children, int parent) const;
  [[nodiscard]] std::vector<EndZone> vessel_ends(const std::vector<TubeBranch>& children, int except) const;
  void plan_features(int target);
  [[nodiscard]] SplitPlan plan_split(int remaining);
  [[nodiscard]] std::optional<Sphere> junction_dome(const std::vector<TubeBranch>& children, int parent,
                                                    double azimuth);
  [[nodiscard]] std::optional<std::pair<std::size_t, Sphere>> side_dome(const std::vector<TubeBranch>& children,
                                                                        int parent, int host);
  void add_stub(int key, const Sphere& dome, double radius);
  bool try_split(int parent, const SplitPlan& plan);
  int pick_tip();
  [[nodiscard]] bool loop_clear(const TubeBranch& connector, int a, int b) const;
  bool close_loop();
  void join(int a, int b, const TubeBranch& connector);

  ExampleOptions options_;
  Random random_;
  std::vector<int> tips_;  // branches ending in a vessel end that may still split
  Pending pending_;
  int groups_ = 0;  // surface groups used (a branch split by a side aneurysm)
};

std::vector<double> TreeGrower::child_radii(double parent, int count) {
  // Unequal weights, then scaled so that r_parent^3 = sum r_child^3 (Murray's law).
  std::vector<double> radii;
  double cubes = 0.0;
  for (int i = 0; i < count; ++i) {
    radii.push_back(i == 0 ? 1.0 : random_.uniform(0.55, 0.95));
    cubes += std::pow(radii.back(), 3);
  }
  for (double& r : radii) r *= parent / std::cbrt(cubes);
  return radii;
}

std::vector<Vec3> TreeGrower::child_directions(const Vec3& d, double parent, const std::vector<double>& radii,
                                               double& azimuth) {
  azimuth = random_.uniform(0.0, 2.0 * M_PI);
  std::vector<Vec3> directions;
  if (radii.size() == 2) {
    // Murray-optimal angles (the thinner child turns more), jittered, kept between 20 and 75 degrees.
    for (int i = 0; i < 2; ++i) {
      const double r1 = radii[static_cast<std::size_t>(i)], r2 = radii[static_cast<std::size_t>(1 - i)];
      const double c = (std::pow(parent, 4) + std::pow(r1, 4) - std::pow(r2, 4)) / (2.0 * parent * parent * r1 * r1);
      const double angle = std::clamp(std::acos(std::clamp(c, -1.0, 1.0)) + random_.uniform(-0.15, 0.15), 0.35, 1.3);
      directions.push_back(std::cos(angle) * d + std::sin(angle) * perpendicular(d, azimuth + M_PI * i));
    }
    return directions;
  }
  const double tilt = random_.uniform(0.6, 0.85);
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const double phi = azimuth + 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(radii.size());
    directions.push_back(std::cos(tilt) * d + std::sin(tilt) * perpendicular(d, phi));
  }
  return directions;
}

TubeBranch TreeGrower::wiggly_branch(const Vec3& start, const Vec3& direction, double length, double radius) {
  // Offsets sin^2(pi t) sin(k pi t) vanish with their slope and curvature at both ends: the
  // branching angle stays the chosen one and the centerline is straight where it is cut; the
  // middle wiggles with amplitude ~ tortuosity x length / 5.
  const Vec3 e1 = perpendicular(direction, 0.0), e2 = direction.cross(e1);
  std::array<double, 4> a{};
  for (double& x : a) x = random_.uniform(-0.2, 0.2) * options_.tortuosity * length;
  auto curve = [=](double t) -> Vec3 {
    const double base = std::sin(M_PI * t);
    const double w1 = base * base * base, w2 = base * base * std::sin(2.0 * M_PI * t);
    return start + t * length * direction + (a[0] * w1 + a[1] * w2) * e1 + (a[2] * w1 + a[3] * w2) * e2;
  };
  return curve_branch(curve, radius, radius, -1, -1);
}

Scene TreeGrower::scene(const std::vector<TubeBranch>& children, int parent) const {
  // The tree's branches (the parent meets the children), the children, the spheres.
  Scene s;
  for (int b = 0; b < static_cast<int>(tree.branches.size()); ++b) {
    const TubeBranch& branch = tree.branches[static_cast<std::size_t>(b)];
    const bool is_tip = b != parent && std::find(tips_.begin(), tips_.end(), b) != tips_.end();
    s.shapes.push_back(branch.in_surface ? probes(branch, b == 0, is_tip) : std::vector<Probe>{});
    s.adjacent.push_back(b == parent);
  }
  for (const TubeBranch& child : children) {
    s.shapes.push_back(probes(child, false, true));
    s.adjacent.push_back(true);
  }
  for (const Sphere& sphere : tree.spheres) {
    s.shapes.push_back({{sphere.centre, sphere.radius}});
    s.adjacent.push_back(false);
  }
  return s;
}

bool TreeGrower::clear(const std::vector<TubeBranch>& children, int parent) const {
  const Vec3 junction = children.front().points.front();
  const double parent_radius = tree.branches[static_cast<std::size_t>(parent)].radii.back();
  const Scene s = scene(children, parent);
  // Branches meeting at the junction blend there by design: compare them only away from it.
  const double near_junction = 4.0 * parent_radius;
  for (std::size_t c = 0; c < children.size(); ++c) {
    const std::vector<Probe>& mine = s.shapes[tree.branches.size() + c];
    for (std::size_t o = 0; o < s.shapes.size(); ++o) {
      if (o == tree.branches.size() + c) continue;
      for (const Probe& p : mine) {
        if (s.adjacent[o] && (p.position - junction).norm() < near_junction) continue;
        for (const Probe& q : s.shapes[o]) {
          if (s.adjacent[o] && (q.position - junction).norm() < near_junction) continue;
          if ((p.position - q.position).norm() < kClearance * (p.radius + q.radius)) return false;
        }
      }
    }
  }
  std::vector<EndZone> ends;
  for (const TubeBranch& child : children) ends.push_back({child.points.back(), child.radii.back()});
  return std::all_of(tree.spheres.begin(), tree.spheres.end(),
                     [&](const Sphere& sphere) { return clear_of_ends(sphere.centre, sphere.radius, ends); });
}

std::vector<EndZone> TreeGrower::vessel_ends(const std::vector<TubeBranch>& children, int except) const {
  // The tree's vessel ends but branch `except`'s far one, and the far ends of the children.
  std::vector<EndZone> ends;
  for (int b = 0; b < static_cast<int>(tree.branches.size()); ++b) {
    const TubeBranch& branch = tree.branches[static_cast<std::size_t>(b)];
    if (tree.key_nodes[static_cast<std::size_t>(branch.from)].type == NodeType::vessel_end)
      ends.push_back({branch.points.front(), branch.radii.front()});
    if (b != except && tree.key_nodes[static_cast<std::size_t>(branch.to)].type == NodeType::vessel_end)
      ends.push_back({branch.points.back(), branch.radii.back()});
  }
  for (const TubeBranch& child : children) ends.push_back({child.points.back(), child.radii.back()});
  return ends;
}

void TreeGrower::plan_features(int target) {
  // Draws nothing without aneurysms, so the plain trees stay what they were.
  const int big_children = options_.max_furcation;
  for (int i = 0; i < options_.aneurysms; ++i)
    ++(random_.uniform(0.0, 1.0) < 0.5 ? pending_.junction_domes : pending_.side_domes);
  // Splits fill target - 1 branches; the features must fit, and what is left must not be 1.
  auto rest = [&] { return target - 1 - pending_.branches(big_children); };
  while (rest() < 0 && pending_.side_domes > 0) --pending_.side_domes, ++pending_.junction_domes;
  if (rest() == 1 && pending_.junction_domes > 0)
    --pending_.junction_domes, ++pending_.side_domes;
  else if (rest() == 1 && pending_.side_domes > 0)
    --pending_.side_domes, ++pending_.junction_domes;
  ensure(rest() == 0 || rest() >= 2, "example", "random tree: the aneurysms do not fit the branch count");
  // A loop needs tips of two junctions: the large split must not be the only one.
  const int after_big = rest() - big_children;
  pending_.big = big_children >= 4 && ((after_big == 0 && options_.loops == 0) || after_big >= 2);
}

SplitPlan TreeGrower::plan_split(int remaining) {
  const int big_children = options_.max_furcation;
  if (big_children <= 3 && pending_.junction_domes == 0 && pending_.side_domes == 0)
    // A binary split adds 2 branches; an odd remainder needs one trifurcation (adds 3).
    return {remaining % 2 == 1 && (remaining == 3 || random_.uniform(0.0, 1.0) < 0.3) ? 3 : 2, Dome::none};
  auto fits = [&](const SplitPlan& plan) {
    if (plan.dome == Dome::junction && pending_.junction_domes == 0) return false;
    if (plan.dome == Dome::side && pending_.side_domes == 0) return false;
    Pending after = pending_;
    after.placed(plan, big_children);
    const int rest = remaining - plan.added() - after.branches(big_children);
    return rest == 0 || rest >= 2;
  };
  // Pending features come at random splits, or when nothing else fits; a few more large splits.
  std::vector<SplitPlan> plans;
  if (pending_.junction_domes > 0 && random_.uniform(0.0, 1.0) < 0.4) plans.push_back({2, Dome::junction});
  if (pending_.side_domes > 0 && random_.uniform(0.0, 1.0) < 0.4) plans.push_back({2, Dome::side});
  if (pending_.big && random_.uniform(0.0, 1.0) < 0.4) plans.push_back({big_children, Dome::none});
  if (big_children >= 4 && random_.uniform(0.0, 1.0) < 0.1)
    plans.push_back({4 + random_.index(big_children - 3), Dome::none});
  plans.push_back({remaining % 2 == 1 && random_.uniform(0.0, 1.0) < 0.3 ? 3 : 2, Dome::none});
  plans.insert(plans.end(), {{2, Dome::none}, {3, Dome::none}, {2, Dome::junction}, {2, Dome::side}});
  if (pending_.big) plans.push_back({big_children, Dome::none});
  for (const SplitPlan& plan : plans)
    if (fits(plan)) return plan;
  throw InternalError("example", "random tree: no split fits " + std::to_string(remaining) + " branches");
}

std::optional<Sphere> TreeGrower::junction_dome(const std::vector<TubeBranch>& children, int parent, double azimuth) {
  // Off the plane of the two children (which holds the parent's axis), leaning forward a little.
  const TubeBranch& p = tree.branches[static_cast<std::size_t>(parent)];
  const Vec3 junction = p.points.back();
  const Vec3 d = end_tangent(p, p.to);
  const double r = p.radii.back();
  const double side = random_.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const Vec3 e = (side * perpendicular(d, azimuth + 0.5 * M_PI) + random_.uniform(0.0, 0.5) * d).normalized();
  const double radius = random_.uniform(1.2, 1.6) * r;
  const Sphere dome{junction + (r + kNeck * radius) * e, radius};
  if (!clear_of_ends(dome.centre, dome.radius, vessel_ends(children, parent))) return std::nullopt;
  return sphere_clear(dome, junction, 4.0 * r, scene(children, parent)) ? std::optional(dome) : std::nullopt;
}

std::optional<std::pair<std::size_t, Sphere>> TreeGrower::side_dome(const std::vector<TubeBranch>& children, int parent,
                                                                    int host) {
  const TubeBranch& c = children[static_cast<std::size_t>(host)];
  const std::size_t n = c.points.size();
  const auto at = static_cast<std::size_t>(static_cast<double>(n - 1) * random_.uniform(0.45, 0.55));
  const Vec3 tangent = (c.points[at + 1] - c.points[at - 1]).normalized();
  const Vec3 e = perpendicular(tangent, random_.uniform(0.0, 2.0 * M_PI));
  const double r = c.radii[at];
  const double radius = random_.uniform(1.2, 1.6) * r;
  const Sphere dome{c.points[at] + (r + kNeck * radius) * e, radius};
  if (!clear_of_ends(dome.centre, dome.radius, vessel_ends(children, parent))) return std::nullopt;
  Scene s = scene(children, parent);
  std::fill(s.adjacent.begin(), s.adjacent.end(), false);
  s.adjacent[tree.branches.size() + static_cast<std::size_t>(host)] = true;
  if (!sphere_clear(dome, c.points[at], 4.0 * r, s)) return std::nullopt;
  return std::pair{at, dome};
}

void TreeGrower::add_stub(int key, const Sphere& dome, double radius) {
  // The true centerline reaches the dome centre, a blind end; the stub is not part of the surface.
  const Vec3 a = tree.key_nodes[static_cast<std::size_t>(key)].position, b = dome.centre;
  tree.key_nodes.push_back({b, NodeType::blind_end});
  TubeBranch stub = curve_branch([=](double t) { return Vec3((1.0 - t) * a + t * b); }, radius, dome.radius, key,
                                 static_cast<int>(tree.key_nodes.size()) - 1);
  stub.in_surface = false;
  tree.branches.push_back(std::move(stub));
  tree.spheres.push_back(dome);
}

bool TreeGrower::try_split(int parent, const SplitPlan& plan) {
  const TubeBranch& p = tree.branches[static_cast<std::size_t>(parent)];
  const Vec3 junction = p.points.back();
  const Vec3 d = end_tangent(p, p.to);
  const double r = p.radii.back();
  for (int attempt = 0; attempt < kAttemptsPerTip; ++attempt) {
    const std::vector<double> radii = child_radii(r, plan.children);
    double azimuth = 0.0;
    const std::vector<Vec3> directions = child_directions(d, r, radii, azimuth);
    const int host = plan.dome == Dome::side ? random_.index(2) : -1;
    std::vector<TubeBranch> children;
    for (std::size_t i = 0; i < radii.size(); ++i) {
      // Long enough that the cut and the next junction sit well clear of this junction's blend; a
      // side aneurysm's host twice as long, the dome in its middle.
      const double length = static_cast<int>(i) == host ? random_.uniform(12.0, 15.0) * radii[i]
                                                        : std::max(random_.uniform(5.0, 8.0) * radii[i], 4.0 * r);
      children.push_back(wiggly_branch(junction, directions[i], length, radii[i]));
    }
    if (!clear(children, parent)) continue;
    std::optional<Sphere> over_junction;
    std::optional<std::pair<std::size_t, Sphere>> on_side;
    if (plan.dome == Dome::junction && !(over_junction = junction_dome(children, parent, azimuth))) continue;
    if (plan.dome == Dome::side && !(on_side = side_dome(children, parent, host))) continue;
    const int junction_key = tree.branches[static_cast<std::size_t>(parent)].to;
    tree.key_nodes[static_cast<std::size_t>(junction_key)].type = NodeType::junction;
    tips_.erase(std::find(tips_.begin(), tips_.end(), parent));
    for (int i = 0; i < static_cast<int>(children.size()); ++i) {
      TubeBranch& child = children[static_cast<std::size_t>(i)];
      child.from = junction_key;
      tree.key_nodes.push_back({child.points.back(), NodeType::vessel_end});
      child.to = static_cast<int>(tree.key_nodes.size()) - 1;
      if (i == host) {
        // Two branches of one shape (no bulge where they meet), the stub from their shared node.
        const std::size_t at = on_side->first;
        tree.key_nodes.push_back({child.points[at], NodeType::junction});
        const int middle = static_cast<int>(tree.key_nodes.size()) - 1;
        TubeBranch first = child;
        first.points.resize(at + 1);
        first.radii.resize(at + 1);
        first.to = middle;
        child.points.erase(child.points.begin(), child.points.begin() + static_cast<std::ptrdiff_t>(at));
        child.radii.erase(child.radii.begin(), child.radii.begin() + static_cast<std::ptrdiff_t>(at));
        child.from = middle;
        first.surface_group = child.surface_group = groups_++;
        tree.branches.push_back(std::move(first));
        tips_.push_back(static_cast<int>(tree.branches.size()));
        tree.branches.push_back(std::move(child));
        add_stub(middle, on_side->second, tree.branches.back().radii.front());
        continue;
      }
      tips_.push_back(static_cast<int>(tree.branches.size()));
      tree.branches.push_back(std::move(child));
    }
    if (over_junction) add_stub(junction_key, *over_junction, r);
    return true;
  }
  return false;
}

int TreeGrower::pick_tip() {
  // Thick tips first (weight r^3) keeps the tree balanced and its thinnest branch thick.
  double total = 0.0;
  for (int b : tips_) total += std::pow(tree.branches[static_cast<std::size_t>(b)].radii.back(), 3);
  double x = random_.uniform(0.0, total);
  for (int b : tips_) {
    x -= std::pow(tree.branches[static_cast<std::size_t>(b)].radii.back(), 3);
    if (x <= 0.0) return b;
  }
  return tips_.back();
}

bool TreeGrower::loop_clear(const TubeBranch& connector, int a, int b) const {
  // The connector continues tips a and b: it is compared with them only away from their ends.
  const Vec3 end_a = tree.branches[static_cast<std::size_t>(a)].points.back();
  const Vec3 end_b = tree.branches[static_cast<std::size_t>(b)].points.back();
  const double near = 4.0 * std::max(connector.radii.front(), connector.radii.back());
  auto is_vessel_end = [&](int key) {
    return tree.key_nodes[static_cast<std::size_t>(key)].type == NodeType::vessel_end;
  };
  for (int o = 0; o < static_cast<int>(tree.branches.size()); ++o) {
    const TubeBranch& other = tree.branches[static_cast<std::size_t>(o)];
    if (!other.in_surface) continue;
    const bool joined = o == a || o == b;
    const Vec3& end = o == a ? end_a : end_b;
    for (const Probe& q : probes(other, is_vessel_end(other.from), !joined && is_vessel_end(other.to))) {
      for (std::size_t i = 0; i < connector.points.size(); ++i) {
        const Vec3& p = connector.points[i];
        if (joined && ((p - end).norm() < near || (q.position - end).norm() < near)) continue;
        if ((p - q.position).norm() < kClearance * (connector.radii[i] + q.radius)) return false;
      }
    }
  }
  for (const Sphere& sphere : tree.spheres)
    for (std::size_t i = 0; i < connector.points.size(); ++i)
      if ((connector.points[i] - sphere.centre).norm() < kClearance * (connector.radii[i] + sphere.radius))
        return false;
  std::vector<EndZone> ends = vessel_ends({}, a);
  std::erase_if(ends, [&](const EndZone& end) { return end.centre == end_b; });
  for (std::size_t i = 0; i < connector.points.size(); ++i)
    if (!clear_of_ends(connector.points[i], connector.radii[i], ends)) return false;
  return true;
}

bool TreeGrower::close_loop() {
  // Tips of different junctions 5 to 16 radii apart, nearest first; the connector is a cubic
  // Hermite arc leaving one tip along its axis and entering the other against its axis.
  struct Candidate {
    double spread;
    int a, b;
  };
  std::vector<int> tips;
  for (int b = 1; b < static_cast<int>(tree.branches.size()); ++b) {
    const TubeBranch& branch = tree.branches[static_cast<std::size_t>(b)];
    if (branch.in_surface && branch.surface_group < 0 &&
        tree.key_nodes[static_cast<std::size_t>(branch.to)].type == NodeType::vessel_end)
      tips.push_back(b);
  }
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < tips.size(); ++i)
    for (std::size_t j = i + 1; j < tips.size(); ++j) {
      const TubeBranch& a = tree.branches[static_cast<std::size_t>(tips[i])];
      const TubeBranch& b = tree.branches[static_cast<std::size_t>(tips[j])];
      const double spread = (a.points.back() - b.points.back()).norm() / std::max(a.radii.back(), b.radii.back());
      if (a.from != b.from && spread >= 5.0 && spread <= 16.0) candidates.push_back({spread, tips[i], tips[j]});
    }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.spread, x.a, x.b) < std::tie(y.spread, y.a, y.b);
  });
  if (candidates.size() > 40) candidates.resize(40);
  for (const Candidate& c : candidates) {
    const TubeBranch& a = tree.branches[static_cast<std::size_t>(c.a)];
    const TubeBranch& b = tree.branches[static_cast<std::size_t>(c.b)];
    const Vec3 pa = a.points.back(), pb = b.points.back();
    const Vec3 ta = end_tangent(a, a.to), tb = end_tangent(b, b.to);
    for (const double factor : {1.2, 1.6, 2.0, 2.5, 3.0}) {
      const double m = factor * random_.uniform(0.9, 1.1) * (pb - pa).norm();
      auto hermite = [=](double t) -> Vec3 {
        const double t2 = t * t, t3 = t2 * t;
        return (2 * t3 - 3 * t2 + 1) * pa + (t3 - 2 * t2 + t) * m * ta + (3 * t2 - 2 * t3) * pb - (t3 - t2) * m * tb;
      };
      const TubeBranch connector = curve_branch(hermite, a.radii.back(), b.radii.back(), -1, -1);
      if (tightest_bend(connector.points, connector.radii) < kMinBend || !loop_clear(connector, c.a, c.b)) continue;
      join(c.a, c.b, connector);
      return true;
    }
  }
  return false;
}

void TreeGrower::join(int a, int b, const TubeBranch& connector) {
  // Tip a, the connector and tip b backwards become one branch between their junctions; the two
  // vessel-end key nodes go.
  TubeBranch& merged = tree.branches[static_cast<std::size_t>(a)];
  const TubeBranch& other = tree.branches[static_cast<std::size_t>(b)];
  const int gone_a = merged.to, gone_b = other.to;
  merged.points.insert(merged.points.end(), connector.points.begin() + 1, connector.points.end());
  merged.radii.insert(merged.radii.end(), connector.radii.begin() + 1, connector.radii.end());
  merged.points.insert(merged.points.end(), other.points.rbegin() + 1, other.points.rend());
  merged.radii.insert(merged.radii.end(), other.radii.rbegin() + 1, other.radii.rend());
  merged.to = other.from;
  tree.branches.erase(tree.branches.begin() + b);
  std::vector<int> renumbered(tree.key_nodes.size(), -1);
  std::vector<KeyNode> kept;
  for (int k = 0; k < static_cast<int>(tree.key_nodes.size()); ++k) {
    if (k == gone_a || k == gone_b) continue;
    renumbered[static_cast<std::size_t>(k)] = static_cast<int>(kept.size());
    kept.push_back(tree.key_nodes[static_cast<std::size_t>(k)]);
  }
  tree.key_nodes = std::move(kept);
  for (TubeBranch& branch : tree.branches) {
    branch.from = renumbered[static_cast<std::size_t>(branch.from)];
    branch.to = renumbered[static_cast<std::size_t>(branch.to)];
  }
}

bool TreeGrower::grow() {
  const int target = options_.branches + options_.loops;  // each loop joins two branches into one
  plan_features(target);
  tree.key_nodes = {{Vec3::Zero(), NodeType::vessel_end}};
  const double length = random_.uniform(8.0, 12.0);
  TubeBranch root = wiggly_branch(Vec3::Zero(), Vec3::UnitZ(), length, 1.0);
  tree.key_nodes.push_back({root.points.back(), NodeType::vessel_end});
  root.from = 0;
  root.to = 1;
  tree.branches.push_back(std::move(root));
  tips_ = {0};
  std::vector<int> stuck;  // tips that failed every attempt: not tried again
  while (static_cast<int>(tree.branches.size()) < target) {
    const SplitPlan plan = plan_split(target - static_cast<int>(tree.branches.size()));
    std::erase_if(tips_, [&](int b) { return std::find(stuck.begin(), stuck.end(), b) != stuck.end(); });
    if (tips_.empty()) return false;
    const int tip = pick_tip();
    if (try_split(tip, plan))
      pending_.placed(plan, options_.max_furcation);
    else
      stuck.push_back(tip);
  }
  for (int loop = 0; loop < options_.loops; ++loop)
    if (!close_loop()) return false;
  return true;
}

void check_features(const ExampleOptions& options) {
  auto outside = [](const char* what, int value, int lo, int hi) {
    return InvalidInputError("example", std::string("random tree: ") + what + " " + std::to_string(value) +
                                            " outside " + std::to_string(lo) + " to " + std::to_string(hi));
  };
  if (options.max_furcation < 3 || options.max_furcation > 5)
    throw outside("max_furcation (children at a junction)", options.max_furcation, 3, 5);
  if (options.loops < 0 || options.loops > 4) throw outside("loops", options.loops, 0, 4);
  if (options.aneurysms < 0 || options.aneurysms > 4) throw outside("aneurysms", options.aneurysms, 0, 4);
  const int features = options.loops + options.aneurysms;
  if (options.branches < 1 + kFeatureBranches * features)
    throw InvalidInputError("example", "random tree: " + std::to_string(options.loops) + " loop(s) and " +
                                           std::to_string(options.aneurysms) + " aneurysm(s) need at least " +
                                           std::to_string(1 + kFeatureBranches * features) + " branches, not " +
                                           std::to_string(options.branches));
}

}  // namespace

TubeTree random_tree(const ExampleOptions& options) {
  if (options.branches == 2 || options.branches < 1 || options.branches > 200)
    throw InvalidInputError(
        "example", "random tree: " + std::to_string(options.branches) + " branches impossible (1, or 3 to 200)");
  if (!(options.tortuosity >= 0.0 && options.tortuosity <= 1.0))
    throw InvalidInputError("example",
                            "random tree: tortuosity " + std::to_string(options.tortuosity) + " outside [0, 1]");
  check_features(options);
  for (int restart = 0; restart < kRestarts; ++restart) {
    TreeGrower grower(options, options.seed * 7919u + static_cast<unsigned>(restart));
    if (grower.grow()) return std::move(grower.tree);
  }
  throw NotMeshableError("example", "random tree: no collision-free tree with " + std::to_string(options.branches) +
                                        " branches from seed " + std::to_string(options.seed));
}

}  // namespace detail

ExampleOptions sweep_tree(unsigned seed) {
  ExampleOptions options;
  options.seed = seed;
  options.branches = 5 + static_cast<int>((seed - 1) * 23 % 56);
  return with_seeded_features(options);
}

ExampleOptions with_seeded_features(ExampleOptions options) {
  // Its own stream, so the features do not shift the shape's draws.
  Random random(options.seed * 2654435761u + 1013904223u);
  const double furcation = random.uniform(0.0, 1.0), loops = random.uniform(0.0, 1.0),
               aneurysms = random.uniform(0.0, 1.0);
  options.max_furcation = furcation < 1.0 / 3.0 ? 3 : furcation < 2.0 / 3.0 ? 4 : 5;
  options.loops = loops < 0.6 ? 0 : loops < 0.9 ? 1 : 2;
  options.aneurysms = aneurysms < 0.6 ? 0 : aneurysms < 0.9 ? 1 : 2;
  while (options.loops + options.aneurysms > 0 &&
         options.branches < 1 + kFeatureBranches * (options.loops + options.aneurysms))
    --(options.loops >= options.aneurysms ? options.loops : options.aneurysms);
  return options;
}

}  // namespace tubemesh::synth
