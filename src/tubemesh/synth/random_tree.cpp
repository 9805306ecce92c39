// SPDX-License-Identifier: GPL-3.0-or-later
// Random vessel trees: grown tip by tip, radii by Murray's law, candidates that come too close to
// a non-adjacent branch are regrown.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "tubemesh/core/error.h"
#include "tubemesh/synth/tube_tree.h"

namespace tubemesh::synth::detail {

namespace {

constexpr double kClearance = 1.5;  // centerlines of non-adjacent branches stay this x (r_i + r_j) apart
constexpr double kExtension = 1.5;  // as in the implicit field: open ends continue 1.5 r
constexpr int kAttemptsPerTip = 12;
constexpr int kRestarts = 8;

// mt19937 is specified exactly by the standard, the library distributions are not: scale by hand
// so a seed gives the same tree everywhere.
class Random {
 public:
  explicit Random(unsigned seed) : engine_(seed) {}
  double uniform(double a, double b) { return a + (b - a) * (static_cast<double>(engine_()) / 4294967296.0); }

 private:
  std::mt19937 engine_;
};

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

class TreeGrower {
 public:
  TreeGrower(const ExampleOptions& options, unsigned seed) : options_(options), random_(seed) {}
  bool grow();
  TubeTree tree;

 private:
  [[nodiscard]] std::vector<double> child_radii(double parent, int count);
  [[nodiscard]] std::vector<Vec3> child_directions(const Vec3& d, double parent, const std::vector<double>& radii);
  [[nodiscard]] TubeBranch wiggly_branch(const Vec3& start, const Vec3& direction, double length, double radius);
  [[nodiscard]] bool clear(const std::vector<TubeBranch>& children, int parent) const;
  bool try_split(int parent, int count);
  int pick_tip();

  ExampleOptions options_;
  Random random_;
  std::vector<int> tips_;  // branches ending in a vessel end that may still split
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

std::vector<Vec3> TreeGrower::child_directions(const Vec3& d, double parent, const std::vector<double>& radii) {
  const double azimuth = random_.uniform(0.0, 2.0 * M_PI);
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

bool TreeGrower::clear(const std::vector<TubeBranch>& children, int parent) const {
  const Vec3 junction = children.front().points.front();
  const double parent_radius = tree.branches[static_cast<std::size_t>(parent)].radii.back();
  std::vector<std::vector<Probe>> others;
  std::vector<bool> adjacent;
  for (int b = 0; b < static_cast<int>(tree.branches.size()); ++b) {
    const TubeBranch& branch = tree.branches[static_cast<std::size_t>(b)];
    const bool is_tip = b != parent && std::find(tips_.begin(), tips_.end(), b) != tips_.end();
    others.push_back(probes(branch, b == 0, is_tip));
    adjacent.push_back(b == parent);
  }
  for (const TubeBranch& child : children) {
    others.push_back(probes(child, false, true));
    adjacent.push_back(true);
  }
  // Branches meeting at the junction blend there by design: compare them only away from it.
  const double near_junction = 4.0 * parent_radius;
  for (std::size_t c = 0; c < children.size(); ++c) {
    const std::vector<Probe>& mine = others[tree.branches.size() + c];
    for (std::size_t o = 0; o < others.size(); ++o) {
      if (o == tree.branches.size() + c) continue;
      for (const Probe& p : mine) {
        if (adjacent[o] && (p.position - junction).norm() < near_junction) continue;
        for (const Probe& q : others[o]) {
          if (adjacent[o] && (q.position - junction).norm() < near_junction) continue;
          if ((p.position - q.position).norm() < kClearance * (p.radius + q.radius)) return false;
        }
      }
    }
  }
  return true;
}

bool TreeGrower::try_split(int parent, int count) {
  const TubeBranch& p = tree.branches[static_cast<std::size_t>(parent)];
  const Vec3 junction = p.points.back();
  const Vec3 d = end_tangent(p, p.to);
  const double r = p.radii.back();
  for (int attempt = 0; attempt < kAttemptsPerTip; ++attempt) {
    const std::vector<double> radii = child_radii(r, count);
    const std::vector<Vec3> directions = child_directions(d, r, radii);
    std::vector<TubeBranch> children;
    for (std::size_t i = 0; i < radii.size(); ++i) {
      // Long enough that the cut and the next junction sit well clear of this junction's blend.
      const double length = std::max(random_.uniform(5.0, 8.0) * radii[i], 4.0 * r);
      children.push_back(wiggly_branch(junction, directions[i], length, radii[i]));
    }
    if (!clear(children, parent)) continue;
    const int junction_key = tree.branches[static_cast<std::size_t>(parent)].to;
    tree.key_nodes[static_cast<std::size_t>(junction_key)].type = NodeType::junction;
    tips_.erase(std::find(tips_.begin(), tips_.end(), parent));
    for (TubeBranch& child : children) {
      child.from = junction_key;
      tree.key_nodes.push_back({child.points.back(), NodeType::vessel_end});
      child.to = static_cast<int>(tree.key_nodes.size()) - 1;
      tips_.push_back(static_cast<int>(tree.branches.size()));
      tree.branches.push_back(std::move(child));
    }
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

bool TreeGrower::grow() {
  tree.key_nodes = {{Vec3::Zero(), NodeType::vessel_end}};
  const double length = random_.uniform(8.0, 12.0);
  TubeBranch root = wiggly_branch(Vec3::Zero(), Vec3::UnitZ(), length, 1.0);
  tree.key_nodes.push_back({root.points.back(), NodeType::vessel_end});
  root.from = 0;
  root.to = 1;
  tree.branches.push_back(std::move(root));
  tips_ = {0};
  std::vector<int> stuck;  // tips that failed every attempt: not tried again
  while (static_cast<int>(tree.branches.size()) < options_.branches) {
    const int remaining = options_.branches - static_cast<int>(tree.branches.size());
    // A binary split adds 2 branches; an odd remainder needs one trifurcation (adds 3).
    const int count = remaining % 2 == 1 && (remaining == 3 || random_.uniform(0.0, 1.0) < 0.3) ? 3 : 2;
    std::erase_if(tips_, [&](int b) { return std::find(stuck.begin(), stuck.end(), b) != stuck.end(); });
    if (tips_.empty()) return false;
    const int tip = pick_tip();
    if (!try_split(tip, count)) stuck.push_back(tip);
  }
  return true;
}

}  // namespace

TubeTree random_tree(const ExampleOptions& options) {
  if (options.branches == 2 || options.branches < 1 || options.branches > 200)
    throw InvalidInputError(
        "example", "random tree: " + std::to_string(options.branches) + " branches impossible (1, or 3 to 200)");
  if (!(options.tortuosity >= 0.0 && options.tortuosity <= 1.0))
    throw InvalidInputError("example",
                            "random tree: tortuosity " + std::to_string(options.tortuosity) + " outside [0, 1]");
  for (int restart = 0; restart < kRestarts; ++restart) {
    TreeGrower grower(options, options.seed * 7919u + static_cast<unsigned>(restart));
    if (grower.grow()) return std::move(grower.tree);
  }
  throw NotMeshableError("example", "random tree: no collision-free tree with " + std::to_string(options.branches) +
                                        " branches from seed " + std::to_string(options.seed));
}

}  // namespace tubemesh::synth::detail
