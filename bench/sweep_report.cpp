// SPDX-License-Identifier: GPL-3.0-or-later
#include "sweep_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <numeric>

#include "tubemesh/core/error.h"
#include "tubemesh/io/read_cells.h"
#include "tubemesh/quality/scaled_jacobian.h"

namespace tubemesh::bench {

namespace {

std::vector<std::vector<int>> neighbours(const CenterlineGraph& g) {
  std::vector<std::vector<int>> n(g.nodes.size());
  for (const auto& [a, b] : g.edges) {
    n[static_cast<std::size_t>(a)].push_back(b);
    n[static_cast<std::size_t>(b)].push_back(a);
  }
  return n;
}

std::string plural(int n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string format(const char* spec, double value) {
  char text[64];
  std::snprintf(text, sizeof text, spec, value);
  return text;
}

double number(const nlohmann::json& j, const char* a, const char* b = nullptr, const char* c = nullptr) {
  const nlohmann::json* x = &j;
  for (const char* key : {a, b, c}) {
    if (key == nullptr) break;
    if (!x->is_object() || !x->contains(key)) return NAN;
    x = &(*x)[key];
  }
  return x->is_number() ? x->get<double>() : NAN;
}

// The stage reports: report.json's when the run finished, else the "tubemesh: STAGE: {...}" lines
// of its log; and the log's warnings.
nlohmann::json stage_reports(const ChildRun& run, const std::filesystem::path& log, std::vector<std::string>& warnings,
                             double& parameterization_s) {
  nlohmann::json stages = run.report.is_object() ? run.report : nlohmann::json::object();
  std::ifstream in(log);
  std::string line;
  const std::string prefix = "tubemesh: ";
  while (std::getline(in, line)) {
    const std::string timed = prefix + "parameterization done in ";
    if (line.rfind(timed, 0) == 0) parameterization_s = std::atof(line.c_str() + timed.size());
    if (line.rfind(prefix + "warning: ", 0) == 0) {
      warnings.push_back(line.substr(prefix.size() + 9));
      continue;
    }
    if (run.report.is_object() || line.rfind(prefix, 0) != 0) continue;
    const auto colon = line.find(": {", prefix.size());
    if (colon == std::string::npos) continue;
    const nlohmann::json parsed = nlohmann::json::parse(line.substr(colon + 2), nullptr, false);
    if (!parsed.is_discarded()) stages[line.substr(prefix.size(), colon - prefix.size())] = parsed;
  }
  return stages;
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return NAN;
  const double at = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(at));
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (at - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

std::vector<double> sorted_values(const std::vector<TreeRun>& trees, const std::function<double(const TreeRun&)>& f) {
  std::vector<double> v;
  for (const TreeRun& t : trees) {
    const double x = f(t);
    if (std::isfinite(x)) v.push_back(x);
  }
  std::sort(v.begin(), v.end());
  return v;
}

std::string range(const std::vector<double>& v, const char* spec) {
  if (v.empty()) return "–";
  return format(spec, v.front()) + " / " + format(spec, quantile(v, 0.5)) + " / " + format(spec, v.back());
}

std::string table_cell(std::string text) {
  for (char& c : text)
    if (c == '|' || c == '\n') c = c == '|' ? '/' : ' ';
  return text;
}

double min_sj(const TreeRun& t) {
  return number(t.run.report, "hex", "scaled_jacobian", "min");
}

// Node -> aneurysm stubs leaving it: each blind end's stub walked back to its first key node.
std::map<int, int> aneurysm_stubs(const CenterlineGraph& truth, const std::vector<std::vector<int>>& n) {
  std::map<int, int> stubs_at;
  for (int v = 0; v < static_cast<int>(truth.nodes.size()); ++v) {
    if (truth.nodes[static_cast<std::size_t>(v)].type != NodeType::blind_end) continue;
    int previous = v, at = n[static_cast<std::size_t>(v)].front();
    while (truth.nodes[static_cast<std::size_t>(at)].type == NodeType::regular) {
      const auto& next = n[static_cast<std::size_t>(at)];
      const int step = next[0] == previous ? next[1] : next[0];
      previous = at, at = step;
    }
    ++stubs_at[at];
  }
  return stubs_at;
}

// What a key node of the true centerline is: "5-way split", "2-way split + aneurysm", ...
std::string key_node_name(const CenterlineGraph& truth, int v, const std::vector<std::vector<int>>& n,
                          const std::map<int, int>& stubs_at) {
  switch (truth.nodes[static_cast<std::size_t>(v)].type) {
    case NodeType::vessel_end:
      return "vessel end";
    case NodeType::blind_end:
      return "aneurysm dome";
    case NodeType::regular:
      return "branch";
    case NodeType::junction:
      break;
  }
  const int stubs = stubs_at.count(v) > 0 ? stubs_at.at(v) : 0;
  const int others = static_cast<int>(n[static_cast<std::size_t>(v)].size()) - stubs;
  if (others == 2) return "side-aneurysm neck";
  return std::to_string(others - 1) + "-way split" + (stubs > 0 ? " + aneurysm" : "");
}

// Where the inverted hexes are: grouped by the nearest key node of the true centerline.
std::string locate_inverted(const CenterlineGraph& truth, const std::filesystem::path& hex_file) {
  CellMesh mesh;
  try {
    mesh = read_cell_mesh(hex_file);
  } catch (const Error& e) {
    return std::string("cannot read ") + hex_file.string() + ": " + e.what();
  }
  const std::vector<double> sj = scaled_jacobians(mesh.hexes);
  const auto n = neighbours(truth);
  const std::map<int, int> stubs_at = aneurysm_stubs(truth, n);
  struct Near {
    int hexes = 0;
    double worst = 1.0, farthest = 0.0;  // farthest: distance over the node's radius
  };
  std::map<int, Near> near;
  for (std::size_t h = 0; h < sj.size(); ++h) {
    if (sj[h] > 0.0) continue;
    Vec3 centre = Vec3::Zero();
    for (int p : mesh.hexes.hexes[h]) centre += mesh.hexes.points[static_cast<std::size_t>(p)];
    centre /= 8.0;
    int best = -1;
    double distance = INFINITY;
    for (int v = 0; v < static_cast<int>(truth.nodes.size()); ++v) {
      if (truth.nodes[static_cast<std::size_t>(v)].type == NodeType::regular) continue;
      const double d = (truth.nodes[static_cast<std::size_t>(v)].position - centre).norm();
      if (d < distance) distance = d, best = v;
    }
    Near& x = near[best];
    ++x.hexes;
    x.worst = std::min(x.worst, sj[h]);
    x.farthest = std::max(x.farthest, distance / truth.nodes[static_cast<std::size_t>(best)].radius);
  }
  std::string text;
  for (const auto& [v, x] : near) {
    const Vec3& p = truth.nodes[static_cast<std::size_t>(v)].position;
    text += (text.empty() ? "" : "; ") + std::to_string(x.hexes) + " at the " + key_node_name(truth, v, n, stubs_at) +
            " (" + format("%.2f", p.x()) + ", " + format("%.2f", p.y()) + ", " + format("%.2f", p.z()) + "), within " +
            format("%.1f", x.farthest) + " r, worst " + format("%.3f", x.worst);
  }
  return text;
}

}  // namespace

std::string TreeFeatures::text() const {
  std::string s;
  for (auto it = splits.rbegin(); it != splits.rend(); ++it)
    if (it->first >= 3)
      s += (s.empty() ? "" : ", ") + std::to_string(it->first) + "-way x" + std::to_string(it->second);
  if (s.empty()) s = "binary";
  if (loops > 0) s += ", " + plural(loops, "loop", "loops");
  const int aneurysms = bifurcation_aneurysms + side_aneurysms;
  if (aneurysms > 0) {
    s += ", " + plural(aneurysms, "aneurysm", "aneurysms") + " (";
    if (bifurcation_aneurysms > 0) s += std::to_string(bifurcation_aneurysms) + " bif.";
    if (bifurcation_aneurysms > 0 && side_aneurysms > 0) s += " + ";
    if (side_aneurysms > 0) s += std::to_string(side_aneurysms) + " side";
    s += ")";
  }
  return s;
}

TreeFeatures tree_features(const CenterlineGraph& truth) {
  TreeFeatures f;
  f.branches = branch_count(truth);
  f.loops = loop_count(truth);
  const auto n = neighbours(truth);
  const std::map<int, int> stubs_at = aneurysm_stubs(truth, n);
  for (int v = 0; v < static_cast<int>(truth.nodes.size()); ++v) {
    if (truth.nodes[static_cast<std::size_t>(v)].type != NodeType::junction) continue;
    const int stubs = stubs_at.count(v) > 0 ? stubs_at.at(v) : 0;
    const int others = static_cast<int>(n[static_cast<std::size_t>(v)].size()) - stubs;
    // A side aneurysm's node joins the two halves of a branch; a split has one parent.
    if (others == 2)
      f.side_aneurysms += stubs;
    else
      f.bifurcation_aneurysms += stubs;
    if (others >= 3) ++f.splits[others - 1];
  }
  return f;
}

void diagnose(TreeRun& tree, const CenterlineGraph& truth, const std::filesystem::path& dir) {
  const nlohmann::json stages = stage_reports(tree.run, dir / "log.txt", tree.warnings, tree.parameterization_s);
  const double hex_inverted = number(stages, "hex", "inverted");
  if (tree.run.exit_code == 0 && std::isfinite(hex_inverted)) tree.inverted = static_cast<int>(hex_inverted);
  if (tree.run.report.is_object() && tree.run.report.contains("defects"))
    for (const auto& defect : tree.run.report["defects"]) tree.defects.push_back(defect.get<std::string>());
  if (stages.contains("centerline")) {
    const nlohmann::json& c = stages["centerline"];
    const int branches = static_cast<int>(number(c, "branches")), loops = static_cast<int>(number(c, "loops")),
              blind = static_cast<int>(number(c, "blind_ends"));
    const int true_blind = node_count(truth, NodeType::blind_end);
    tree.centerline_differs = branches != branch_count(truth) || loops != loop_count(truth) || blind != true_blind;
    if (tree.centerline_differs)
      tree.signs.push_back("centerline: " + std::to_string(branches) + " branches, " + std::to_string(loops) +
                           " loops, " + std::to_string(blind) + " blind ends (true " +
                           std::to_string(branch_count(truth)) + ", " + std::to_string(loop_count(truth)) + ", " +
                           std::to_string(true_blind) + ")");
  }
  for (const std::string& w : tree.warnings)
    if (w.rfind("decomposition:", 0) == 0) tree.signs.push_back(w);
  for (const char* stage : {"quad", "surface", "hex"}) {
    if (!stages.contains(stage)) continue;
    const double inverted = number(stages, stage, "inverted"), least = number(stages, stage, "scaled_jacobian", "min");
    if (inverted > 0 || least <= 0.0)
      tree.signs.push_back(std::string(stage) + ": " + format("%.0f", inverted) + " of " +
                           format("%.0f", number(stages, stage, "count")) + " inverted, min SJ " +
                           format("%.3f", least));
  }
  if (tree.inverted > 0) tree.signs.push_back("inverted hexes: " + locate_inverted(truth, dir / "hex.vtu"));
  if (tree.run.exit_code != 0) {
    const char* reached = stages.contains("surface")      ? "surface"
                          : stages.contains("quad")       ? "quad"
                          : stages.contains("centerline") ? "centerline"
                                                          : "nothing";
    tree.signs.push_back(std::string("last stage report: ") + reached);
  }
}

std::string progress_line(const TreeRun& tree) {
  std::string line = "seed " + std::to_string(tree.options.seed) + ", " + std::to_string(tree.options.branches) +
                     " branches, " + tree.features.text() + ": ";
  if (tree.run.exit_code != 0)
    return line + "FAILED exit " + std::to_string(tree.run.exit_code) + ": " + tree.run.error;
  line += tree.inverted == 0 ? "ok" : "FAILED " + std::to_string(tree.inverted) + " inverted hexes";
  if (!tree.defects.empty())
    line += " (" + std::to_string(tree.defects.size()) + " defect(s): " + tree.defects[0] + ")";
  line += ", min SJ " + format("%.3f", min_sj(tree)) + ", " + format("%.1f s", tree.run.seconds);
  return line;
}

namespace {

void print_groups(const std::vector<TreeRun>& trees) {
  struct Group {
    std::string name;
    std::function<bool(const TreeRun&)> in;
  };
  const std::vector<Group> groups{
      {"all", [](const TreeRun&) { return true; }},
      {"largest split 2 or 3 children", [](const TreeRun& t) { return t.features.largest_split() <= 3; }},
      {"largest split 4 children", [](const TreeRun& t) { return t.features.largest_split() == 4; }},
      {"largest split 5 children", [](const TreeRun& t) { return t.features.largest_split() == 5; }},
      {"with loops", [](const TreeRun& t) { return t.features.loops > 0; }},
      {"with a bifurcation aneurysm", [](const TreeRun& t) { return t.features.bifurcation_aneurysms > 0; }},
      {"with a side aneurysm", [](const TreeRun& t) { return t.features.side_aneurysms > 0; }},
      {"no loop, no aneurysm",
       [](const TreeRun& t) {
         return t.features.loops == 0 && t.features.bifurcation_aneurysms + t.features.side_aneurysms == 0;
       }},
      {"5 to 20 branches", [](const TreeRun& t) { return t.options.branches <= 20; }},
      {"21 to 40 branches", [](const TreeRun& t) { return t.options.branches > 20 && t.options.branches <= 40; }},
      {"41 to 60 branches", [](const TreeRun& t) { return t.options.branches > 40; }},
  };
  std::printf("| trees | count | success | median min SJ |\n|---|---|---|---|\n");
  for (const Group& g : groups) {
    std::vector<TreeRun> members;
    std::copy_if(trees.begin(), trees.end(), std::back_inserter(members), g.in);
    const auto ok = std::count_if(members.begin(), members.end(), [](const TreeRun& t) { return t.success(); });
    std::printf("| %s | %zu | %ld (%s %%) | %s |\n", g.name.c_str(), members.size(), static_cast<long>(ok),
                members.empty()
                    ? "–"
                    : format("%.1f", 100.0 * static_cast<double>(ok) / static_cast<double>(members.size())).c_str(),
                format("%.3f", quantile(sorted_values(members, min_sj), 0.5)).c_str());
  }
}

void print_histogram(const std::vector<double>& values) {
  std::vector<int> bins(11, 0);  // <= 0, then tenths
  for (double x : values) ++bins[x <= 0.0 ? 0 : static_cast<std::size_t>(std::min(10.0, std::ceil(x * 10.0)))];
  const int most = std::max(1, *std::max_element(bins.begin(), bins.end()));
  std::printf("```\n");
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const std::string label = b == 0 ? "<= 0"
                                     : format("%.1f", 0.1 * static_cast<double>(b - 1)) + " - " +
                                           format("%.1f", 0.1 * static_cast<double>(b));
    std::printf("%9s | %4d %s\n", label.c_str(), bins[b],
                std::string(static_cast<std::size_t>(50 * bins[b] / most), '#').c_str());
  }
  std::printf("```\n\n");
}

}  // namespace

void write_tree_table(const std::vector<TreeRun>& trees, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "seed\tbranches\tmax_furcation\tloops\taneurysms\tfeatures\texit\tstage\tinverted\tmin_sj\tmedian_sj\t"
         "distance_percent\thexes\tparameterization_s\twall_s\tpeak_mb\terror\n";
  for (const TreeRun& t : trees) {
    const nlohmann::json& r = t.run.report;
    out << t.options.seed << '\t' << t.options.branches << '\t' << t.options.max_furcation << '\t' << t.options.loops
        << '\t' << t.options.aneurysms << '\t' << t.features.text() << '\t' << t.run.exit_code << '\t' << t.run.stage
        << '\t' << t.inverted << '\t' << number(r, "hex", "scaled_jacobian", "min") << '\t'
        << number(r, "hex", "scaled_jacobian", "median") << '\t' << 100.0 * number(r, "hex", "hausdorff_relative")
        << '\t' << number(r, "hex", "count") << '\t' << t.parameterization_s << '\t' << t.run.seconds << '\t'
        << t.run.peak_mb << '\t' << table_cell(t.run.error) << '\n';
  }
}

void print_summary(const std::vector<TreeRun>& trees, const std::filesystem::path& kept, int jobs) {
  const auto count = static_cast<double>(trees.size());
  const auto ok = std::count_if(trees.begin(), trees.end(), [](const TreeRun& t) { return t.success(); });
  const auto meshed = std::count_if(trees.begin(), trees.end(), [](const TreeRun& t) { return t.run.exit_code == 0; });
  std::printf("# Robustness sweep: %zu random trees, seeds %u to %u\n\n", trees.size(), trees.front().options.seed,
              trees.back().options.seed);
  std::printf(
      "Seed S: `tubemesh example random --seed S --branches B` with B = 5 + 23 (S - 1) mod 56 and the features "
      "chosen from the seed, then `tubemesh mesh` with default options (each tree in its own process, %d at a "
      "time). Success: exit code 0 and no hex with scaled Jacobian <= 0.\n\n",
      jobs);
  std::map<int, int> with_split;
  int loops = 0, bif = 0, side = 0;
  for (const TreeRun& t : trees) {
    for (const auto& [children, n] : t.features.splits) ++with_split[children];
    loops += t.features.loops > 0 ? 1 : 0;
    bif += t.features.bifurcation_aneurysms > 0 ? 1 : 0;
    side += t.features.side_aneurysms > 0 ? 1 : 0;
  }
  std::printf("An n-way split: a junction of one parent and n children (valence n + 1), aneurysm stubs aside.\n\n");
  std::printf(
      "The set: trees with a 3-way split %d, 4-way %d, 5-way %d; with loops %d; with aneurysms at a "
      "bifurcation %d, on a branch side %d.\n\n",
      with_split[3], with_split[4], with_split[5], loops, bif, side);
  std::printf("**Success: %ld of %zu (%.1f %%)**; meshed (exit 0) %ld, of which with inverted hexes %ld.\n\n",
              static_cast<long>(ok), trees.size(), 100.0 * static_cast<double>(ok) / count, static_cast<long>(meshed),
              static_cast<long>(meshed - ok));
  std::printf("Meshed with defects (what `tubemesh mesh` exits 4 for, inverted hexes included): %ld.\n\n",
              static_cast<long>(std::count_if(trees.begin(), trees.end(), [](const TreeRun& t) {
                return t.run.exit_code == 0 && !t.defects.empty();
              })));
  print_groups(trees);
  const std::vector<double> mins = sorted_values(trees, min_sj);
  std::printf("\n## Minimum scaled Jacobian per tree (%zu meshed trees)\n\n", mins.size());
  std::printf("| min | 1 %% | 5 %% | 25 %% | median | 75 %% | max |\n|---|---|---|---|---|---|---|\n|");
  for (double q : {0.0, 0.01, 0.05, 0.25, 0.5, 0.75, 1.0})
    std::printf(" %s |", format("%.3f", quantile(mins, q)).c_str());
  std::printf("\n\n");
  print_histogram(mins);
  std::printf("| per tree, min / median / max | |\n|---|---|\n");
  std::printf(
      "| median scaled Jacobian | %s |\n",
      range(sorted_values(trees,
                          [](const TreeRun& t) { return number(t.run.report, "hex", "scaled_jacobian", "median"); }),
            "%.3f")
          .c_str());
  std::printf(
      "| hex wall distance, %% of the diagonal | %s |\n",
      range(sorted_values(trees,
                          [](const TreeRun& t) { return 100.0 * number(t.run.report, "hex", "hausdorff_relative"); }),
            "%.3f")
          .c_str());
  std::printf("| hexes | %s |\n",
              range(sorted_values(trees, [](const TreeRun& t) { return number(t.run.report, "hex", "count"); }), "%.0f")
                  .c_str());
  std::printf(
      "| pipeline s (report total) | %s |\n",
      range(sorted_values(trees, [](const TreeRun& t) { return number(t.run.report, "timings_s", "total"); }), "%.1f")
          .c_str());
  const std::vector<double> walls = sorted_values(trees, [](const TreeRun& t) { return t.run.seconds; });
  std::printf("| wall s (tree generation + pipeline) | %s |\n", range(walls, "%.1f").c_str());
  std::printf("| peak MB | %s |\n\n",
              range(sorted_values(trees, [](const TreeRun& t) { return t.run.peak_mb; }), "%.0f").c_str());
  std::printf("Total wall time %.0f s.\n\n", std::accumulate(walls.begin(), walls.end(), 0.0));

  std::printf("## Failures (%ld; their folders in %s)\n\n", static_cast<long>(trees.size()) - static_cast<long>(ok),
              kept.c_str());
  std::printf(
      "| seed | branches | features | exit | stage | message, or inverted hexes | signs, stage by stage |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const TreeRun& t : trees) {
    if (t.success()) continue;
    std::string signs;
    for (const std::string& s : t.signs) signs += (signs.empty() ? "" : "; ") + s;
    const std::string what = t.run.exit_code != 0 ? t.run.error
                                                  : std::to_string(t.inverted) + " of " +
                                                        format("%.0f", number(t.run.report, "hex", "count")) +
                                                        " hexes inverted, min SJ " + format("%.3f", min_sj(t));
    std::printf("| %u | %d | %s | %d | %s | %s | %s |\n", t.options.seed, t.options.branches, t.features.text().c_str(),
                t.run.exit_code, t.run.exit_code != 0 ? t.run.stage.c_str() : "hex", table_cell(what).c_str(),
                table_cell(signs).c_str());
  }
  std::printf("\n## Meshed trees with defects\n\n| seed | defects |\n|---|---|\n");
  for (const TreeRun& t : trees) {
    if (t.run.exit_code != 0 || t.defects.empty()) continue;
    std::string all;
    for (const std::string& d : t.defects) all += (all.empty() ? "" : "; ") + d;
    std::printf("| %u | %s |\n", t.options.seed, table_cell(all).c_str());
  }
  std::printf("\n## Trees whose extracted centerline differs from the true one\n\n");
  std::string seeds;
  for (const TreeRun& t : trees)
    if (t.centerline_differs)
      seeds += (seeds.empty() ? "" : ", ") + std::to_string(t.options.seed) + (t.success() ? "" : " (failed)");
  std::printf("%s\n\n## Interval programs stopped by GLPK's 10 s time limit\n\n",
              seeds.empty() ? "None." : seeds.c_str());
  std::string limited;
  for (const TreeRun& t : trees)
    if (t.parameterization_s >= 9.9)
      limited += (limited.empty() ? "" : ", ") + std::to_string(t.options.seed) + " (" +
                 format("%.1f s", t.parameterization_s) + (t.success() ? "" : ", failed") + ")";
  std::printf(
      "Parameterization at 9.9 s or more, whose interval counts then depend on the machine's speed and load: "
      "%s\n\n## Warnings\n\n",
      limited.empty() ? "none" : limited.c_str());
  std::map<std::string, std::vector<unsigned>> kinds;  // first words of a warning -> seeds
  for (const TreeRun& t : trees)
    for (const std::string& w : t.warnings) {
      auto& list = kinds[w.substr(0, std::min(w.find_first_of("0123456789"), std::size_t{48}))];
      if (list.empty() || list.back() != t.options.seed) list.push_back(t.options.seed);
    }
  if (kinds.empty()) std::printf("None.\n");
  for (const auto& [kind, list] : kinds) {
    std::string s;
    for (unsigned seed : list) s += (s.empty() ? "" : ", ") + std::to_string(seed);
    std::printf("- `%s...`: %zu trees (seeds %s)\n", kind.c_str(), list.size(), s.c_str());
  }
}

}  // namespace tubemesh::bench
