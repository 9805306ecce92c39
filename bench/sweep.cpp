// SPDX-License-Identifier: GPL-3.0-or-later
// The robustness sweep (issue 8): random trees, seeds 1 to 200, 5 to 60 branches, splits into up to
// five children, some loops and aneurysms, each generated and meshed with default options in its
// own process (J at a time); a Markdown summary on stdout, a progress line per tree on stderr, the
// folders of the failures (input, true centerline, log, outputs) and a table of every tree
// (sweep.tsv) kept.
// Run: make sweep   (or build/bench/tubemesh_sweep [--first S] [--count N] [--jobs J] [--keep DIR] [--keep-all])
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "child_process.h"
#include "sweep_report.h"
#include "tubemesh/core/error.h"
#include "tubemesh/core/progress.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/pipeline/pipeline.h"

namespace {

using namespace tubemesh;
namespace fs = std::filesystem;

struct Args {
  unsigned first = 1;
  int count = 200;
  int jobs = 1;
  fs::path keep = fs::temp_directory_path() / "sweep-fail";
  bool keep_all = false;  // the folders of the successes too
};

// The child: the tree, its true centerline, the pipeline; its progress lines go to log.txt.
void mesh_tree(const synth::ExampleOptions& options, const fs::path& dir) {
  if (std::freopen((dir / "log.txt").c_str(), "w", stderr) == nullptr) std::_Exit(1);
  std::setvbuf(stderr, nullptr, _IONBF, 0);  // line by line, as on a terminal
  Progress progress(false);
  const Stopwatch clock;
  const synth::Example example = synth::make_example("random", options);
  write_stl(dir / "input.stl", example.surface);
  write_vtp(dir / "true_centerline.vtp", example.centerline);
  progress.note("example: " + std::to_string(example.surface.triangles.size()) + " triangles in " +
                std::to_string(clock.seconds()) + " s");
  run_pipeline(dir / "input.stl", dir, PipelineOptions{}, progress);
}

int usage(const char* problem) {
  std::fprintf(stderr,
               "tubemesh_sweep: %s\nusage: tubemesh_sweep [--first SEED (1)] [--count N (200)] [--jobs J (1)] "
               "[--keep DIR (%s)] [--keep-all]\n",
               problem, Args{}.keep.c_str());
  return 2;
}

bool parse(int argc, char** argv, Args& args) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--keep-all") {
      args.keep_all = true;
      continue;
    }
    if (i + 1 >= argc) return false;
    const std::string value = argv[++i];
    char* end = nullptr;
    const long n = std::strtol(value.c_str(), &end, 10);
    const bool integer = *end == '\0' && !value.empty();
    if (flag == "--first" && integer && n >= 1)
      args.first = static_cast<unsigned>(n);
    else if (flag == "--count" && integer && n >= 1 && n <= 100000)
      args.count = static_cast<int>(n);
    else if (flag == "--jobs" && integer && n >= 1 && n <= 64)
      args.jobs = static_cast<int>(n);
    else if (flag == "--keep")
      args.keep = value;
    else
      return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!parse(argc, argv, args)) return usage("bad arguments");
  const fs::path work = fs::temp_directory_path() / ("tubemesh_sweep_" + std::to_string(getpid()));
  fs::create_directories(work);
  fs::create_directories(args.keep);
  std::vector<bench::TreeRun> trees(static_cast<std::size_t>(args.count));
  std::vector<CenterlineGraph> truths(trees.size());
  for (std::size_t i = 0; i < trees.size(); ++i) {
    trees[i].options = synth::sweep_tree(args.first + static_cast<unsigned>(i));
    try {
      truths[i] = synth::example_centerline("random", trees[i].options);
      trees[i].features = bench::tree_features(truths[i]);
    } catch (const Error&) {
      // The child meets the same error making the tree and reports it as the example stage's.
    }
  }
  struct Running {
    std::size_t index;
    Stopwatch clock;
  };
  std::map<pid_t, Running> running;
  std::size_t next = 0, done = 0;
  auto folder = [&](std::size_t i) { return work / ("seed-" + std::to_string(trees[i].options.seed)); };
  while (done < trees.size()) {
    while (next < trees.size() && static_cast<int>(running.size()) < args.jobs) {
      const fs::path dir = folder(next);
      fs::create_directories(dir);
      const synth::ExampleOptions options = trees[next].options;
      running.emplace(bench::start_child([&] { mesh_tree(options, dir); }, dir), Running{next, {}});
      ++next;
    }
    int status = 0;
    double peak_mb = 0.0;
    const pid_t pid = bench::wait_any_child(status, peak_mb);
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t i = it->second.index;
    const fs::path dir = folder(i);
    bench::TreeRun& tree = trees[i];
    tree.run = bench::finish_child(status, peak_mb, it->second.clock.seconds(), dir);
    running.erase(it);
    bench::diagnose(tree, truths[i], dir);
    ++done;
    std::fprintf(stderr, "tubemesh_sweep [%zu/%zu] %s\n", done, trees.size(), bench::progress_line(tree).c_str());
    std::error_code ignored;
    if (tree.success() && !args.keep_all) {
      fs::remove_all(dir, ignored);
    } else {
      const fs::path kept = args.keep / dir.filename();
      fs::remove_all(kept, ignored);
      fs::rename(dir, kept, ignored);
      if (ignored) fs::copy(dir, kept, fs::copy_options::recursive, ignored);
      fs::remove_all(dir, ignored);
    }
  }
  std::error_code ignored;
  fs::remove_all(work, ignored);
  bench::write_tree_table(trees, args.keep / "sweep.tsv");
  bench::print_summary(trees, args.keep, args.jobs);
  return 0;
}
