// SPDX-License-Identifier: GPL-3.0-or-later
// Our Tables 1 and 2: the whole pipeline, default options, on every file of ../shared/data/real
// (when present; those to refuse show their exit code and message) and on the built-in synthetic
// examples, one model at a time in a child process (so a failure is a row, not the end, and the
// peak memory is the model's own); then how the time grows with the hexes on gmsh_cerebral.
// Writes Markdown tables to stdout.  Run: make tables   (or build/bench/tubemesh_tables [DIR]
// [--scaling], the latter for the scaling table alone)
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "child_process.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/synth/examples.h"

namespace {

using namespace tubemesh;
namespace fs = std::filesystem;

/// The files of the manifest with what each should give (its last column: "mesh..." or "refuse...").
std::vector<std::pair<std::string, std::string>> real_files(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  std::ifstream in(dir / "MANIFEST.tsv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    const auto last = line.rfind('\t');
    if (tab == std::string::npos || last == tab) continue;
    files.emplace_back(line.substr(0, tab), line.substr(last + 1));
  }
  return files;
}

std::string number(const nlohmann::json& value, const char* format) {
  if (!value.is_number()) return "–";
  char text[32];
  std::snprintf(text, sizeof text, format, value.get<double>());
  return text;
}

std::string percent(const nlohmann::json& value) {
  return value.is_number() ? number(100.0 * value.get<double>(), "%.2f") : "–";
}

void print_row(const std::string& name, const bench::ChildRun& run) {
  const nlohmann::json& r = run.report;
  if (run.exit_code != 0 || !r.is_object() || !r.contains("hex")) {
    std::string error = run.error;
    for (char& c : error)
      if (c == '|') c = '/';
    std::printf("| %s | exit %d: %s |||||||||||||||\n", name.c_str(), run.exit_code, error.c_str());
    return;
  }
  const auto& hex = r["hex"];
  const auto& sj = hex["scaled_jacobian"];
  const auto& t = r["timings_s"];
  std::printf("| %s | %s | %s | %s | %s | %s / %s / %s | %s |", name.c_str(),
              number(r["input"]["triangles"], "%.0f").c_str(), number(r["surface"]["control_quads"], "%.0f").c_str(),
              number(hex["count"], "%.0f").c_str(), percent(hex["hausdorff_relative"]).c_str(),
              number(sj["min"], "%.3f").c_str(), number(sj["median"], "%.3f").c_str(),
              number(sj["max"], "%.3f").c_str(), number(sj["fraction_above_0.5"], "%.3f").c_str());
  for (const char* stage :
       {"repair", "centerline", "decomposition", "parameterization", "quad", "surface", "hex", "total"})
    std::printf(" %s |", number(t[stage], "%.2f").c_str());
  std::printf(" %.0f |\n", run.peak_mb);
}

/// How the time grows with the hexes: gmsh_cerebral at three densities, two solid subdivision
/// steps (the middle one about the paper's 474k hexes), seconds per stage, and each stage's
/// growth against the hexes' from the coarsest.
void print_scaling(const fs::path& real, const fs::path& work) {
  const fs::path input = real / "gmsh_cerebral.stl";
  if (!fs::exists(input)) return;
  struct Point {
    double density;
    nlohmann::json report;
  };
  std::vector<Point> points;
  for (const double density : {0.7, 1.0, 1.4}) {
    PipelineOptions options;
    options.parameterization.circumferential = 10;
    options.parameterization.density = density;
    options.hex.levels = 2;
    options.hex.max_hexes = 5'000'000;  // the densest row is about 2.9M hexes, past the default cap
    char name[64];
    std::snprintf(name, sizeof name, "scaling_%.2f", density);
    const bench::ChildRun run = bench::run_pipeline_child(input, work / name, options);
    if (run.exit_code != 0 || !run.report.contains("hex")) {
      std::printf("\nScaling: density %.2f failed (exit %d): %s\n", density, run.exit_code, run.error.c_str());
      return;
    }
    points.push_back({density, run.report});
  }
  const char* stages[] = {"repair", "centerline", "decomposition", "parameterization",
                          "quad",   "surface",    "hex",           "total"};
  std::printf(
      "\nScaling: gmsh_cerebral.stl, --circumferential 10 --levels 2 --max-hexes 5000000, three densities; seconds "
      "per stage, and "
      "in brackets each one's growth over the first row's against the hexes' (below 1: slower than linear)\n\n"
      "| density | quads | hexes | hexes x |");
  for (const char* stage : stages) std::printf(" %s s |", stage);
  std::printf("\n|---|---|---|---|");
  for (std::size_t i = 0; i < std::size(stages); ++i) std::printf("---|");
  std::printf("\n");
  const double first_hexes = points.front().report["hex"]["count"].get<double>();
  for (const Point& point : points) {
    const auto& t = point.report["timings_s"];
    const double hexes = point.report["hex"]["count"].get<double>();
    const double growth = hexes / first_hexes;
    std::printf("| %.2f | %s | %.0f | %.2f |", point.density,
                number(point.report["surface"]["control_quads"], "%.0f").c_str(), hexes, growth);
    for (const char* stage : stages) {
      const double seconds = t[stage].get<double>();
      const double first = points.front().report["timings_s"][stage].get<double>();
      std::printf(" %.2f (%.2f) |", seconds, first > 0.0 ? seconds / first / growth : 0.0);
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  // tubemesh_tables [DATA_DIR] [--scaling]: --scaling prints only the scaling table.
  bool scaling_only = false;
  fs::path real = TUBEMESH_SHARED_DATA;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--scaling")
      scaling_only = true;
    else
      real = argv[i];
  }
  const fs::path work = fs::temp_directory_path() / ("tubemesh_tables_" + std::to_string(getpid()));
  fs::create_directories(work);
  if (scaling_only) {
    print_scaling(real, work);
    std::error_code ignored;
    fs::remove_all(work, ignored);
    return 0;
  }
  std::printf(
      "| model | input triangles | quads | hexes | max rel. distance %% | scaled Jacobian min / median / max | "
      "above 0.5 | repair s | centerline s | decomposition s | parameterization s | quad s | surface s | hex s | "
      "total s | peak MB |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  if (fs::exists(real / "MANIFEST.tsv"))
    for (const auto& [file, expect] : real_files(real)) {
      const bool refuse = expect.rfind("refuse", 0) == 0;
      print_row(refuse ? file + " (to refuse)" : file, bench::run_pipeline_child(real / file, work / file));
      std::fflush(stdout);
    }
  else
    std::fprintf(stderr, "tubemesh_tables: %s has no MANIFEST.tsv; only the synthetic examples\n", real.c_str());
  for (const std::string& name : synth::example_names()) {
    if (name == "random") continue;
    const fs::path input = work / (name + ".stl");
    write_stl(input, synth::make_example(name).surface);
    print_row("synthetic " + name, bench::run_pipeline_child(input, work / name));
    std::fflush(stdout);
  }
  for (const unsigned seed : {1u, 2u, 3u}) {
    synth::ExampleOptions options;
    options.seed = seed;
    options.branches = 10 * static_cast<int>(seed);
    const std::string name =
        "random seed " + std::to_string(seed) + ", " + std::to_string(options.branches) + " branches";
    const fs::path input = work / ("random" + std::to_string(seed) + ".stl");
    write_stl(input, synth::make_example("random", options).surface);
    print_row("synthetic " + name, bench::run_pipeline_child(input, work / ("random" + std::to_string(seed))));
    std::fflush(stdout);
  }
  print_scaling(real, work);
  std::error_code ignored;
  fs::remove_all(work, ignored);
  return 0;
}
