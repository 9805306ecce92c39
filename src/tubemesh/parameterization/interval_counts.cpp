// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/parameterization/interval_counts.h"

#include <glpk.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "parameterization";

struct ProblemDeleter {
  void operator()(glp_prob* p) const { glp_delete_prob(p); }
};

/// Branch and bound explores at most this many nodes: with the cuts, the fan's programs of five
/// random trees of 42 to 56 branches reached the gap in 10 to 40 ms; an O-grid's program finds its
/// best counts within a few hundred nodes and can then take 10 s or more (thousands of nodes,
/// each slower as the tree grows) to prove them within the gap.
constexpr int kNodeLimit = 1000;

void stop_after_nodes(glp_tree* tree, void* /*info*/) {
  if (glp_ios_reason(tree) != GLP_ISELECT) return;
  int active = 0, current = 0, total = 0;
  glp_ios_tree_size(tree, &active, &current, &total);
  if (total > kNodeLimit) glp_ios_terminate(tree);
}

/// One row of the constraint matrix.
struct Row {
  std::vector<std::pair<int, double>> terms;  // (column, coefficient), columns from 1
  int type;                                   // GLP_FX, GLP_LO, GLP_UP
  double bound;
};

/// Adds the row "sum of terms = 0", a column's terms summed and those that cancel left out (no
/// row when all do).
void add_equality(std::vector<Row>& rows, std::vector<std::pair<int, double>> terms) {
  std::sort(terms.begin(), terms.end());
  std::vector<std::pair<int, double>> merged;
  for (const auto& term : terms) {
    if (!merged.empty() && merged.back().first == term.first)
      merged.back().second += term.second;
    else
      merged.push_back(term);
  }
  std::erase_if(merged, [](const auto& term) { return term.second == 0.0; });
  if (!merged.empty()) rows.push_back({merged, GLP_FX, 0.0});
}

