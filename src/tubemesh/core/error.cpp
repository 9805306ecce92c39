// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/error.h"

#include <exception>
#include <new>

namespace tubemesh {

Failure current_failure() {
  try {
    throw;
  } catch (const IoError& e) {
    return {2, e.stage(), e.what()};
  } catch (const InvalidInputError& e) {
    return {2, e.stage(), e.what()};
  } catch (const NotMeshableError& e) {
    return {3, e.stage(), e.what()};
  } catch (const Error& e) {
    return {1, e.stage(), e.what()};
  } catch (const std::bad_alloc&) {
    return {1, "", "out of memory"};
  } catch (const std::exception& e) {
    return {1, "", std::string("internal: ") + e.what()};
  } catch (...) {
    return {1, "", "internal: unknown exception"};
  }
}

}  // namespace tubemesh
