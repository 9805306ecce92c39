// SPDX-License-Identifier: GPL-3.0-or-later
// The readers' contract on hostile bytes: return, or throw a tubemesh::Error; never crash, hang
// or throw anything else.  Runs the inputs the fuzzers found (tests/fuzz_regressions/), the
// fuzzers' seeds (fuzz/seeds/) and hostile files made here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_support.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_cells.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/repair/repair.h"

namespace tubemesh {
namespace {

namespace fs = std::filesystem;

const fs::path kRegressions = fs::path(TUBEMESH_TEST_SOURCE_DIR) / "fuzz_regressions";
const fs::path kSeeds = fs::path(TUBEMESH_TEST_SOURCE_DIR) / ".." / "fuzz" / "seeds";

/// What the fuzz harnesses do: the reader(s) for the extension, then repair of what was read.
void read_and_repair(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext != ".msh") (void)repair_surface(read_polygon_soup(path));
  if (ext == ".msh" || ext == ".vtp") {
    const CellMesh mesh = read_cell_mesh(path);
    PolygonSoup soup;
    soup.points = mesh.quads.points;
    for (const auto& q : mesh.quads.quads) soup.polygons.push_back({q[0], q[1], q[2], q[3]});
    if (!soup.polygons.empty()) (void)repair_surface(soup);
  }
}

/// "ok", or the kind of tubemesh::Error thrown ("IoError", ...), or "other: <what>".
std::string outcome(const fs::path& path) {
  try {
    read_and_repair(path);
    return "ok";
  } catch (const IoError&) {
    return "IoError";
  } catch (const InvalidInputError&) {
    return "InvalidInputError";
  } catch (const Error& e) {
    return std::string("Error: ") + e.what();
  } catch (const std::exception& e) {
    return std::string("other: ") + e.what();
  } catch (...) {
    return "other: non-std exception";
  }
}

std::vector<fs::path> files_under(const fs::path& root) {
  std::vector<fs::path> files;
  if (fs::is_directory(root))
    for (const auto& entry : fs::recursive_directory_iterator(root))
      if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

fs::path write_file(const std::string& name, const std::string& bytes) {
  static const fs::path dir = testing::fresh_temp_dir("fuzz_regression");
  const fs::path path = dir / name;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

/// The hostile file must be refused with IoError or InvalidInputError.
void expect_refused(const std::string& name, const std::string& bytes) {
  const std::string result = outcome(write_file(name, bytes));
  EXPECT_TRUE(result == "IoError" || result == "InvalidInputError") << name << ": " << result;
}

std::string binary_stl(std::uint32_t announced, std::size_t stored) {
  std::string bytes(80, ' ');
  bytes.append(reinterpret_cast<const char*>(&announced), 4);
  for (std::size_t t = 0; t < stored; ++t) {
    float values[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
    values[3] = static_cast<float>(t);
    bytes.append(reinterpret_cast<const char*>(values), sizeof values);
    bytes.append(2, '\0');
  }
  return bytes;
}

const std::vector<std::string> kExtensions = {".stl", ".obj", ".ply", ".off", ".vtp", ".vtk", ".msh"};

TEST(FuzzRegression, FoundInputsAreReadOrRefusedWithError) {
  const auto files = files_under(kRegressions);
  ASSERT_FALSE(files.empty()) << "no inputs under " << kRegressions;
  for (const auto& path : files) {
    const std::string result = outcome(path);
    EXPECT_TRUE(result == "ok" || result == "IoError" || result == "InvalidInputError") << path << ": " << result;
  }
}

TEST(FuzzRegression, SeedsAreReadAndTubesRepaired) {
  const auto files = files_under(kSeeds);
  ASSERT_GE(files.size(), 14u) << "seeds missing under " << kSeeds;
  for (const auto& path : files) {
    const std::string name = path.filename().string();
    // Tubes and the two hexes are valid surfaces; "tetra*" and "small*" have too few triangles.
    const bool small = name.rfind("tetra", 0) == 0 || name.rfind("small", 0) == 0;
    const std::string expected = small ? "InvalidInputError" : "ok";
    EXPECT_EQ(outcome(path), expected) << path;
  }
}

TEST(FuzzRegression, EmptyFilesAreRefused) {
  for (const auto& ext : kExtensions) expect_refused("empty" + ext, "");
}

TEST(FuzzRegression, RandomBytesAreRefused) {
  std::mt19937 random(20240531);
  for (const auto& ext : kExtensions)
    for (int trial = 0; trial < 4; ++trial) {
      std::string bytes(257 + 997 * trial, '\0');
      for (char& c : bytes) c = static_cast<char>(random() & 0xff);
      expect_refused("random" + std::to_string(trial) + ext, bytes);
    }
}

TEST(FuzzRegression, TruncatedBinaryStlIsRefused) {
  const std::string whole = binary_stl(32, 32);
  ASSERT_EQ(whole.size(), 84u + 50u * 32u);
  expect_refused("truncated.stl", whole.substr(0, 84 + 50 * 10 + 7));
  expect_refused("header_only.stl", whole.substr(0, 84));
  expect_refused("short_header.stl", whole.substr(0, 40));
}

TEST(FuzzRegression, BinaryStlClaimingTwoBillionTrianglesIsRefused) {
  expect_refused("huge_count.stl", binary_stl(0x80000000u, 3));
  std::string solid = binary_stl(0x80000000u, 3);  // binary body behind an ASCII-looking header
  solid.replace(0, 16, "solid facet     ");
  expect_refused("huge_count_solid.stl", solid);
}

TEST(FuzzRegression, OffClaimingTrillionVerticesIsRefused) {
  expect_refused("huge.off", "OFF\n1000000000000 1 0\n0 0 0\n3 0 0 0\n");
  expect_refused("negative.off", "OFF\n-4 1 0\n0 0 0\n3 0 0 0\n");
}

TEST(FuzzRegression, PlyClaimingHugeElementCountsIsRefused) {
  const std::string props = "property float x\nproperty float y\nproperty float z\n";
  expect_refused("huge_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\n" + props +
                                       "element face 4000000000\nproperty list uchar int vertex_indices\nend_header\n"
                                       "0 0 0\n3 0 0 0\n");
  expect_refused("huge_binary.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\n" + props +
                                        "element face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                                        std::string(16, '\0'));
  expect_refused("no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + props);
}

TEST(FuzzRegression, VtpWithHugeNumberOfPointsAndNoDataIsRefused) {
  const std::string head =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "<PolyData>\n<Piece NumberOfPoints=\"";
  const std::string tail =
      "\" NumberOfPolys=\"1\">\n<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" "
      "format=\"ascii\"></DataArray></Points>\n<Polys><DataArray type=\"Int64\" Name=\"connectivity\" "
      "format=\"ascii\">0 1 2</DataArray><DataArray type=\"Int64\" Name=\"offsets\" "
      "format=\"ascii\">3</DataArray></Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  expect_refused("huge_points.vtp", head + "1000000000000" + tail);
  expect_refused("no_data.vtp", head + "3" + tail);
  expect_refused("not_a_count.vtp", head + "-7" + tail);
}

TEST(FuzzRegression, LegacyVtkWithHugeCountsIsRefused) {
  const std::string head = "# vtk DataFile Version 4.2\nhostile\nASCII\nDATASET POLYDATA\n";
  expect_refused("huge_points.vtk", head + "POINTS 1000000000 float\n0 0 0\nPOLYGONS 1 4\n3 0 0 0\n");
  expect_refused("huge_polys.vtk",
                 head + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1000000000 4000000000\n3 0 1 2\n");
}

TEST(FuzzRegression, MshWithNodeTagsOutOfRangeIsRefused) {
  const std::string head = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  const std::string nodes = "$Nodes\n1 4 1 4\n2 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n$EndNodes\n";
  expect_refused("unknown_node.msh", head + nodes + "$Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 99\n$EndElements\n");
  expect_refused("negative_node.msh", head + nodes + "$Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 -4\n$EndElements\n");
  expect_refused("huge_node_block.msh",
                 head + "$Nodes\n1 1000000000000 1 1000000000000\n2 1 0 1000000000000\n1\n$EndNodes\n");
  expect_refused("truncated_elements.msh", head + nodes + "$Elements\n1 1 1 1\n2 1 3 1\n1 1 2\n");
}

}  // namespace
}  // namespace tubemesh