/// Columns: 1..n the counts, n+1..2n the deviations, then one half-count per even segment, then
/// per core junction its spine lengths, its hinged sheets' m and its contours' departures from a
/// square block.
/// `skip` leaves out one branch's equal-sums row (to find which branch makes it infeasible).
std::optional<IntervalCounts> solve(const IntervalProblem& problem, int skip) {
  const int n = static_cast<int>(problem.target.size());
  std::vector<Row> rows;
  std::vector<int> half_count(n, 0);
  int columns = 2 * n;
  for (int s = 0; s < n; ++s) {
    const double t = problem.target[s];
    rows.push_back({{{s + 1, 1.0}, {n + s + 1, -1.0}}, GLP_UP, t});  // deviation >= count - target
    rows.push_back({{{s + 1, 1.0}, {n + s + 1, 1.0}}, GLP_LO, t});   // deviation >= target - count
    if (problem.even[s]) {
      half_count[s] = ++columns;
      rows.push_back({{{s + 1, 1.0}, {half_count[s], -2.0}}, GLP_FX, 0.0});
    }
  }
  struct CoreColumns {
    std::vector<int> lengths;
    std::vector<int> m;       // per hinged sheet
    std::vector<int> square;  // per contour of the junction: |4 side - its count|
    std::vector<double> square_weight;
  };
  std::vector<CoreColumns> core(problem.core_junctions.size());
  for (std::size_t j = 0; j < core.size(); ++j) {
    const IntervalProblem::CoreJunction& junction = problem.core_junctions[j];
    for (int l = 0; l < junction.lengths; ++l) core[j].lengths.push_back(++columns);
    for (const IntervalProblem::Sheet& sheet : junction.sheets) {
      Row row{{{sheet.segment + 1, 1.0}}, GLP_FX, 0.0};
      for (int l : sheet.lengths) row.terms.emplace_back(core[j].lengths[l], -1.0);
      if (sheet.hinged) {
        core[j].m.push_back(++columns);
        row.terms.emplace_back(columns, -2.0);
      }
      rows.push_back(row);
    }
    for (const auto& [a, b] : junction.bands) rows.push_back({{{a + 1, 1.0}, {b + 1, -1.0}}, GLP_FX, 0.0});
    for (std::size_t c = 0; c < junction.contours.size(); ++c) {
      core[j].square.push_back(++columns);
      double target = 0.0;
      Row above{{{columns, -1.0}}, GLP_UP, 0.0};  // d >= 4 side - sum
      Row below{{{columns, 1.0}}, GLP_LO, 0.0};   // d >= sum - 4 side
      for (int l : junction.sides[c]) {
        above.terms.emplace_back(core[j].lengths[l], 4.0);
        below.terms.emplace_back(core[j].lengths[l], 4.0);
      }
      for (int s : junction.contours[c]) {
        above.terms.emplace_back(s + 1, -1.0);
        below.terms.emplace_back(s + 1, -1.0);
        target += problem.target[s];
      }
      rows.push_back(above);
      rows.push_back(below);
      core[j].square_weight.push_back(0.25 / std::max(target, 1.0));
    }
  }
  for (const auto& ends : problem.equal_sides) {
    std::vector<std::pair<int, double>> terms;
    for (int e = 0; e < 2; ++e) {
      const auto [j, c] = ends[e];
      for (int l : problem.core_junctions[j].sides[c]) terms.emplace_back(core[j].lengths[l], e == 0 ? 1.0 : -1.0);
    }
    add_equality(rows, terms);  // one column twice (a loop) is summed
  }
  for (int b = 0; b < static_cast<int>(problem.contours.size()); ++b) {
    const auto& [first, second] = problem.contours[b];
    for (const auto* contour : {&first, &second}) {
      Row around{{}, GLP_LO, static_cast<double>(problem.minimum)};
      for (int s : *contour) around.terms.emplace_back(s + 1, 1.0);
      rows.push_back(around);
    }
    if (b == skip) continue;
    std::vector<std::pair<int, double>> terms;
    for (int s : first) terms.emplace_back(s + 1, 1.0);
    for (int s : second) terms.emplace_back(s + 1, -1.0);
    // A segment on both contours of one branch (a loop closing on itself) cancels out.
    add_equality(rows, terms);
  }

  std::unique_ptr<glp_prob, ProblemDeleter> lp(glp_create_prob());
  glp_set_obj_dir(lp.get(), GLP_MIN);
  glp_add_cols(lp.get(), columns);
  for (int s = 0; s < n; ++s) {
    glp_set_col_kind(lp.get(), s + 1, GLP_IV);
    glp_set_col_bnds(lp.get(), s + 1, GLP_LO, 1.0, 0.0);
    glp_set_col_bnds(lp.get(), n + s + 1, GLP_LO, 0.0, 0.0);
    glp_set_obj_coef(lp.get(), n + s + 1, 1.0 / std::max(problem.target[s], 1.0));
    if (half_count[s] > 0) {
      glp_set_col_kind(lp.get(), half_count[s], GLP_IV);
      glp_set_col_bnds(lp.get(), half_count[s], GLP_LO, 1.0, 0.0);
    }
  }
  for (const CoreColumns& junction : core) {
    for (int column : junction.m) {
      glp_set_col_kind(lp.get(), column, GLP_IV);
      glp_set_col_bnds(lp.get(), column, GLP_LO, 1.0, 0.0);
    }
    for (int column : junction.lengths) {
      glp_set_col_kind(lp.get(), column, GLP_IV);
      glp_set_col_bnds(lp.get(), column, GLP_LO, 1.0, 0.0);
    }
    for (std::size_t c = 0; c < junction.square.size(); ++c) {
      glp_set_col_bnds(lp.get(), junction.square[c], GLP_LO, 0.0, 0.0);
      glp_set_obj_coef(lp.get(), junction.square[c], junction.square_weight[c]);
    }
  }
  glp_add_rows(lp.get(), static_cast<int>(rows.size()));
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    glp_set_row_bnds(lp.get(), r + 1, rows[r].type, rows[r].bound, rows[r].bound);
    for (const auto& [column, coefficient] : rows[r].terms) {
      ia.push_back(r + 1);
      ja.push_back(column);
      ar.push_back(coefficient);
    }
  }
  glp_load_matrix(lp.get(), static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());

  glp_iocp parameters;
  glp_init_iocp(&parameters);
  parameters.presolve = GLP_ON;
  parameters.msg_lev = GLP_MSG_OFF;
  // Without cuts, trees of 26 or more branches ran into the time limit, and the counts then
  // depended on the machine's load.  Gomory and MIR cuts close the gap of 60-branch trees in
  // tens of milliseconds; the node limit makes any stop deterministic, the time limit is a last
  // guard.
  parameters.gmi_cuts = GLP_ON;
  parameters.mir_cuts = GLP_ON;
  parameters.cb_func = stop_after_nodes;
  parameters.tm_lim = 10000;  // ms
  parameters.mip_gap = 1e-3;  // a count off by one in a thousand deviations is as good
  const int code = glp_intopt(lp.get(), &parameters);
  if (code == GLP_ENOPFS || code == GLP_ENODFS) return std::nullopt;
  // Stopped at the gap, the node or the time limit, the best integer solution found is kept.
  const bool stopped_early = code == GLP_EMIPGAP || code == GLP_ETMLIM || code == GLP_ESTOP;
  const int status = code == 0 || stopped_early ? glp_mip_status(lp.get()) : GLP_UNDEF;
  if (status == GLP_NOFEAS) return std::nullopt;
  if (status != GLP_OPT && status != GLP_FEAS)
    throw SolverError(kStage, "GLPK did not solve the interval program of " + std::to_string(n) +
                                  " segments (glp_intopt code " + std::to_string(code) + ")");
  IntervalCounts counts;
  for (int s = 0; s < n; ++s)
    counts.segments.push_back(static_cast<int>(std::lround(glp_mip_col_val(lp.get(), s + 1))));
  for (const CoreColumns& junction : core) {
    counts.lengths.emplace_back();
    for (int column : junction.lengths)
      counts.lengths.back().push_back(static_cast<int>(std::lround(glp_mip_col_val(lp.get(), column))));
  }
  return counts;
}

}  // namespace

