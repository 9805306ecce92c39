// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/relax_hexes.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/hex/solid_subdivision.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh {

namespace {

double quality(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  std::array<Vec3, 8> corners;
  for (int k = 0; k < 8; ++k) corners[k] = points[hex[k]];
  const double q = hex_scaled_jacobian(corners);
  return q == kVerdictDegenerate ? -1.0 : q;
}

/// The mean and the shortest of the hex edges at v.
struct EdgeSpan {
  double mean = 0.0;
  double shortest = std::numeric_limits<double>::infinity();
};

EdgeSpan edge_span(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                   const std::vector<int>& around, int v) {
  EdgeSpan span;
  double sum = 0.0;
  int count = 0;
  for (int h : around)
    for (const auto& [a, b] : kHexEdges)
      if (hexes[h][a] == v || hexes[h][b] == v) {
        const double length = (points[hexes[h][a]] - points[hexes[h][b]]).norm();
        sum += length;
        span.shortest = std::min(span.shortest, length);
        ++count;
      }
  span.mean = count > 0 ? sum / count : 0.0;
  return span;
}

/// Mean length of the hex edges at v.
double edge_length(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                   const std::vector<int>& around, int v) {
  return edge_span(points, hexes, around, v).mean;
}

// Where hexes stay inverted, a second attempt from the same start in which a move may not make an
// edge at the point shorter than this x the mean of its edges (nor, where one is shorter already,
// shorter still).  Without it the wall's points at a crotch can gather on the input's crease as
// they slide, a wall edge shrinks to a thousandth of its neighbours', and the hexes on it stay
// inverted (sweep seeds 144, 156, 159, 176); with it always, other trees fold (seeds 47, 181).
constexpr double kShortestEdge = 0.2;

/// How short a move may make the shortest edge at v: `fraction` x the mean edge there, or the
/// shortest edge now where that is shorter (0: any length).
double edge_floor(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                  const std::vector<int>& around, int v, double fraction) {
  if (fraction == 0.0) return 0.0;
  const EdgeSpan span = edge_span(points, hexes, around, v);
  return std::min(fraction * span.mean, span.shortest);
}

/// Each corner of a hex in VTK order and its three neighbours, ordered so that the determinant
/// of the edges to them is positive in a valid hex.
constexpr std::array<std::array<int, 4>, 8> kCorners{
    {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7}, {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}}};

/// Untangling aims every corner's scaled Jacobian at least this high.
constexpr double kUntangleMargin = 0.05;

/// How tangled the hexes around a point are: the sum over their corners of how far each
/// corner's scaled Jacobian falls short of kUntangleMargin (0: none does). Unlike the worst
/// scaled Jacobian, every corner counts, so a move that mends one corner of an inverted hex
/// and harms none is seen as a gain (Knupp's untangling objective, in scaled form).
double tangle(const std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
              const std::vector<int>& around) {
  double sum = 0.0;
  for (int h : around)
    for (const auto& [c, a, b, d] : kCorners) {
      const Vec3& o = points[hexes[h][c]];
      const Vec3 e1 = points[hexes[h][a]] - o, e2 = points[hexes[h][b]] - o, e3 = points[hexes[h][d]] - o;
      const double lengths = e1.norm() * e2.norm() * e3.norm();
      const double scaled = lengths > 0.0 ? e1.dot(e2.cross(e3)) / lengths : -1.0;
      sum += std::max(0.0, kUntangleMargin - scaled);
    }
  return sum;
}

// The pattern search moves one point at most this many times per round: a run of tiny gains
// that never halves the step would otherwise go on.  gmsh_aorta2 and the coronary phantom take
// at most 60 and 68 steps, a random tree 261; a cap of 100 left random trees with twice the
// inverted hexes.
constexpr int kMostSearchSteps = 1000;

// A move must raise the worst scaled Jacobian around the point by this much: small steps add up
// (a least gain of 0.01 left gmsh_cerebral's worst at 0.04, against 0.12), but none that small
// is worth another sweep.
constexpr double kLeastGain = 1e-4;

// Turns of untangling and relaxing while a hex stays inverted. On the sweep's 7 trees with
// inverted hexes at crowded junctions (seeds 3, 76, 91, 110, 116, 166, 181; 58 hexes in all):
// 1 turn left all 7, 4 turns 3, 8 turns 2 (76: 1 hex, 166: 5), 16 turns no fewer.
constexpr int kMostPasses = 8;

/// The points one turn moves, and the hexes around each.
struct MovablePoints {
  std::vector<int> point;                ///< the mesh points: the inner ones first, then the wall's
  std::size_t inner = 0;                 ///< how many of them are inner points
  std::vector<int> slot;                 ///< per mesh point, its index in `point`; -1 for none
  std::vector<std::vector<int>> around;  ///< per index, the hexes holding the point
};

