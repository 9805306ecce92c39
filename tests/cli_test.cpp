// SPDX-License-Identifier: GPL-3.0-or-later
// The command line as a user meets it: exit codes, one error line, nothing half-written.
#include <gtest/gtest.h>
#include <vtkCell.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkMeshQuality.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>

#include "test_support.h"
#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/pipeline/outputs.h"

namespace tubemesh {
namespace {

using testing::fresh_temp_dir;
using testing::run_cli;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

/// OUT/report.json, parsed.
nlohmann::json read_report(const std::filesystem::path& out) {
  std::ifstream in(out / "report.json");
  return nlohmann::json::parse(in);
}

/// Each of `options` on `mesh INPUT -o OUT` is bad usage: exit 2, one line, no report written.
void expect_usage_errors(const std::filesystem::path& input, const std::filesystem::path& out,
                         const std::vector<std::string>& options) {
  for (const std::string& bad : options) {
    SCOPED_TRACE(bad);
    const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " " + bad + " -q");
    EXPECT_EQ(r.exit_code, 2) << r.stderr_text;
    EXPECT_EQ(lines_of(r.stderr_text).size(), 1u) << r.stderr_text;
    EXPECT_FALSE(std::filesystem::exists(out / "report.json"));
  }
}

void write_off(const std::filesystem::path& path, const TriangleMesh& mesh) {
  std::ofstream out(path);
  out.precision(17);
  out << "OFF\n" << mesh.points.size() << ' ' << mesh.triangles.size() << " 0\n";
  for (const Vec3& p : mesh.points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
}

TEST(Cli, HelpAndVersion) {
  const auto help = run_cli("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* command : {"mesh", "example", "demo", "quality"})
    EXPECT_NE(help.stdout_text.find(command), std::string::npos) << command;
  EXPECT_NE(help.stdout_text.find("4 meshed with defects"), std::string::npos) << help.stdout_text;
  const auto version = run_cli("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.stdout_text.find(TUBEMESH_VERSION), std::string::npos);
}

TEST(Cli, UsageErrorsExitWithTwoAndOneLine) {
  for (const char* args : {"", "frobnicate", "mesh", "mesh a.stl --no-such-flag", "example", "quality"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    const auto lines = lines_of(r.stderr_text);
    ASSERT_EQ(lines.size(), 1u) << args << ": " << r.stderr_text;
    EXPECT_EQ(lines[0].rfind("tubemesh: error: ", 0), 0u) << lines[0];
  }
}

class CliBadInput : public ::testing::Test {
 protected:
  std::filesystem::path dir_ = fresh_temp_dir("cli_bad");
  std::filesystem::path write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  /// Runs `mesh` quietly and checks: the exit code, exactly one error line naming `expected`,
  /// and no result left in the output folder.
  void expect_refused(const std::filesystem::path& input, int code, const std::string& expected) {
    const auto out = dir_ / ("out_" + input.filename().string());
    const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --stop-after repair -q");
    EXPECT_EQ(r.exit_code, code) << input << ": " << r.stderr_text;
    const auto lines = lines_of(r.stderr_text);
    ASSERT_EQ(lines.size(), 1u) << input << ": " << r.stderr_text;
    EXPECT_EQ(lines[0].rfind("tubemesh: error: ", 0), 0u) << lines[0];
    EXPECT_NE(lines[0].find(expected), std::string::npos) << lines[0];
    if (std::filesystem::exists(out)) {
      EXPECT_TRUE(std::filesystem::is_empty(out)) << out << " holds a result";
    }
  }
};

TEST_F(CliBadInput, EachGivesExitCodeTwoAndOneLine) {
  std::string stl(80, ' ');
  const std::uint32_t claimed = 500;
  stl += std::string(reinterpret_cast<const char*>(&claimed), 4) + std::string(100, '\0');
  expect_refused(write("empty.stl", ""), 2, "empty");
  expect_refused(write("truncated.stl", stl), 2, "truncated");
  std::string random;
  for (int i = 0; i < 4096; ++i) random += static_cast<char>((i * 7919 + 13) % 251);
  for (const char* ext : {".stl", ".ply", ".vtp", ".vtk", ".obj", ".off"})
    expect_refused(write(std::string("random") + ext, random), 2, "read: ");
  expect_refused(write("surface.xyz", "v 0 0 0\n"), 2, "unknown file extension");
  expect_refused(write("stl_named.obj",
                       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                       "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n"),
                 2, "read: ");
  expect_refused(write("nan.stl",
                       "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 1 0 0\n"
                       "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n"),
                 2, "");
  expect_refused(write("triangle.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), 2, "triangle");
  expect_refused(dir_ / "does_not_exist.stl", 2, "no such file");
  expect_refused(dir_, 2, "not a regular file");

  TriangleMesh tube = testing::open_cylinder();
  tube.points.emplace_back(0.0, 0.0, 9.0);
  tube.triangles.push_back({tube.triangles[0][1], tube.triangles[0][2], static_cast<int>(tube.points.size() - 1)});
  write_off(dir_ / "nonmanifold.off", tube);
  expect_refused(dir_ / "nonmanifold.off", 2, "non-manifold edge");

  TriangleMesh two = testing::open_cylinder();
  const TriangleMesh other = testing::open_cylinder(6, 8, 0.5, 2.0);
  const int offset = static_cast<int>(two.points.size());
  for (const Vec3& p : other.points) two.points.push_back(p + Vec3(4.0, 0.0, 0.0));
  for (const auto& t : other.triangles) two.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  write_off(dir_ / "two.off", two);
  expect_refused(dir_ / "two.off", 2, "2 connected components");
  const auto r = run_cli("mesh " + quoted(dir_ / "two.off") + " -o " + quoted(dir_ / "largest") +
                         " --stop-after repair -q --largest-component");
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;

  // Doubles 1e8 from the origin are 1.5e-8 apart: a tube of 4e-6 edges there is not held.
  TriangleMesh starved = testing::open_cylinder();
  for (Vec3& p : starved.points) p = p * 1e-5 + Vec3::Constant(1e8);
  write_off(dir_ / "starved.off", starved);
  expect_refused(dir_ / "starved.off", 2, "median edge");
}

TEST_F(CliBadInput, ClosedBlobsAreNotTubular) {
  for (const bool sphere : {false, true}) {
    const PolygonSoup soup = testing::closed_blob(8, sphere);
    TriangleMesh mesh;
    mesh.points = soup.points;
    for (const auto& polygon : soup.polygons) mesh.triangles.push_back({polygon[0], polygon[1], polygon[2]});
    const auto path = dir_ / (sphere ? "sphere.off" : "cube.off");
    write_off(path, mesh);
    expect_refused(path, 3, "no tubular structure");
  }
}

TEST_F(CliBadInput, ScaledTubesAreMeshedTheSame) {
  for (const double scale : {1e-6, 1.0, 1e8}) {
    TriangleMesh tube = testing::open_cylinder();
    for (Vec3& p : tube.points) p *= scale;
    const auto input = dir_ / ("scaled_" + std::to_string(scale) + ".off");
    write_off(input, tube);
    const auto out = dir_ / ("scaled_out_" + std::to_string(scale));
    const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --stop-after repair -q");
    ASSERT_EQ(r.exit_code, 0) << scale << ": " << r.stderr_text;
    const auto report = read_report(out);
    EXPECT_EQ(report["input"]["open_ends"], 2) << scale;
    EXPECT_EQ(report["input"]["repairs"].size(), 0u) << scale;
  }
}

TEST_F(CliBadInput, UnwritableOutputFolderExitsWithTwo) {
  const auto input = dir_ / "tube.off";
  write_off(input, testing::open_cylinder());
  const auto blocker = write("a_file", "x");
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(blocker / "sub") + " -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(lines_of(r.stderr_text).size(), 1u) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("cannot create output folder"), std::string::npos) << r.stderr_text;
}

TEST_F(CliBadInput, UnknownStageIsAUsageError) {
  const auto input = dir_ / "tube.off";
  write_off(input, testing::open_cylinder());
  const auto unknown = run_cli("mesh " + quoted(input) + " -o " + quoted(dir_ / "o") + " --stop-after nothing -q");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.stderr_text.find("unknown stage"), std::string::npos) << unknown.stderr_text;
}

TEST_F(CliBadInput, AnUnknownFormatOrAnInletBeyondTheEndsIsAUsageError) {
  const auto input = dir_ / "tube.off";
  write_off(input, testing::open_cylinder());
  const auto format = run_cli("mesh " + quoted(input) + " -o " + quoted(dir_ / "o") + " --formats vtu,xyz -q");
  EXPECT_EQ(format.exit_code, 2);
  EXPECT_NE(format.stderr_text.find("xyz"), std::string::npos) << format.stderr_text;
  // The tube has 2 vessel ends; the check comes right after the repair, before any meshing.
  const auto inlet = run_cli("mesh " + quoted(input) + " -o " + quoted(dir_ / "o") + " --inlet 3 -q");
  EXPECT_EQ(inlet.exit_code, 2);
  EXPECT_NE(inlet.stderr_text.find("--inlet 3: the surface has 2 vessel end(s)"), std::string::npos)
      << inlet.stderr_text;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "o" / "report.json"));
}

TEST(Cli, TheInletAndOutletsHaveOneNameInEveryFile) {
  const auto dir = fresh_temp_dir("cli_names");
  const auto input = dir / "tube.off";
  // Fine enough facets that the smooth wall lies within 0.5 % of them (16 around: 0.54 %).
  write_off(input, testing::open_cylinder(12, 48));
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") + " --inlet 2 --formats msh,foam -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json ends = read_report(dir / "out")["hex"]["ends"];
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(ends[0]["patch"], 1);
  EXPECT_EQ(ends[0]["name"], "outlet_1");
  EXPECT_EQ(ends[1]["name"], "inlet");
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "hex.vtu"));  // not asked for
  const auto text = [](const std::filesystem::path& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string msh = text(dir / "out" / "hex.msh"),
                    boundary = text(dir / "out/openfoam/constant/polyMesh/boundary");
  for (const char* name : {"walls", "inlet", "outlet_1"}) {
    EXPECT_NE(msh.find(std::string("\"") + name + "\""), std::string::npos) << name;
    EXPECT_NE(boundary.find(std::string("    ") + name + "\n"), std::string::npos) << name;
  }
  // OpenFOAM's order: the inlet, the outlets, the walls.
  EXPECT_LT(boundary.find("inlet"), boundary.find("outlet_1"));
  EXPECT_LT(boundary.find("outlet_1"), boundary.find("walls"));
}

TEST(Cli, MeshWritesReportAndLabelledSurfaceWithTimings) {
  const auto dir = fresh_temp_dir("cli_mesh");
  const auto input = dir / "tube.off";
  write_off(input, testing::open_cylinder());
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") + " --stop-after repair");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("repair done in"), std::string::npos) << "progress expected on stderr";
  const auto report = read_report(dir / "out");
  EXPECT_EQ(report["version"], TUBEMESH_VERSION);
  for (const char* key : {"path", "triangles", "vertices", "open_ends", "caps", "bbox_diagonal", "repairs"})
    EXPECT_TRUE(report["input"].contains(key)) << key;
  EXPECT_GE(report["timings_s"]["repair"].get<double>(), 0.0);
  EXPECT_GE(report["timings_s"]["total"].get<double>(), report["timings_s"]["repair"].get<double>());
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "repaired.vtp"));
  for (const auto& entry : std::filesystem::directory_iterator(dir / "out"))
    EXPECT_NE(entry.path().filename().string().rfind(".tubemesh-partial", 0), 0u) << "staging folder left behind";
  const auto quiet = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") + " --stop-after repair -q");
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(quiet.stderr_text.empty()) << quiet.stderr_text;
}

TEST(Cli, DecompositionWritesBranchPatchesContoursAndItsReport) {
  const auto dir = fresh_temp_dir("cli_decomposition");
  ASSERT_EQ(run_cli("example y -o " + quoted(dir / "y.stl") + " -q").exit_code, 0);
  const auto r =
      run_cli("mesh " + quoted(dir / "y.stl") + " -o " + quoted(dir / "out") + " --stop-after decomposition -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto report = read_report(dir / "out");
  const auto& block = report["decomposition"];
  EXPECT_EQ(block["branches"], 3);
  EXPECT_NEAR(block["patch_area"].get<double>(), block["trimmed_area"].get<double>(),
              1e-9 * block["trimmed_area"].get<double>());
  for (const auto& patch : block["patches"]) EXPECT_EQ(patch["contours"].size(), 2u);
  EXPECT_GE(report["timings_s"]["decomposition"].get<double>(), 0.0);
  for (const char* file : {"branches.vtp", "contours.vtp"}) {
    SCOPED_TRACE(file);
    vtkNew<vtkXMLPolyDataReader> reader;
    reader->SetFileName((dir / "out" / file).c_str());
    reader->Update();
    vtkPolyData* data = reader->GetOutput();
    ASSERT_GT(data->GetNumberOfCells(), 0);
    vtkDataArray* branch = data->GetCellData()->GetArray("BranchId");
    ASSERT_NE(branch, nullptr);
    ASSERT_EQ(branch->GetNumberOfTuples(), data->GetNumberOfCells());
    double range[2];
    branch->GetRange(range);
    EXPECT_EQ(range[0], 0.0);
    EXPECT_EQ(range[1], 2.0);
  }
}

TEST(Cli, QuadWritesTheInitialQuadMeshAndItsReport) {
  const auto dir = fresh_temp_dir("cli_quad");
  ASSERT_EQ(run_cli("example y -o " + quoted(dir / "y.stl") + " -q").exit_code, 0);
  const auto r = run_cli("mesh " + quoted(dir / "y.stl") + " -o " + quoted(dir / "out") +
                         " --stop-after quad --circumferential 16 -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto report = read_report(dir / "out");
  const auto& quad = report["quad"];
  EXPECT_GT(quad["count"].get<int>(), 0);
  EXPECT_EQ(quad["inverted"], 0);
  EXPECT_EQ(quad["non_manifold_edges"], 0);
  EXPECT_EQ(quad["boundary_loops"], 3);
  EXPECT_GT(quad["scaled_jacobian"]["min"].get<double>(), 0.0);
  EXPECT_LT(quad["max_point_distance_relative"].get<double>(), 1e-9);
  for (const auto& branch : report["parameterization"]["branches"]) EXPECT_GE(branch["v_intervals"].get<int>(), 16);
  EXPECT_GE(report["timings_s"]["parameterization"].get<double>(), 0.0);
  EXPECT_GE(report["timings_s"]["quad"].get<double>(), 0.0);
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((dir / "out" / "quad_initial.vtp").c_str());
  reader->Update();
  vtkPolyData* data = reader->GetOutput();
  ASSERT_EQ(data->GetNumberOfCells(), quad["count"].get<int>());
  for (vtkIdType c = 0; c < data->GetNumberOfCells(); ++c) ASSERT_EQ(data->GetCell(c)->GetNumberOfPoints(), 4);
  vtkDataArray* branch = data->GetCellData()->GetArray("BranchId");
  ASSERT_NE(branch, nullptr);
  double range[2];
  branch->GetRange(range);
  EXPECT_EQ(range[1], 2.0);
}

/// A written true centerline's loops, blind ends and largest node degree.
struct CenterlineShape {
  int loops = 0, blind_ends = 0, most_degree = 0;
};

/// The file's nodes (with their NodeType) and edges as a graph, measured with the library's counts.
CenterlineShape centerline_shape(const std::filesystem::path& file) {
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkPolyData* data = reader->GetOutput();
  vtkDataArray* type = data->GetPointData()->GetArray("NodeType");
  CenterlineShape shape;
  if (type == nullptr) return shape;
  CenterlineGraph graph;
  for (vtkIdType p = 0; p < data->GetNumberOfPoints(); ++p)
    graph.nodes.push_back({Vec3::Zero(), 0.0, static_cast<NodeType>(static_cast<int>(type->GetTuple1(p)))});
  std::vector<int> degree(graph.nodes.size(), 0);
  for (vtkIdType c = 0; c < data->GetNumberOfCells(); ++c) {
    vtkIdList* ids = data->GetCell(c)->GetPointIds();
    for (vtkIdType k = 0; k + 1 < ids->GetNumberOfIds(); ++k) {
      const int a = static_cast<int>(ids->GetId(k)), b = static_cast<int>(ids->GetId(k + 1));
      graph.edges.push_back({a, b});
      ++degree[a];
      ++degree[b];
    }
  }
  shape.loops = loop_count(graph);
  shape.blind_ends = node_count(graph, NodeType::blind_end);
  shape.most_degree = *std::max_element(degree.begin(), degree.end());
  return shape;
}

TEST(Cli, RandomTreeFeaturesAreTheFlagsGiven) {
  const auto dir = fresh_temp_dir("cli_random_features");
  const std::string tree = "example random --seed 2 --branches 16 -q ";
  auto r = run_cli(tree + "--max-furcation 5 --loops 1 --aneurysms 1 -o " + quoted(dir / "featured.stl"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CenterlineShape featured = centerline_shape(dir / "featured.centerline.vtp");
  EXPECT_EQ(featured.loops, 1);
  EXPECT_EQ(featured.blind_ends, 1);
  EXPECT_EQ(featured.most_degree, 6);  // seed 2 has a 5-way split when it may
  r = run_cli(tree + "--max-furcation 3 --loops 0 --aneurysms 0 -o " + quoted(dir / "plain.stl"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CenterlineShape plain = centerline_shape(dir / "plain.centerline.vtp");
  EXPECT_EQ(plain.loops, 0);
  EXPECT_EQ(plain.blind_ends, 0);
  EXPECT_LE(plain.most_degree, 4);
  // Out of range, or more features than the branches hold: usage errors, one line, no file.
  for (const std::string flags :
       {"--max-furcation 6", "--loops 5", "--aneurysms -1", "--branches 12 --loops 2 --aneurysms 1"}) {
    SCOPED_TRACE(flags);
    const auto bad = run_cli("example random -q " + flags + " -o " + quoted(dir / "bad.stl"));
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_EQ(lines_of(bad.stderr_text).size(), 1u) << bad.stderr_text;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.stl"));
  }
}

TEST(Cli, QuadCountsOutOfRangeAreBadUsage) {
  const auto dir = fresh_temp_dir("cli_quad_usage");
  ASSERT_EQ(run_cli("example y -o " + quoted(dir / "y.stl") + " -q").exit_code, 0);
  for (const char* option : {"--circumferential 2", "--circumferential x", "--density 0", "--density -1"}) {
    SCOPED_TRACE(option);
    const auto r = run_cli("mesh " + quoted(dir / "y.stl") + " -o " + quoted(dir / "out") + " " + option + " -q");
    EXPECT_EQ(r.exit_code, 2) << r.stderr_text;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
  }
}

TEST(Cli, SurfaceWritesTheFittedSurfaceAndItsReport) {
  const auto dir = fresh_temp_dir("cli_surface");
  ASSERT_EQ(run_cli("example y -o " + quoted(dir / "y.stl") + " -q").exit_code, 0);
  const auto r = run_cli("mesh " + quoted(dir / "y.stl") + " -o " + quoted(dir / "out") +
                         " --stop-after surface --tolerance 0.002 --surface-levels 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto report = read_report(dir / "out");
  const auto& surface = report["surface"];
  // The fitted control mesh is the quad mesh plus the rows the refinement added.
  EXPECT_EQ(surface["count"].get<int>(), 4 * surface["control_quads"].get<int>());
  EXPECT_GE(surface["control_quads"].get<int>(), report["quad"]["count"].get<int>());
  EXPECT_EQ(surface["refinement"]["max_distance_relative"].get<double>(), 0.004);
  EXPECT_GE(surface["refinement"]["rounds"].get<int>(), 0);
  EXPECT_LE(surface["max_fit_error_relative"].get<double>(), 0.002);
  EXPECT_EQ(surface["tolerance_relative"].get<double>(), 0.002);
  EXPECT_GT(surface["hausdorff_relative"].get<double>(), 0.0);
  EXPECT_GE(surface["iterations"].get<int>(), 0);
  EXPECT_GT(surface["approximation_rounds"].get<int>(), 0);
  EXPECT_LE(surface["max_sample_distance_relative"].get<double>(), surface["hausdorff_relative"].get<double>());
  EXPECT_GE(report["timings_s"]["surface"].get<double>(), 0.0);
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((dir / "out" / "surface.vtp").c_str());
  reader->Update();
  vtkPolyData* data = reader->GetOutput();
  ASSERT_EQ(data->GetNumberOfCells(), surface["count"].get<int>());
  ASSERT_NE(data->GetCellData()->GetArray("BranchId"), nullptr);
  for (const char* option :
       {"--tolerance 0", "--tolerance 1", "--surface-levels 9", "--surface-levels -1", "--max-distance -0.1",
        "--max-distance 0.5", "--refinements 11", "--fit-rounds -1", "--fit-rounds 101"}) {
    SCOPED_TRACE(option);
    const auto bad = run_cli("mesh " + quoted(dir / "y.stl") + " -o " + quoted(dir / "bad") + " " + option + " -q");
    EXPECT_EQ(bad.exit_code, 2) << bad.stderr_text;
  }
}

TEST(Cli, DemoWritesTheHexMeshThatVtkAndGmshRead) {
  const auto dir = fresh_temp_dir("cli_demo");
  const auto r = run_cli("demo -o " + quoted(dir / "out") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto report = read_report(dir / "out");
  const auto& hex = report["hex"];
  EXPECT_GT(hex["count"].get<int>(), 0);
  EXPECT_EQ(hex["inverted"].get<int>(), 0);
  EXPECT_GE(hex["scaled_jacobian"]["median"].get<double>(), 0.9);
  EXPECT_LT(hex["hausdorff_relative"].get<double>(), 0.005);
  EXPECT_EQ(hex["ends"].size(), 3u);
  EXPECT_TRUE(report["timings_s"].contains("hex"));
  // hex.vtu: VTK reads hexahedra, and its own vtkMeshQuality agrees with our ScaledJacobian.
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "out" / "hex.vtu").c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfCells(), hex["count"].get<int>());
  vtkNew<vtkMeshQuality> quality;
  quality->SetInputData(grid);
  quality->SetHexQualityMeasureToScaledJacobian();
  quality->Update();
  vtkDataArray* theirs = vtkDataSet::SafeDownCast(quality->GetOutput())->GetCellData()->GetArray("Quality");
  vtkDataArray* ours = grid->GetCellData()->GetArray("ScaledJacobian");
  ASSERT_NE(ours, nullptr);
  ASSERT_NE(grid->GetCellData()->GetArray("BranchId"), nullptr);
  double worst = 1.0;
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    ASSERT_EQ(grid->GetCellType(c), 12);
    ASSERT_NEAR(theirs->GetTuple1(c), ours->GetTuple1(c), 1e-9) << "hex " << c;
    worst = std::min(worst, theirs->GetTuple1(c));
  }
  EXPECT_GT(worst, 0.0);
  // boundary.vtp: the wall and one patch per vessel end.
  vtkNew<vtkXMLPolyDataReader> boundary;
  boundary->SetFileName((dir / "out" / "boundary.vtp").c_str());
  boundary->Update();
  vtkDataArray* patch = boundary->GetOutput()->GetCellData()->GetArray("PatchId");
  ASSERT_NE(patch, nullptr);
  EXPECT_EQ(patch->GetRange()[0], 0.0);
  EXPECT_EQ(patch->GetRange()[1], 3.0);
  // hex.msh: the gmsh program reads it without complaint.
  if (std::system("command -v gmsh >/dev/null 2>&1") != 0) GTEST_SKIP() << "gmsh program not installed";
  const auto log = dir / "gmsh.log";
  const std::string command = "gmsh -v 2 " + quoted(dir / "out" / "hex.msh") + " -0 -o " +
                              quoted(dir / "from_gmsh.msh") + " > " + quoted(log) + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("Error"), std::string::npos) << text;
  EXPECT_EQ(text.find("Warning"), std::string::npos) << text;
}

TEST(Cli, AMeshWithDefectsIsWrittenButExitsWithFourAndOneLineEvenWhenQuiet) {
  const auto dir = fresh_temp_dir("cli_defects");
  const auto input = dir / "cylinder.stl";
  ASSERT_EQ(run_cli("example cylinder -o " + quoted(input) + " -q").exit_code, 0);
  // The cylinder's wall lies about 0.2 % of the diagonal from the input: more than 0.05 %.
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") + " --max-distance 0.0005 -q");
  ASSERT_EQ(r.exit_code, 4) << r.stderr_text;
  const auto lines = lines_of(r.stderr_text);
  ASSERT_EQ(lines.size(), 1u) << r.stderr_text;
  EXPECT_EQ(lines[0].rfind("tubemesh: defects: hex: the wall is up to ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("at most 0.05 %"), std::string::npos) << lines[0];
  const auto report = read_report(dir / "out");
  EXPECT_EQ(report["status"], "defects");
  ASSERT_EQ(report["defects"].size(), 1u);
  EXPECT_EQ(report["hex"]["defects"].size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "hex.msh"));
  // At the default the same mesh is fine.
  const auto fine = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") + " -q");
  ASSERT_EQ(fine.exit_code, 0) << fine.stderr_text;
  EXPECT_TRUE(fine.stderr_text.empty()) << fine.stderr_text;
  EXPECT_EQ(read_report(dir / "out")["status"], "ok");
  EXPECT_TRUE(read_report(dir / "out")["defects"].empty());
}

TEST(Cli, AnOGridThatFoldsIsBuiltAgainWithTheFanCore) {
  // An 8-branch tree with a 5-way split whose O-grid core folds (2 inverted hexes, 15 faces with
  // negative tetrahedra); its fan core does not.
  const auto dir = fresh_temp_dir("cli_fan_again");
  const auto input = dir / "tree.stl";
  ASSERT_EQ(run_cli("example random --seed 3 --branches 8 --max-furcation 5 --loops 0 --aneurysms 0 -o " +
                    quoted(input) + " -q")
                .exit_code,
            0);
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("warning: hex: the O-grid core's volume folds ("), std::string::npos);
  EXPECT_NE(r.stderr_text.find("warning: hex: kept the fan core's volume"), std::string::npos);
  const auto report = read_report(dir / "out");
  EXPECT_EQ(report["status"], "ok");
  EXPECT_EQ(report["hex"]["core"], "fan");
  EXPECT_EQ(report["hex"]["fan_reason"].get<std::string>().rfind("the O-grid core's volume folded: ", 0), 0u)
      << report["hex"]["fan_reason"];
  EXPECT_EQ(report["hex"]["inverted"], 0);
  EXPECT_EQ(report["hex"]["faces"]["negative_face_tets"], 0);
  // The fan is made at the O-grid's levels ("hex: N hexes, L level(s): ..." for each core).
  std::vector<int> levels;
  const std::regex summary(R"(hex: \d+ hexes, (\d+) level\(s\))");
  for (auto m = std::sregex_iterator(r.stderr_text.begin(), r.stderr_text.end(), summary); m != std::sregex_iterator();
       ++m)
    levels.push_back(std::stoi((*m)[1].str()));
  ASSERT_EQ(levels.size(), 2u) << r.stderr_text;
  EXPECT_EQ(levels[1], levels[0]);
  EXPECT_EQ(report["hex"]["levels"], levels[0]);
  EXPECT_EQ(report["hex"]["levels_stopped"], "the O-grid core's levels, which the fan core was made at");
  // The files are the fan's: hex.vtu holds as many hexes as the report counts.
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "out" / "hex.vtu").c_str());
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), report["hex"]["count"].get<int>());
  std::printf("fan core after the O-grid folded: %s\n", report["hex"]["fan_reason"].get<std::string>().c_str());
}

TEST(Cli, WallLayersAreAskedInTheInputsUnitsOrByTheRadius) {
  const auto dir = fresh_temp_dir("cli_layers");
  const auto input = dir / "cylinder.stl";
  ASSERT_EQ(run_cli("example cylinder -o " + quoted(input) + " -q").exit_code, 0);
  for (const std::string first : {"0.01r", "0.01"}) {
    SCOPED_TRACE(first);
    const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") +
                           " --layers 5 --growth 1.2 --first-layer " + first + " -q");
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const auto layers = read_report(dir / "out")["hex"]["layers"];
    EXPECT_EQ(layers["count"], 5);
    EXPECT_EQ(layers["first_layer_requested"], 0.01);
    EXPECT_EQ(layers["first_layer_requested_as"], first.back() == 'r' ? "x local radius" : "absolute");
    ASSERT_FALSE(layers["branches"].empty());
    for (const auto& b : layers["branches"]) {
      EXPECT_NEAR(b["first_layer"]["median"].get<double>(), 0.01, 0.001);
      EXPECT_NEAR(b["growth"]["median"].get<double>(), 1.2, 0.02);
    }
  }
  expect_usage_errors(input, dir / "bad",
                      {"--layers 2 --first-layer 0", "--layers 2 --first-layer 1.5r", "--layers 2 --first-layer thin",
                       "--first-layer 0.01", "--layers 2 --growth 0.9", "--layers -1"});
}

