// SPDX-License-Identifier: GPL-3.0-or-later
#include "test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>

namespace tubemesh::testing {

std::filesystem::path real_data_dir() {
  const std::filesystem::path dir = TUBEMESH_SHARED_DATA;
  return std::filesystem::exists(dir / "MANIFEST.tsv") ? dir : std::filesystem::path{};
}

std::vector<ManifestRow> manifest() {
  std::ifstream in(real_data_dir() / "MANIFEST.tsv");
  std::vector<std::string> header;
  std::vector<ManifestRow> rows;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, '\t');) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      continue;
    }
    ManifestRow row;
    for (std::size_t i = 0; i < header.size(); ++i) row.field[header[i]] = i < cells.size() ? cells[i] : "";
    rows.push_back(row);
  }
  return rows;
}

std::vector<std::string> real_mesh_files() {
  std::vector<std::string> files;
  for (const ManifestRow& row : manifest())
    if (row["expect"].rfind("mesh", 0) == 0) files.push_back(row["file"]);
  return files;
}

namespace {

std::mutex temp_dirs_mutex;
std::vector<std::filesystem::path>& temp_dirs() {
  static std::vector<std::filesystem::path> dirs;
  return dirs;
}

// At exit, the folders of a process whose tests all passed go (every CI run left about 2 GB in
// /tmp); a failure keeps them to look at.
void remove_temp_dirs_if_passed() {
  if (!::testing::UnitTest::GetInstance()->Passed()) return;
  std::lock_guard lock(temp_dirs_mutex);
  for (const std::filesystem::path& dir : temp_dirs()) {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
}

}  // namespace

std::filesystem::path fresh_temp_dir(const std::string& name) {
  // The process id keeps tests that ctest runs in parallel out of each other's folders.
  const auto dir =
      std::filesystem::temp_directory_path() / ("tubemesh_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::lock_guard lock(temp_dirs_mutex);
  if (temp_dirs().empty()) std::atexit(remove_temp_dirs_if_passed);
  temp_dirs().push_back(dir);
  return dir;
}

TriangleMesh open_cylinder(int rings, int segments, double radius, double length) {
  TriangleMesh mesh;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double angle = 2.0 * 3.14159265358979323846 * (j + 0.5 * (i % 2)) / segments;
      mesh.points.emplace_back(radius * std::cos(angle), radius * std::sin(angle), length * i / (rings - 1));
    }
  auto id = [&](int i, int j) { return i * segments + (j % segments); };
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      mesh.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      mesh.triangles.push_back({id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)});
    }
  return mesh;
}

PolygonSoup closed_blob(int n, bool sphere) {
  PolygonSoup soup;
  for (int axis = 0; axis < 3; ++axis)
    for (const double side : {-1.0, 1.0}) {
      const int first = static_cast<int>(soup.points.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Vec3 p;
          p[axis] = side;
          p[(axis + 1) % 3] = -1.0 + 2.0 * i / n;
          p[(axis + 2) % 3] = -1.0 + 2.0 * j / n;
          soup.points.push_back(sphere ? Vec3(p.normalized()) : p);
        }
      auto id = [&](int i, int j) { return first + i * (n + 1) + j; };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          soup.polygons.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
          soup.polygons.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    }
  return soup;
}

PolygonSoup soup_of(const TriangleMesh& mesh) {
  PolygonSoup soup;
  soup.points = mesh.points;
  for (const auto& t : mesh.triangles) soup.polygons.push_back({t[0], t[1], t[2]});
  return soup;
}

CommandResult run_cli(const std::string& arguments) {
  static int counter = 0;
  const auto dir = std::filesystem::temp_directory_path();
  const auto out = dir / ("tubemesh_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter) + ".out");
  const auto err = dir / ("tubemesh_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".err");
  const std::string command = std::string("'") + TUBEMESH_CLI + "' " + arguments + " >'" + out.string() + "' 2>'" +
                              err.string() + "' </dev/null";
  const int status = std::system(command.c_str());
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.stdout_text = slurp(out);
  result.stderr_text = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return result;
}

}  // namespace tubemesh::testing
