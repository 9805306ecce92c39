// SPDX-License-Identifier: GPL-3.0-or-later
// The exit codes the command line and the bench give each kind of exception.
#include <gtest/gtest.h>

#include <functional>
#include <new>
#include <stdexcept>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

Failure failure_of(const std::function<void()>& job) {
  try {
    job();
  } catch (...) {
    return current_failure();
  }
  ADD_FAILURE() << "the job threw nothing";
  return {};
}

TEST(CurrentFailure, GivesEachKindItsExitCodeStageAndLine) {
  const Failure io = failure_of([] { throw IoError("read", "cannot open x.stl"); });
  EXPECT_EQ(io.exit_code, 2);
  EXPECT_EQ(io.stage, "read");
  EXPECT_EQ(io.message, "read: cannot open x.stl");
  EXPECT_EQ(failure_of([] { throw InvalidInputError("repair", "2 components"); }).exit_code, 2);
  const Failure not_meshable = failure_of([] { throw NotMeshableError("decomposition", "not a cylinder"); });
  EXPECT_EQ(not_meshable.exit_code, 3);
  EXPECT_EQ(not_meshable.stage, "decomposition");
  EXPECT_EQ(failure_of([] { throw SolverError("parameterization", "GLPK"); }).exit_code, 1);
  EXPECT_EQ(failure_of([] { throw InternalError("hex", "bug"); }).exit_code, 1);
}

TEST(CurrentFailure, NamesWhatIsNotOursAsInternal) {
  const Failure memory = failure_of([] { throw std::bad_alloc(); });
  EXPECT_EQ(memory.exit_code, 1);
  EXPECT_EQ(memory.message, "out of memory");
  const Failure other = failure_of([] { throw std::runtime_error("boom"); });
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_TRUE(other.stage.empty());
  EXPECT_EQ(other.message, "internal: boom");
  EXPECT_EQ(failure_of([] { throw 42; }).message, "internal: unknown exception");
}

}  // namespace
}  // namespace tubemesh
