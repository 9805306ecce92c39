// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <stdexcept>
#include <string>

namespace tubemesh {

/// \brief Base of every error tubemesh throws on purpose.
///
/// The message names the stage, the problem and where it is (counts, indices, positions);
/// `what()` gives "<stage>: <message>", the form the command line prints after "error: ".
class Error : public std::runtime_error {
 public:
  Error(std::string stage, const std::string& message)
      : std::runtime_error(stage + ": " + message), stage_(std::move(stage)) {}
  /// \brief The pipeline stage that raised the error ("read", "repair", "centerline", ...).
  [[nodiscard]] const std::string& stage() const { return stage_; }

 private:
  std::string stage_;
};

/// \brief A file cannot be opened, read, parsed or written.  Exit code 2.
class IoError : public Error {
  using Error::Error;
};

/// \brief The input is readable but invalid (NaN, non-manifold, several components, ...).  Exit code 2.
class InvalidInputError : public Error {
  using Error::Error;
};

/// \brief The input is valid but cannot be meshed (not tubular, infeasible junction, ...).  Exit code 3.
class NotMeshableError : public Error {
  using Error::Error;
};

/// \brief A numerical solver failed (factorization, integer program).  Exit code 1.
class SolverError : public Error {
  using Error::Error;
};

/// \brief A broken internal invariant: a bug in tubemesh.  Exit code 1.
class InternalError : public Error {
  using Error::Error;
};

/// \brief What the command line reports for an exception: its exit code (0 none, 1 internal or
/// solver, 2 unreadable or invalid input, 3 not meshable), the stage ("" when not ours) and the
/// one line it prints after "error: ".
struct Failure {
  int exit_code = 1;
  std::string stage;
  std::string message;
};

/// \brief The Failure of the exception being handled; call it inside a `catch (...)` block.
[[nodiscard]] Failure current_failure();

/// \brief Throws InternalError naming the stage when `condition` is false; stays on in release.
inline void ensure(bool condition, const char* stage, const std::string& what) {
  if (!condition) throw InternalError(stage, what);
}

}  // namespace tubemesh
