// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

namespace tubemesh {

/// \brief Tunes glibc's malloc for one long run of the pipeline: blocks up to 32 MiB come from
/// the heap, and memory freed stays with the process for the next allocation instead of going
/// back to the system.
///
/// By default glibc maps each large block afresh and trims the heap whenever its top is free, so
/// every one of the pipeline's many large temporaries (the skeleton's sparse factorizations, the
/// sample lists, the AABB trees) paid its pages' faults again: on gmsh_cerebral at 403k hexes
/// that was about 0.45 s of 5.2 (peak memory 197 -> 209 MB). It sets the whole process's allocator, so
/// programs call it (the CLI, the benchmarks' children), never the library itself. Does nothing
/// where the C library is not glibc.
void use_batch_allocation() noexcept;

}  // namespace tubemesh
