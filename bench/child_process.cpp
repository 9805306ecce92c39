// SPDX-License-Identifier: GPL-3.0-or-later
#include "child_process.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "tubemesh/core/batch_allocation.h"
#include "tubemesh/core/error.h"
#include "tubemesh/core/progress.h"
#include "tubemesh/pipeline/pipeline.h"

namespace tubemesh::bench {

namespace fs = std::filesystem;

namespace {

fs::path error_file(const fs::path& output) {
  return output / "error.txt";
}

// The exit code of the command line for what `job` throws, and the error's stage and message.
int run_job(const std::function<void()>& job, std::string& stage, std::string& what) {
  try {
    job();
    return 0;
  } catch (...) {
    Failure failure = current_failure();
    stage = std::move(failure.stage);
    what = std::move(failure.message);
    return failure.exit_code;
  }
}

}  // namespace

pid_t start_child(const std::function<void()>& job, const fs::path& output) {
  std::fflush(nullptr);  // else the child would write the parent's pending output again
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    tubemesh::use_batch_allocation();  // as the CLI does
    std::string stage, what;
    const int code = run_job(job, stage, what);
    std::error_code ignored;
    fs::create_directories(output, ignored);
    std::ofstream(error_file(output)) << stage << '\n' << what;
    std::fflush(nullptr);  // _Exit does not
    std::_Exit(code);
  }
  return child;
}

pid_t wait_any_child(int& status, double& peak_mb) {
  rusage usage{};
  const pid_t pid = wait4(-1, &status, 0, &usage);
  peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  return pid;
}

ChildRun finish_child(int status, double peak_mb, double seconds, const fs::path& output) {
  ChildRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.peak_mb = peak_mb;
  run.seconds = seconds;
  std::ifstream error_in(error_file(output));
  std::getline(error_in, run.stage);
  run.error.assign(std::istreambuf_iterator<char>(error_in), std::istreambuf_iterator<char>());
  if (run.exit_code != 0 && run.error.empty())
    run.error = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) : "no message";
  std::ifstream report_in(output / "report.json");
  if (report_in) run.report = nlohmann::json::parse(report_in, nullptr, false);
  return run;
}

ChildRun run_pipeline_child(const fs::path& input, const fs::path& output, const PipelineOptions& options) {
  const Stopwatch clock;
  const pid_t child = start_child(
      [&] {
        Progress quiet(true);
        run_pipeline(input, output, options, quiet);
      },
      output);
  int status = 0;
  rusage usage{};
  wait4(child, &status, 0, &usage);
  return finish_child(status, static_cast<double>(usage.ru_maxrss) / 1024.0, clock.seconds(), output);
}

}  // namespace tubemesh::bench
