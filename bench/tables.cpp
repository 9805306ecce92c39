// SPDX-License-Identifier: GPL-3.0-or-later
// Our Tables 1 and 2: the whole pipeline, default options, on every file of ../shared/data/real
// (when present; those to refuse show their exit code and message) and on the built-in synthetic
// examples, one model at a time
// in a child process (so a failure is a row, not the end, and the peak memory is the model's own).
// Writes a Markdown table to stdout.  Run: make tables   (or build/bench/tubemesh_tables [DIR])
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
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

}  // namespace

int main(int argc, char** argv) {
  const fs::path real = argc > 1 ? fs::path(argv[1]) : fs::path(TUBEMESH_SHARED_DATA);
  const fs::path work = fs::temp_directory_path() / ("tubemesh_tables_" + std::to_string(getpid()));
  fs::create_directories(work);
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
  std::error_code ignored;
  fs::remove_all(work, ignored);
  return 0;
}
