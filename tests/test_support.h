// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tubemesh/core/triangle_mesh.h"
#include "tubemesh/io/polygon_soup.h"

namespace tubemesh::testing {

/// \brief `../shared/data/real` beside the checkout, or empty when absent (a user's fresh clone).
std::filesystem::path real_data_dir();

/// \brief One row of ../shared/data/real/MANIFEST.tsv, by column name.
struct ManifestRow {
  std::map<std::string, std::string> field;
  [[nodiscard]] const std::string& operator[](const std::string& key) const { return field.at(key); }
};

/// \brief Every row of the manifest (empty when the real data is absent).
std::vector<ManifestRow> manifest();

/// \brief The real files the manifest expects to mesh (its `expect` column starts with "mesh").
std::vector<std::string> real_mesh_files();

/// \brief A fresh empty temporary folder for one test, removed when the process exits with every
/// test passed (kept after a failure).
std::filesystem::path fresh_temp_dir(const std::string& name);

/// \brief An open cylinder of radius `radius` along z from 0 to `length`, `rings` x `segments`
/// vertices, triangles oriented outward (a small fixture for readers and repair).
TriangleMesh open_cylinder(int rings = 12, int segments = 16, double radius = 1.0, double length = 4.0);

/// \brief A closed blob without tubes as a soup: the unit cube with each face an `n` x `n` grid
/// of quads split into triangles, or that grid pushed out onto the unit sphere (`sphere`); the
/// faces' vertices are not shared between faces (repair welds them).
PolygonSoup closed_blob(int n, bool sphere);

/// \brief The mesh as a polygon soup (one polygon per triangle).
PolygonSoup soup_of(const TriangleMesh& mesh);

/// \brief Result of running the command-line tool.
struct CommandResult {
  int exit_code = -1;
  std::string stdout_text;
  std::string stderr_text;
};

/// \brief Runs the built `tubemesh` program with `arguments` (shell-quoted by the caller).
CommandResult run_cli(const std::string& arguments);

}  // namespace tubemesh::testing

/// Skips the current test with a message when the shared real data is absent.
#define TUBEMESH_REQUIRE_REAL_DATA()                                             \
  do {                                                                           \
    if (tubemesh::testing::real_data_dir().empty())                              \
      GTEST_SKIP() << "../shared/data/real is absent: real-data checks skipped"; \
  } while (0)
