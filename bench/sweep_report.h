// SPDX-License-Identifier: GPL-3.0-or-later
// The robustness sweep's trees and its Markdown summary (bench/sweep.cpp runs them).
#pragma once

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "child_process.h"
#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/synth/examples.h"

namespace tubemesh::bench {

/// \brief What a tree holds, read off its true centerline.
struct TreeFeatures {
  int branches = 0;
  std::map<int, int> splits;  ///< children (stubs aside) -> junctions splitting into that many
  int loops = 0;
  int bifurcation_aneurysms = 0;  ///< stubs at a junction of other branches too
  int side_aneurysms = 0;         ///< stubs at a node joining only the two halves of one branch
  [[nodiscard]] int largest_split() const { return splits.empty() ? 1 : splits.rbegin()->first; }
  /// \brief E.g. "5-way x1, 4-way x2, 1 loop, aneurysms 1 bif. + 1 side".
  [[nodiscard]] std::string text() const;
};

[[nodiscard]] TreeFeatures tree_features(const CenterlineGraph& truth);

/// \brief One tree of the sweep and how the pipeline did on it.
struct TreeRun {
  synth::ExampleOptions options;
  TreeFeatures features;
  ChildRun run;
  int inverted = -1;                  ///< hexes with scaled Jacobian <= 0; -1 without a hex mesh
  std::vector<std::string> signs;     ///< what went wrong first, stage by stage (see diagnose)
  std::vector<std::string> warnings;  ///< the pipeline's warning lines
  double parameterization_s = NAN;    ///< the stage's time: near 10 s, GLPK's time limit stopped its program
  bool centerline_differs = false;    ///< the extracted topology is not the true one
  std::vector<std::string> defects;   ///< report.json's: what `tubemesh mesh` would exit 4 for
  [[nodiscard]] bool success() const { return run.exit_code == 0 && inverted == 0; }
};

/// \brief Fills `inverted`, `signs`, `warnings` and `centerline_differs` from the child's report
/// (or, when it failed, from the stage reports its log.txt holds) in `dir`; inverted hexes of
/// dir/hex.vtu are located at the nearest key node of the true centerline.
void diagnose(TreeRun& tree, const CenterlineGraph& truth, const std::filesystem::path& dir);

/// \brief One progress line: seed, branches, features and the outcome.
[[nodiscard]] std::string progress_line(const TreeRun& tree);

/// \brief One tab-separated line per tree (seed, branches, features, outcome, figures) into `file`.
void write_tree_table(const std::vector<TreeRun>& trees, const std::filesystem::path& file);

/// \brief The Markdown summary of the sweep on stdout.
void print_summary(const std::vector<TreeRun>& trees, const std::filesystem::path& kept, int jobs);

}  // namespace tubemesh::bench
