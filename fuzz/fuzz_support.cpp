// SPDX-License-Identifier: GPL-3.0-or-later
#include "fuzz_support.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tubemesh/core/error.h"
#include "tubemesh/io/read_cells.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/repair/repair.h"

// VTK 9.1 leaks a few objects on some of its own error paths (vtkPLY's header state, the arrays
// of a half-read XML piece, ...); one leak per refused file is bounded.  Debian's VTK has no frame
// pointers, so a leak's stack often ends in the VTK library that allocated it: LeakSanitizer is
// told to ignore allocations made in VTK's libraries.  Our own allocations are still checked.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libvtk\n";
}

namespace tubemesh::fuzz {
namespace {

/// Never destroyed, so the exit handler that removes it can still name it.
const std::filesystem::path& work_dir() {
  static const std::filesystem::path* const dir = [] {
    const std::filesystem::path base =
        std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    auto* d = new std::filesystem::path(base / ("tubemesh-fuzz-" + std::to_string(::getpid())));
    std::filesystem::create_directories(*d);
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(work_dir(), ignored);
    });
    return d;
  }();
  return *dir;
}

std::filesystem::path write_input(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const std::filesystem::path path = work_dir() / ("input" + extension);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();  // the harness itself is broken: stop rather than fuzz nothing
  return path;
}

}  // namespace

void run_surface(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const std::filesystem::path path = write_input(data, size, extension);
  try {
    const PolygonSoup soup = read_polygon_soup(path);
    (void)repair_surface(soup);
  } catch (const Error&) {
    // the contract: refusing the input with a typed error is fine
  }
}

void run_cells(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const std::filesystem::path path = write_input(data, size, extension);
  try {
    const CellMesh mesh = read_cell_mesh(path);
    PolygonSoup soup;
    soup.points = mesh.quads.points;
    for (const auto& q : mesh.quads.quads) soup.polygons.push_back({q[0], q[1], q[2], q[3]});
    (void)repair_surface(soup);
  } catch (const Error&) {
  }
}

}  // namespace tubemesh::fuzz
