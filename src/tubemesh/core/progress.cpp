// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/progress.h"

#include <cstdio>

namespace tubemesh {

void Progress::stage_started(const std::string& stage) {
  if (!quiet_) std::fprintf(stderr, "tubemesh: %s ...\n", stage.c_str());
}

void Progress::stage_finished(const std::string& stage, double seconds) {
  if (!quiet_) std::fprintf(stderr, "tubemesh: %s done in %.3f s\n", stage.c_str(), seconds);
}

void Progress::note(const std::string& text) {
  if (!quiet_) std::fprintf(stderr, "tubemesh: %s\n", text.c_str());
}

void Progress::warning(const std::string& text) {
  if (!quiet_) std::fprintf(stderr, "tubemesh: warning: %s\n", text.c_str());
}

}  // namespace tubemesh
