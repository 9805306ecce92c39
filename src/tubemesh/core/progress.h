// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <chrono>
#include <string>

namespace tubemesh {

/// \brief Progress lines on stderr ("tubemesh: repair ... 0.12 s"); silent when `quiet`.
class Progress {
 public:
  explicit Progress(bool quiet = false) : quiet_(quiet) {}
  void stage_started(const std::string& stage);
  void stage_finished(const std::string& stage, double seconds);
  /// \brief An informational line ("merged 120 vertices").
  void note(const std::string& text);
  /// \brief A "warning:" line (a repair the user should know of); silenced by quiet too.
  void warning(const std::string& text);
  [[nodiscard]] bool quiet() const { return quiet_; }

 private:
  bool quiet_;
};

/// \brief Wall-clock stopwatch in seconds.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace tubemesh
