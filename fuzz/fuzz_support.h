// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace tubemesh::fuzz {

/// \brief Writes the bytes to "input<extension>" in a per-process folder under /dev/shm, runs
/// read_polygon_soup and, when it succeeds, repair_surface.  Catches tubemesh::Error only: any
/// other exception escapes, so libFuzzer reports it as a crash.
void run_surface(const std::uint8_t* data, std::size_t size, const std::string& extension);

/// \brief As run_surface, through read_cell_mesh; its quads are then repaired as a surface.
void run_cells(const std::uint8_t* data, std::size_t size, const std::string& extension);

}  // namespace tubemesh::fuzz

/// One harness = one extension; `surface` and `cells` say which readers see the bytes.
#define TUBEMESH_FUZZ_HARNESS(extension, surface, cells)                              \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    if (surface) tubemesh::fuzz::run_surface(data, size, extension);                  \
    if (cells) tubemesh::fuzz::run_cells(data, size, extension);                      \
    return 0;                                                                         \
  }
