// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/batch_allocation.h"

#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tubemesh {

void use_batch_allocation() noexcept {
#if defined(__GLIBC__)
  // 32 MiB is the most glibc accepts as the threshold on 64-bit; setting it also ends its
  // adaptive threshold, and a trim threshold beyond any heap keeps freed pages for reuse.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 0x7fffffff);
#endif
}

}  // namespace tubemesh
