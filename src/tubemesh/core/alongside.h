// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <tbb/task_group.h>

namespace tubemesh {

/// \brief Runs `side` as a TBB task while `main` runs on this thread, and returns once both are
/// done: for work that one job leaves a thread idle for (TBB may run `side` on either thread).
/// An exception from `main` is rethrown after `side` has finished (a task group must be waited
/// for before it goes); else one from `side`.
template <class Side, class Main>
void run_alongside(const Side& side, const Main& main) {
  tbb::task_group group;
  group.run(side);
  try {
    main();
  } catch (...) {
    group.wait();
    throw;
  }
  group.wait();
}

}  // namespace tubemesh
