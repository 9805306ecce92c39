// SPDX-License-Identifier: GPL-3.0-or-later
// The bench programs' child processes: each job runs in a fork, so that a failure is a row of the
// table rather than the end of the run, and the peak memory is the job's own.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "tubemesh/pipeline/pipeline.h"

namespace tubemesh::bench {

/// \brief What a finished child left.
struct ChildRun {
  int exit_code = 0;      ///< the command line's: 0, 1 internal, 2 invalid input, 3 not meshable; 128 + signal
  double peak_mb = 0.0;   ///< its peak resident memory
  double seconds = 0.0;   ///< wall time from start to end
  nlohmann::json report;  ///< OUTDIR/report.json, null when there is none
  std::string stage;      ///< of the error it threw ("" when it threw none, or no tubemesh::Error)
  std::string error;      ///< what() of the error it threw, "" when none
};

/// \brief Forks a child that runs `job` and exits with the exit code the command line gives the
/// exception `job` throws (0 when none), having written the exception's stage and message to
/// `output`/error.txt (empty lines when none).
/// \throw std::runtime_error when fork fails
pid_t start_child(const std::function<void()>& job, const std::filesystem::path& output);

/// \brief Waits for any started child: its pid, and the wait status and usage to give finish_child.
/// \return -1 when no child is left
pid_t wait_any_child(int& status, double& peak_mb);

/// \brief Reads what the child that wrote to `output` left, given its wait status.
ChildRun finish_child(int status, double peak_mb, double seconds, const std::filesystem::path& output);

/// \brief The whole pipeline on `input` into the folder `output`, in a child (default options
/// unless given).
ChildRun run_pipeline_child(const std::filesystem::path& input, const std::filesystem::path& output,
                            const PipelineOptions& options = {});

}  // namespace tubemesh::bench