/// The inner points of the hexes under `below`, then (when the wall slides) their wall points.
MovablePoints movable_points(std::size_t point_count, const std::vector<std::array<int, 8>>& hexes,
                             const std::vector<double>& sj, const std::vector<int>& point_label, double below,
                             bool wall_slides) {
  MovablePoints movable;
  movable.slot.assign(point_count, -1);
  // The points labelled `label` of the hexes under `below`, each once, in the hexes' order.
  const auto gather = [&](int label) {
    for (std::size_t h = 0; h < hexes.size(); ++h) {
      if (sj[h] >= below) continue;
      for (int v : hexes[h])
        if (point_label[v] == label && movable.slot[v] < 0) {
          movable.slot[v] = static_cast<int>(movable.point.size());
          movable.point.push_back(v);
        }
    }
  };
  gather(kInteriorPoint);
  movable.inner = movable.point.size();  // the wall's come after
  // The wall's points of poor hexes may slide along the wall: at a crotch, a wall hex folds where
  // the wall turns within a cell, and no inner point alone can unfold it (12 of the sweep's
  // failed trees: 115 inverted hexes -> 2; sv_mel's worst, by its slanted end, 0.08 -> 0.17).
  if (wall_slides) gather(0);
  movable.around.resize(movable.point.size());
  for (std::size_t h = 0; h < hexes.size(); ++h)
    for (int v : hexes[h])
      if (movable.slot[v] >= 0) movable.around[movable.slot[v]].push_back(static_cast<int>(h));
  return movable;
}

/// Which points have moved, over all turns (relax_poor_hexes returns their count).
struct MovedPoints {
  explicit MovedPoints(std::size_t point_count) : at(point_count, false) {}
  void mark(int v) {
    if (!at[v]) ++count;
    at[v] = true;
  }
  std::vector<bool> at;
  int count = 0;
};

/// Where a hex is inverted (or nearly), the worst scaled Jacobian around a point rarely rises by
/// moving that point alone, but the corners' shortfall falls: a pattern search on tangle(),
/// steps along the axes, halved when none gains.
void untangle(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes, std::vector<double>& sj,
              const MovablePoints& movable, int rounds, const std::function<Vec3(const Vec3&)>& onto_wall,
              double shortest_edge_fraction, MovedPoints& moved_points) {
  for (int round = 0; round < rounds; ++round) {
    int moved = 0;
    for (std::size_t c = 0; c < movable.point.size(); ++c) {
      const int v = movable.point[c];
      if (std::none_of(movable.around[c].begin(), movable.around[c].end(),
                       [&](int h) { return sj[h] < kUntangleMargin; }))
        continue;
      double now = tangle(points, hexes, movable.around[c]);
      if (now == 0.0) continue;
      // A move may not invert a hex that is not (trading one fold for another gains nothing).
      const auto inverted = [&] {
        int count = 0;
        for (int h : movable.around[c]) count += quality(points, hexes[h]) <= 0.0;
        return count;
      };
      int folds = inverted();
      const Vec3 start = points[v];
      const double floor = edge_floor(points, hexes, movable.around[c], v, shortest_edge_fraction);
      // A point goes no farther than its mean edge from where it started: the tangle of a fold
      // can keep falling as a point walks away from it, out of the vessel.
      const double reach = edge_length(points, hexes, movable.around[c], v);
      // The step ends below a thousandth of the edges at the point where it is now.
      int steps = 0;
      for (double step = 0.3 * reach;
           step > 1e-3 * edge_length(points, hexes, movable.around[c], v) && now > 0.0 && steps < kMostSearchSteps;
           ++steps) {
        Vec3 best = points[v];
        const Vec3 from = points[v];
        for (int axis = 0; axis < 3; ++axis)
          for (double sign : {-1.0, 1.0}) {
            points[v] = from + sign * step * Vec3::Unit(axis);
            if (c >= movable.inner) points[v] = onto_wall(points[v]);
            if ((points[v] - start).norm() > reach) continue;
            if (floor > 0.0 && edge_span(points, hexes, movable.around[c], v).shortest < floor) continue;
            const double t = tangle(points, hexes, movable.around[c]);
            if (t < now - 1e-12) {
              const int f = inverted();
              if (f > folds) continue;
              now = t;
              folds = f;
              best = points[v];
            }
          }
        points[v] = best;
        if (best == from) step *= 0.5;
      }
      if (points[v] == start) continue;
      ++moved;
      moved_points.mark(v);
      for (int h : movable.around[c]) sj[h] = quality(points, hexes[h]);
    }
    if (moved == 0) break;
  }
}

