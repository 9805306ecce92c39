// SPDX-License-Identifier: GPL-3.0-or-later
// The integer program of paper eq. 2: equal counts across junctions, equal sums on both contours
// of a branch, close to the targets, parity where asked, and a clear refusal when infeasible.
#include <gtest/gtest.h>

#include <string>

#include "tubemesh/core/error.h"
#include "tubemesh/parameterization/interval_counts.h"

namespace tubemesh {
namespace {

/// A Y: parent 0 (end segment 0; junction segments 1 with child 1, 2 with child 2), children with
/// end segments 3 and 4 and the third junction segment 5 between them.
IntervalProblem y_junction(double end0, double end1, double end2) {
  IntervalProblem p;
  p.target = {end0, 5.0, 5.0, end1, end2, 3.0};
  p.even.assign(p.target.size(), false);
  p.contours = {{{{0}, {1, 2}}}, {{{1, 5}, {3}}}, {{{2, 5}, {4}}}};
  p.where = {"parent", "child 1", "child 2"};
  p.minimum = 4;
  return p;
}

TEST(IntervalCounts, SumsMatchOnBothContoursOfEveryBranch) {
  const IntervalProblem p = y_junction(10.4, 7.6, 8.2);
  const std::vector<int> x = solve_interval_counts(p).segments;
  ASSERT_EQ(x.size(), 6u);
  EXPECT_EQ(x[0], x[1] + x[2]);
  EXPECT_EQ(x[1] + x[5], x[3]);
  EXPECT_EQ(x[2] + x[5], x[4]);
  for (int count : x) EXPECT_GE(count, 1);
  // The junction segments keep their targets; the free vessel ends take the sums.
  EXPECT_EQ(x[1], 5);
  EXPECT_EQ(x[2], 5);
  EXPECT_EQ(x[5], 3);
}

TEST(IntervalCounts, EveryContourGetsTheMinimum) {
  IntervalProblem p = y_junction(2.0, 1.0, 1.0);
  p.target = {2.0, 0.4, 0.4, 1.0, 1.0, 0.3};
  p.minimum = 8;
  const std::vector<int> x = solve_interval_counts(p).segments;
  EXPECT_GE(x[0], 8);
  EXPECT_GE(x[1] + x[5], 8);
  EXPECT_GE(x[2] + x[5], 8);
  EXPECT_GE(x[1] + x[2], 8);
}

TEST(IntervalCounts, EvenWhereAsked) {
  IntervalProblem p;
  p.target = {7.2, 7.2};  // a stub: junction contour, then its blind end's cap
  p.even = {false, true};
  p.contours = {{{{0}, {1}}}};
  p.where = {"stub"};
  const std::vector<int> x = solve_interval_counts(p).segments;
  EXPECT_EQ(x[0], x[1]);
  EXPECT_EQ(x[1] % 2, 0);
  EXPECT_EQ(x[1], 8) << "7.2 rounds to the nearest even count";
}

/// A junction of parallel spines of one length: its hinged segments, bands and contours.
IntervalProblem::CoreJunction parallel(const std::vector<int>& hinged, const std::vector<std::array<int, 2>>& bands,
                                       const std::vector<std::vector<int>>& contours) {
  IntervalProblem::CoreJunction junction;
  for (int s : hinged) junction.sheets.push_back({s, {0}, true});
  junction.bands = bands;
  junction.contours = contours;
  junction.sides.assign(contours.size(), {0});
  return junction;
}

TEST(IntervalCounts, CoreJunctionsShareOneSpineOfTheRightParity) {
  // Two Ys joined by the middle branch 1: junction 0 of segments 1, 2, 5 (parent 0, middle 1,
  // child 2), junction 1 of segments 3, 4, 7 (middle 1, grandchildren 3 and 4); vessel ends 0, 6, 8, 9.
  IntervalProblem p;
  p.target = {16.3, 8.2, 8.1, 6.0, 6.2, 4.4, 12.0, 5.0, 10.0, 10.0};
  p.even.assign(p.target.size(), false);
  p.contours = {{{{0}, {1, 2}}}, {{{1, 5}, {3, 4}}}, {{{2, 5}, {6}}}, {{{3, 7}, {8}}}, {{{4, 7}, {9}}}};
  p.where = {"parent", "middle", "child", "grandchild 1", "grandchild 2"};
  p.core_junctions = {parallel({1, 2, 5}, {}, {{1, 2}, {1, 5}, {2, 5}}),
                      parallel({3, 4, 7}, {}, {{3, 4}, {3, 7}, {4, 7}})};
  p.equal_sides = {{{{0, 1}, {1, 0}}}};  // the middle branch: contour 1 at junction 0, contour 0 at 1
  const IntervalCounts x = solve_interval_counts(p);
  ASSERT_EQ(x.lengths.size(), 2u);
  EXPECT_EQ(x.lengths[0], x.lengths[1]);
  const int k = x.lengths[0].at(0);
  EXPECT_GE(k, 1);
  for (int s : {1, 2, 5, 3, 4, 7}) {
    EXPECT_EQ((x.segments[s] - k) % 2, 0) << "segment " << s;
    EXPECT_GE(x.segments[s], k + 2) << "segment " << s;
  }
  EXPECT_EQ(x.segments[1] + x.segments[5], x.segments[3] + x.segments[4]);
}

TEST(IntervalCounts, AChainJunctionsBandHasOneCountOnBothSides) {
  // Four branch ends as two bifurcations side by side: left (segments 1, 2) and right (3, 4)
  // each meet the middle (1, 5, 3, 6) and the parent (2, 5, 4, 6); the middle and the parent meet
  // along a band, segment 5 in front and 6 behind.  Vessel ends 0 (parent), 7, 8, 9.  Alone,
  // 5 and 6 would round to 3 and 2.
  IntervalProblem p;
  p.target = {20.0, 7.0, 7.5, 7.2, 6.8, 3.1, 2.2, 14.0, 14.0, 18.0};
  p.even.assign(p.target.size(), false);
  p.contours = {{{{1, 2}, {7}}}, {{{3, 4}, {8}}}, {{{1, 5, 3, 6}, {9}}}, {{{2, 5, 4, 6}, {0}}}};
  p.where = {"left", "right", "middle", "parent"};
  p.core_junctions = {parallel({1, 2, 3, 4}, {{5, 6}}, {{1, 2}, {3, 4}, {1, 5, 3, 6}, {2, 5, 4, 6}})};
  const IntervalCounts x = solve_interval_counts(p);
  const int k = x.lengths.at(0).at(0);
  for (int s : {1, 2, 3, 4}) {
    EXPECT_EQ((x.segments[s] - k) % 2, 0) << "segment " << s;
    EXPECT_GE(x.segments[s], k + 2) << "segment " << s;
  }
  EXPECT_EQ(x.segments[5], x.segments[6]);
  EXPECT_GE(x.segments[5], 1);
}

TEST(IntervalCounts, CrossingSpinesGiveEverySheetItsHalves) {
  // A trifurcation: branch ends A, B, C, D each meet the other three, at triple points 0 (ABC),
  // 1 (ABD), 2 (ACD), 3 (BCD).  Segments 1 AB (0-1), 2 AC (0-2), 3 AD (1-2), 4 BC (0-3), 5 BD
  // (1-3), 6 CD (2-3); vessel ends 0, 7, 8, 9.  The spines 0-1 and 2-3 cross; AB and CD are
  // hinged on them.
  IntervalProblem p;
  p.target = {20.0, 9.0, 4.2, 3.8, 4.1, 3.6, 8.4, 14.0, 14.0, 14.0};
  p.even.assign(p.target.size(), false);
  p.contours = {{{{0}, {1, 2, 3}}}, {{{1, 4, 5}, {7}}}, {{{2, 4, 6}, {8}}}, {{{3, 5, 6}, {9}}}};
  p.where = {"A", "B", "C", "D"};
  IntervalProblem::CoreJunction junction;
  junction.lengths = 4;
  junction.sheets = {{1, {0, 1}, true},  {2, {0, 2}, false}, {3, {1, 2}, false},
                     {4, {0, 3}, false}, {5, {1, 3}, false}, {6, {2, 3}, true}};
  junction.contours = {{1, 2, 3}, {1, 4, 5}, {2, 4, 6}, {3, 5, 6}};
  junction.sides = {{0, 1}, {0, 1}, {2, 3}, {2, 3}};
  p.core_junctions = {junction};
  const IntervalCounts x = solve_interval_counts(p);
  const std::vector<int>& l = x.lengths.at(0);
  ASSERT_EQ(l.size(), 4u);
  for (int half : l) EXPECT_GE(half, 1);
  const std::array<std::array<int, 3>, 4> corner{{{2, 0, 2}, {3, 1, 2}, {4, 0, 3}, {5, 1, 3}}};
  for (const auto& [s, i, j] : corner) EXPECT_EQ(x.segments[s], l[i] + l[j]) << "segment " << s;
  for (const auto& [s, i, j] : std::array<std::array<int, 3>, 2>{{{1, 0, 1}, {6, 2, 3}}}) {
    EXPECT_EQ((x.segments[s] - l[i] - l[j]) % 2, 0) << "segment " << s;
    EXPECT_GE(x.segments[s], l[i] + l[j] + 2) << "segment " << s;
  }
}

TEST(IntervalCounts, AnInfeasibleBranchIsNamed) {
  // One contour holds segment 0, the other segments 0 and 1: equal sums would need segment 1 at 0.
  IntervalProblem p;
  p.target = {6.0, 2.0};
  p.even = {false, false};
  p.contours = {{{{0}, {0, 1}}}};
  p.where = {"branch 0 (from (1, 2, 3) to (4, 5, 6))"};
  try {
    (void)solve_interval_counts(p);
    FAIL() << "an infeasible program was solved";
  } catch (const NotMeshableError& error) {
    EXPECT_NE(std::string(error.what()).find("branch 0 (from (1, 2, 3)"), std::string::npos) << error.what();
  }
}

TEST(IntervalCounts, MalformedProblemsAreRefused) {
  IntervalProblem p = y_junction(10, 8, 8);
  p.contours[0][0].push_back(17);
  EXPECT_THROW((void)solve_interval_counts(p), InternalError);
  IntervalProblem q = y_junction(10, 8, 8);
  q.even.pop_back();
  EXPECT_THROW((void)solve_interval_counts(q), InternalError);
  IntervalProblem twice = y_junction(10, 8, 8);
  twice.contours[1][0].push_back(twice.contours[1][0].front());  // GLPK itself would abort
  EXPECT_THROW((void)solve_interval_counts(twice), InternalError);
  EXPECT_THROW((void)solve_interval_counts(IntervalProblem{}), InternalError);
  IntervalProblem core = y_junction(10, 8, 8);
  core.core_junctions = {parallel({1, 2, 9}, {}, {})};
  EXPECT_THROW((void)solve_interval_counts(core), InternalError);
  core.core_junctions = {parallel({1, 2, 5}, {}, {{1, 2}})};
  core.core_junctions[0].sheets[0].lengths = {1};  // a junction of one spine length
  EXPECT_THROW((void)solve_interval_counts(core), InternalError);
  core.core_junctions = {parallel({1, 2, 5}, {}, {{1, 2}})};
  core.equal_sides = {{{{0, 0}, {1, 0}}}};
  EXPECT_THROW((void)solve_interval_counts(core), InternalError);
}

}  // namespace
}  // namespace tubemesh