TEST(Cli, FlowExtensionsAndAVesselWallAreAskedPerEndAndInUnitsOrByTheRadius) {
  const auto dir = fresh_temp_dir("cli_extend_wall");
  const auto input = dir / "cylinder.stl";
  ASSERT_EQ(run_cli("example cylinder -o " + quoted(input) + " -q").exit_code, 0);
  const auto r = run_cli("mesh " + quoted(input) + " -o " + quoted(dir / "out") +
                         " --levels 1 --extend 1,2:3 --wall-thickness 0.1r --wall-layers 2 --formats vtu,inp -q");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json report = read_report(dir / "out");
  const nlohmann::json& ends = report["hex"]["ends"];
  ASSERT_EQ(ends.size(), 2u);
  for (const auto& end : ends) {
    const double diameter = 2.0 * std::sqrt(end["area"].get<double>() / std::numbers::pi);
    EXPECT_NEAR(end["extension"]["length"].get<double>(), (end["patch"] == 2 ? 3.0 : 1.0) * diameter, 1e-9);
    EXPECT_EQ(end["extension"]["shortened"], "");
  }
  EXPECT_GT(report["hex"]["extension_hexes"].get<int>(), 0);
  const nlohmann::json& wall = report["wall"];
  EXPECT_EQ(wall["layers"], 2);
  EXPECT_EQ(wall["thickness_radius_requested"], 0.1);
  EXPECT_EQ(wall["inverted"], 0);
  EXPECT_TRUE(wall["defects"].empty());
  std::vector<std::string> names;
  for (const auto& patch : wall["patches"]) names.push_back(patch["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"inner", "outer", "ring_inlet", "ring_outlet_1"}));
  for (const char* file : {"wall.vtu", "wall.inp", "hex.vtu", "hex.inp"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / file)) << file;
  for (const char* file : {"wall.msh", "wall.exo"}) EXPECT_FALSE(std::filesystem::exists(dir / "out" / file)) << file;
  expect_usage_errors(
      input, dir / "bad",
      {"--extend 3:1", "--extend 0:1", "--extend x", "--extend 1:", "--extend 1,", "--extend 101", "--extend -1",
       "--extend 1:1,1:2", "--wall-thickness 0", "--wall-thickness 1.2r", "--wall-thickness thick", "--wall-layers 2",
       "--wall-thickness 0.1 --wall-layers 0", "--wall-thickness 0.1 --formats foam"});
}

TEST(Cli, WhatOutdirHoldsAfterAnyRunIsThatRunsOnly) {
  const auto dir = fresh_temp_dir("cli_stale");
  const auto input = dir / "y.stl";
  ASSERT_EQ(run_cli("example y -o " + quoted(input) + " -q").exit_code, 0);
  const auto out = dir / "out";
  const auto listing = [&] {
    std::set<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(out)) names.insert(entry.path().filename().string());
    return names;
  };
  ASSERT_EQ(run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --levels 1 --formats vtu,msh,foam -q").exit_code,
            0);
  EXPECT_TRUE(listing().count("hex.vtu") && listing().count("openfoam"));
  // A user's own file stays; a staging folder a killed run left goes.
  std::ofstream(out / "notes.txt") << "mine\n";
  std::filesystem::create_directory(out / ".tubemesh-partial-4194303");
  ASSERT_EQ(run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --stop-after centerline -q").exit_code, 0);
  EXPECT_EQ(listing(), (std::set<std::string>{"centerline.vtp", "notes.txt", "repaired.vtp", "report.json"}));
  // A run that fails after it started leaves none of the earlier results.
  const auto failed = run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --inlet 9 -q");
  ASSERT_EQ(failed.exit_code, 2) << failed.stderr_text;
  EXPECT_EQ(listing(), (std::set<std::string>{"notes.txt"}));
  // Every file and folder the fullest run writes is among the names a run removes.
  ASSERT_EQ(run_cli("mesh " + quoted(input) + " -o " + quoted(out) +
                    " --levels 1 --formats vtu,msh,foam,inp,exo --wall-thickness 0.1r --extend 1 -q")
                .exit_code,
            0);
  for (const std::string& name : listing()) {
    if (name == "notes.txt") continue;
    EXPECT_NE(std::find(result_names().begin(), result_names().end(), name), result_names().end()) << name;
  }
  EXPECT_EQ(listing().size(), result_names().size() + 1);
  // An input among the results' names, meshed into its own folder, is not removed.
  ASSERT_EQ(run_cli("mesh " + quoted(input) + " -o " + quoted(out) + " --stop-after surface -q").exit_code, 0);
  ASSERT_EQ(run_cli("mesh " + quoted(out / "surface.vtp") + " -o " + quoted(out) + " --stop-after repair -q").exit_code,
            0);
  EXPECT_TRUE(std::filesystem::exists(out / "surface.vtp"));
}

TEST(Cli, TheSameInputGivesTheSameBytesTwiceAndOnOneThread) {
  const auto dir = fresh_temp_dir("cli_determinism");
  const auto input = dir / "y.stl";
  ASSERT_EQ(run_cli("example y -o " + quoted(input) + " -q").exit_code, 0);
  const auto bytes = [](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  std::vector<std::string> files;
  for (const std::string run : {"first --threads 0", "second", "one --threads 1"}) {
    const std::string name = run.substr(0, run.find(' '));
    const std::string flags = run.find(' ') == std::string::npos ? "" : run.substr(run.find(' '));
    ASSERT_EQ(run_cli("mesh " + quoted(input) + " -o " + quoted(dir / name) + flags + " -q").exit_code, 0) << run;
    files.push_back(bytes(dir / name / "hex.vtu"));
  }
  ASSERT_GT(files[0].size(), 1000u);
  EXPECT_TRUE(files[1] == files[0]) << "a second run wrote another hex.vtu";
  EXPECT_TRUE(files[2] == files[0]) << "one thread wrote another hex.vtu";
}

TEST(Cli, QualityOfAHexAndQuadFile) {
  const auto dir = fresh_temp_dir("cli_quality");
  HexMesh cube;
  for (int i = 0; i < 8; ++i) cube.points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  cube.hexes.push_back({0, 1, 3, 2, 4, 5, 7, 6});
  write_vtu(dir / "cube.vtu", cube);
  const auto r = run_cli("quality " + quoted(dir / "cube.vtu"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("hex: 1 cells, scaled Jacobian min 1.000000 median 1.000000 max 1.000000"),
            std::string::npos)
      << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("inverted: 0"), std::string::npos) << r.stdout_text;
  cube.hexes[0] = {0, 2, 3, 1, 4, 6, 7, 5};  // mirrored: inverted
  write_vtu(dir / "inverted.vtu", cube);
  EXPECT_NE(run_cli("quality " + quoted(dir / "inverted.vtu")).stdout_text.find("inverted: 1"), std::string::npos);
  EXPECT_EQ(run_cli("quality " + quoted(dir / "missing.vtu")).exit_code, 2);
}

}  // namespace
}  // namespace tubemesh