/// Each point of a hex under `below` toward the mean of its edges' other ends, or a step along an
/// axis, while that raises the worst hex around it.
void relax(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes, std::vector<double>& sj,
           const MovablePoints& movable, double below, int rounds, const std::function<Vec3(const Vec3&)>& onto_wall,
           double shortest_edge_fraction, MovedPoints& moved_points) {
  // A point is tried again only when a hex around it changed since its last try.
  std::vector<bool> dirty(movable.point.size(), true);
  for (int round = 0; round < rounds; ++round) {
    int moved = 0;
    for (std::size_t c = 0; c < movable.point.size(); ++c) {
      if (!dirty[c]) continue;
      dirty[c] = false;
      const int v = movable.point[c];
      Vec3 mean = Vec3::Zero();
      int count = 0;
      double worst = 1.0;
      for (int h : movable.around[c]) {
        worst = std::min(worst, sj[h]);
        for (const auto& [a, b] : kHexEdges) {
          if (hexes[h][a] == v) mean += points[hexes[h][b]], ++count;
          if (hexes[h][b] == v) mean += points[hexes[h][a]], ++count;
        }
      }
      if (count == 0 || worst >= below) continue;
      mean /= count;
      // Toward the mean, or else a step along an axis (which can open a corner the mean cannot).
      const Vec3 start = points[v];
      const double step = 0.25 * (mean - start).norm() + 0.05 * edge_length(points, hexes, movable.around[c], v);
      Vec3 best = start;
      const double floor = edge_floor(points, hexes, movable.around[c], v, shortest_edge_fraction);
      auto offer = [&](const Vec3& position) {
        points[v] = c >= movable.inner ? onto_wall(position) : position;
        if (floor > 0.0 && edge_span(points, hexes, movable.around[c], v).shortest < floor) return;
        // A try must raise every hex around above the worst now: the first that stays under
        // ends it (most tries fail, and the scaled Jacobian is most of the relaxation's time).
        double w = 1.0;
        for (int h : movable.around[c]) {
          w = std::min(w, quality(points, hexes[h]));
          if (w <= worst + kLeastGain) return;
        }
        worst = w;
        best = points[v];
      };
      for (double t : {0.25, 0.5, 0.75, 1.0}) offer(start + t * (mean - start));
      if (best == start)
        for (int axis = 0; axis < 3; ++axis)
          for (double sign : {-1.0, 1.0}) offer(start + sign * step * Vec3::Unit(axis));
      points[v] = best;
      if (best == start) continue;
      ++moved;
      moved_points.mark(v);
      for (int h : movable.around[c]) {
        sj[h] = quality(points, hexes[h]);
        for (int w : hexes[h])
          if (movable.slot[w] >= 0) dirty[movable.slot[w]] = true;
      }
    }
    if (moved == 0) break;
  }
}

/// How one attempt left the hexes.
struct Attempt {
  int inverted = 0;
  double worst = 1.0;
  int moved = 0;
  [[nodiscard]] bool better_than(const Attempt& other) const {
    return inverted < other.inverted || (inverted == other.inverted && worst > other.worst);
  }
};

/// Untangling and relaxing take turns while a hex stays inverted: the relaxed neighbourhood
/// leaves the points of the inverted hex room to untangle it (see kMostPasses). Each turn gathers
/// its points anew, from the hexes under `below` then.
Attempt relax_in_turns(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                       const std::vector<int>& point_label, double below, int rounds,
                       const std::function<Vec3(const Vec3&)>& onto_wall, double shortest_edge_fraction) {
  std::vector<double> sj(hexes.size());
  tbb::parallel_for(std::size_t{0}, hexes.size(), [&](std::size_t h) { sj[h] = quality(points, hexes[h]); });
  MovedPoints moved(points.size());
  for (int pass = 0; pass < kMostPasses; ++pass) {
    if (pass > 0 && std::none_of(sj.begin(), sj.end(), [](double q) { return q <= 0.0; })) break;
    const MovablePoints movable = movable_points(points.size(), hexes, sj, point_label, below, bool(onto_wall));
    untangle(points, hexes, sj, movable, rounds, onto_wall, shortest_edge_fraction, moved);
    relax(points, hexes, sj, movable, below, rounds, onto_wall, shortest_edge_fraction, moved);
  }
  Attempt attempt;
  attempt.inverted = static_cast<int>(std::count_if(sj.begin(), sj.end(), [](double q) { return q <= 0.0; }));
  attempt.worst = sj.empty() ? 1.0 : *std::min_element(sj.begin(), sj.end());
  attempt.moved = moved.count;
  return attempt;
}

}  // namespace

int relax_poor_hexes(std::vector<Vec3>& points, const std::vector<std::array<int, 8>>& hexes,
                     const std::vector<int>& point_label, double below, int rounds,
                     const std::function<Vec3(const Vec3&)>& onto_wall) {
  std::vector<Vec3> again = points;
  const Attempt any_length = relax_in_turns(points, hexes, point_label, below, rounds, onto_wall, 0.0);
  if (any_length.inverted == 0) return any_length.moved;
  const Attempt edges_kept = relax_in_turns(again, hexes, point_label, below, rounds, onto_wall, kShortestEdge);
  if (!edges_kept.better_than(any_length)) return any_length.moved;
  points = std::move(again);
  return edges_kept.moved;
}

}  // namespace tubemesh