IntervalCounts solve_interval_counts(const IntervalProblem& problem) {
  const int n = static_cast<int>(problem.target.size());
  ensure(static_cast<int>(problem.even.size()) == n && problem.where.size() == problem.contours.size(), kStage,
         "interval program: " + std::to_string(n) + " targets, " + std::to_string(problem.even.size()) +
             " parity flags, " + std::to_string(problem.contours.size()) + " branches, " +
             std::to_string(problem.where.size()) + " places");
  ensure(n > 0 && !problem.contours.empty(), kStage, "interval program without segments or branches");
  for (const auto& contours : problem.contours)
    for (const auto& contour : contours) {
      ensure(!contour.empty(), kStage, "interval program: a contour without segments");
      std::vector<int> sorted = contour;
      std::sort(sorted.begin(), sorted.end());
      ensure(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(), kStage,
             "interval program: a segment twice on one contour");  // GLPK would abort on it
      for (int s : contour)
        ensure(s >= 0 && s < n, kStage, "interval program: segment " + std::to_string(s) + " of " + std::to_string(n));
    }
  const int junctions = static_cast<int>(problem.core_junctions.size());
  const auto check_segment = [n](int s) {
    ensure(s >= 0 && s < n, kStage, "interval program: core segment " + std::to_string(s) + " of " + std::to_string(n));
  };
  for (const IntervalProblem::CoreJunction& junction : problem.core_junctions) {
    const auto check_length = [&](int l) {
      ensure(l >= 0 && l < junction.lengths, kStage,
             "interval program: spine length " + std::to_string(l) + " of " + std::to_string(junction.lengths));
    };
    ensure(junction.lengths >= 1 && junction.sides.size() == junction.contours.size(), kStage,
           "interval program: a core junction of " + std::to_string(junction.lengths) + " spine lengths, " +
               std::to_string(junction.contours.size()) + " contours and " + std::to_string(junction.sides.size()) +
               " block sides");
    for (const IntervalProblem::Sheet& sheet : junction.sheets) {
      check_segment(sheet.segment);
      std::for_each(sheet.lengths.begin(), sheet.lengths.end(), check_length);
    }
    for (const auto& band : junction.bands) std::for_each(band.begin(), band.end(), check_segment);
    for (const std::vector<int>& contour : junction.contours)
      std::for_each(contour.begin(), contour.end(), check_segment);
    for (const std::vector<int>& side : junction.sides) std::for_each(side.begin(), side.end(), check_length);
  }
  for (const auto& ends : problem.equal_sides)
    for (const auto& [j, c] : ends)
      ensure(j >= 0 && j < junctions && c >= 0 && c < static_cast<int>(problem.core_junctions[j].contours.size()),
             kStage,
             "interval program: contour " + std::to_string(c) + " of core junction " + std::to_string(j) + " of " +
                 std::to_string(junctions));
  glp_term_out(GLP_OFF);
  if (auto count = solve(problem, -1)) return *count;
  for (int b = 0; b < static_cast<int>(problem.contours.size()); ++b)
    if (solve(problem, b))
      throw NotMeshableError(kStage, "no circumferential interval counts fit the junctions: " + problem.where[b] +
                                         " cannot have equal counts on both contours");
  throw NotMeshableError(kStage, "no circumferential interval counts fit the junctions (" + std::to_string(n) +
                                     " segments, " + std::to_string(problem.contours.size()) + " branches)");
}

}  // namespace tubemesh
