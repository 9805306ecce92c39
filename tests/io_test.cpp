// SPDX-License-Identifier: GPL-3.0-or-later
// Readers are fed files written by VTK's own writers (every VTP encoding, STL and PLY in ASCII
// and binary, legacy VTK) and by hand (OBJ, OFF); our writers are read back by VTK's readers and
// by the gmsh program, so neither side is checked only against itself.
#include <exodusII.h>
#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPLYWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>
#include <vtkSTLWriter.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <fstream>
#include <set>
#include <sstream>

#include "test_support.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_cells.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/io/write_openfoam.h"

namespace tubemesh {
namespace {

vtkNew<vtkPolyData> polydata_of(const TriangleMesh& mesh) {
  vtkNew<vtkPolyData> data;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (const Vec3& p : mesh.points) points->InsertNextPoint(p.x(), p.y(), p.z());
  vtkNew<vtkCellArray> polys;
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  data->SetPoints(points);
  data->SetPolys(polys);
  return data;
}

void expect_same_surface(const PolygonSoup& soup, const TriangleMesh& mesh, double tolerance) {
  ASSERT_EQ(soup.polygons.size(), mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    ASSERT_EQ(soup.polygons[f].size(), 3u);
    for (int k = 0; k < 3; ++k)
      EXPECT_LE((soup.points[soup.polygons[f][k]] - mesh.points[mesh.triangles[f][k]]).norm(), tolerance);
  }
}

class ReadSurface : public ::testing::Test {
 protected:
  std::filesystem::path dir_ = testing::fresh_temp_dir("io_read");
  TriangleMesh mesh_ = testing::open_cylinder(5, 8, 1.5, 3.0);
};

TEST_F(ReadSurface, VtpInEveryEncoding) {
  const auto data = polydata_of(mesh_);
  struct Variant {
    const char* name;
    int mode;
    bool zlib;
  };
  for (const Variant v :
       {Variant{"ascii", vtkXMLWriter::Ascii, false}, Variant{"binary", vtkXMLWriter::Binary, false},
        Variant{"appended", vtkXMLWriter::Appended, false}, Variant{"zlib", vtkXMLWriter::Appended, true}}) {
    const auto path = dir_ / (std::string(v.name) + ".vtp");
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetInputData(data);
    writer->SetFileName(path.c_str());
    writer->SetDataMode(v.mode);
    if (v.zlib)
      writer->SetCompressorTypeToZLib();
    else
      writer->SetCompressorTypeToNone();
    ASSERT_EQ(writer->Write(), 1);
    SCOPED_TRACE(v.name);
    expect_same_surface(read_polygon_soup(path), mesh_, 1e-12);
  }
}

TEST_F(ReadSurface, StlAsciiAndBinary) {
  for (const bool binary : {false, true}) {
    const auto path = dir_ / (binary ? "binary.stl" : "ascii.stl");
    vtkNew<vtkSTLWriter> writer;
    writer->SetInputData(polydata_of(mesh_));
    writer->SetFileName(path.c_str());
    binary ? writer->SetFileTypeToBinary() : writer->SetFileTypeToASCII();
    ASSERT_EQ(writer->Write(), 1);
    const PolygonSoup soup = read_polygon_soup(path);
    EXPECT_EQ(soup.polygons.size(), mesh_.triangles.size()) << path;
    EXPECT_EQ(soup.points.size(), mesh_.points.size()) << path;  // VTK welds STL's repeated corners
  }
}

TEST_F(ReadSurface, PlyAsciiAndBinary) {
  for (const bool binary : {false, true}) {
    const auto path = dir_ / (binary ? "binary.ply" : "ascii.ply");
    vtkNew<vtkPLYWriter> writer;
    writer->SetInputData(polydata_of(mesh_));
    writer->SetFileName(path.c_str());
    binary ? writer->SetFileTypeToBinary() : writer->SetFileTypeToASCII();
    ASSERT_EQ(writer->Write(), 1);
    expect_same_surface(read_polygon_soup(path), mesh_, 1e-5);  // PLY stores floats
  }
}

TEST_F(ReadSurface, LegacyVtk) {
  const auto path = dir_ / "legacy.vtk";
  vtkNew<vtkPolyDataWriter> writer;
  writer->SetInputData(polydata_of(mesh_));
  writer->SetFileName(path.c_str());
  ASSERT_EQ(writer->Write(), 1);
  expect_same_surface(read_polygon_soup(path), mesh_, 1e-9);  // legacy ASCII keeps ~11 digits
}

TEST_F(ReadSurface, ObjWithQuadsAndTextureIndices) {
  const std::string vertices =
      "# unit square tube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
  const auto plain = dir_ / "plain.obj";
  std::ofstream(plain) << vertices << "f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  const auto textured = dir_ / "textured.obj";
  std::ofstream(textured) << vertices << "vt 0 0\nvn 0 0 1\n"
                          << "f 1/1/1 2/1/1 6/1/1 5/1/1\nf 2/1/1 3/1/1 7/1/1 6/1/1\nf 3/1/1 4/1/1 8/1/1 7/1/1\n"
                          << "f 4/1/1 1/1/1 5/1/1 8/1/1\n";
  for (const auto& path : {plain, textured}) {
    const PolygonSoup soup = read_polygon_soup(path);
    ASSERT_EQ(soup.polygons.size(), 4u) << path;
    const std::vector<int>& first = soup.polygons[0];
    ASSERT_EQ(first.size(), 4u);
    EXPECT_EQ((soup.points[first[2]] - Vec3(1, 0, 1)).norm(), 0.0) << path;
  }
}

TEST_F(ReadSurface, ObjFacesVtkWouldSkipAreAnErrorNotALoss) {
  const auto path = dir_ / "mixed.obj";
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nvt 0 0\nvn 0 0 1\n"
                      << "f 1/1/1 2/1/1 6/1/1 5/1/1\nf 2 3 7 6\nf 3 4 8 7\nf 4//1 1//1 5//1 8//1\n";
  EXPECT_THROW((void)read_polygon_soup(path), IoError);
}

TEST_F(ReadSurface, Off) {
  const auto path = dir_ / "tube.off";
  {
    std::ofstream out(path);
    out << "OFF\n# comment\n" << mesh_.points.size() << ' ' << mesh_.triangles.size() << " 0\n";
    out.precision(17);
    for (const Vec3& p : mesh_.points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    for (const auto& t : mesh_.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  }
  expect_same_surface(read_polygon_soup(path), mesh_, 1e-12);
}

TEST_F(ReadSurface, RefusesBadFilesWithAnIoError) {
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  };
  const std::string stl_header(80, ' ');
  const std::uint32_t claimed = 1000;
  std::string truncated = stl_header + std::string(reinterpret_cast<const char*>(&claimed), 4) + std::string(70, 'x');
  const std::vector<std::pair<std::filesystem::path, std::string>> cases = {
      {write("empty.stl", ""), "empty"},
      {write("truncated.stl", truncated), "truncated"},
      {write("random.ply", "\x13\x07garbage\xff\xfe"), "not a PLY"},
      {write("random.vtp", "\x01\x02\x03 random bytes"), ""},
      {write("huge.off", "OFF\n1000000000 1000000000 0\n0 0 0\n"), "malformed OFF"},
      {write("surface.xyz", "1 2 3\n"), "unknown file extension"},
      {dir_ / "missing.stl", "no such file"},
      {dir_, "not a regular file"},
  };
  for (const auto& [path, expected] : cases) {
    try {
      (void)read_polygon_soup(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const IoError& e) {
      EXPECT_EQ(e.stage(), "read");
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

TEST(WriteMesh, VtpReadBackByVtkWithCellData) {
  const auto dir = testing::fresh_temp_dir("io_write_vtp");
  TriangleMesh mesh = testing::open_cylinder(4, 6);
  std::vector<std::int32_t> ids(mesh.triangles.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int32_t>(i % 3);
  std::vector<double> heights;
  for (const Vec3& p : mesh.points) heights.push_back(p.z());
  mesh.attributes.cell_data.push_back({"BranchId", ids});
  mesh.attributes.point_data.push_back({"Height", heights});
  write_vtp(dir / "mesh.vtp", mesh);
  EXPECT_FALSE(std::filesystem::exists(dir / "mesh.vtp.part"));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((dir / "mesh.vtp").c_str());
  reader->Update();
  vtkPolyData* data = reader->GetOutput();
  ASSERT_EQ(data->GetNumberOfPoints(), static_cast<vtkIdType>(mesh.points.size()));
  ASSERT_EQ(data->GetNumberOfPolys(), static_cast<vtkIdType>(mesh.triangles.size()));
  vtkDataArray* branch = data->GetCellData()->GetArray("BranchId");
  ASSERT_NE(branch, nullptr);
  for (vtkIdType i = 0; i < branch->GetNumberOfTuples(); ++i) EXPECT_EQ(branch->GetTuple1(i), ids[i]);
  vtkDataArray* height = data->GetPointData()->GetArray("Height");
  ASSERT_NE(height, nullptr);
  for (vtkIdType i = 0; i < height->GetNumberOfTuples(); ++i) EXPECT_DOUBLE_EQ(height->GetTuple1(i), heights[i]);
  // And our own reader agrees with VTK's about the geometry.
  expect_same_surface(read_polygon_soup(dir / "mesh.vtp"), mesh, 0.0);
}

TEST(WriteMesh, StlAndObjReadBack) {
  const auto dir = testing::fresh_temp_dir("io_write_stl");
  const TriangleMesh mesh = testing::open_cylinder(4, 6);
  write_surface(dir / "mesh.stl", mesh);
  write_surface(dir / "mesh.obj", mesh);
  expect_same_surface(read_polygon_soup(dir / "mesh.obj"), mesh, 1e-6);  // VTK's OBJ reader keeps floats
  const PolygonSoup stl = read_polygon_soup(dir / "mesh.stl");
  EXPECT_EQ(stl.polygons.size(), mesh.triangles.size());
  EXPECT_EQ(stl.points.size(), mesh.points.size());
  EXPECT_THROW(write_surface(dir / "mesh.xyz", mesh), IoError);
}

TEST(WriteMesh, CenterlineVtpHasRadiusNodeTypeAndBranchId) {
  const auto dir = testing::fresh_temp_dir("io_write_centerline");
  CenterlineGraph graph;
  graph.nodes = {{Vec3(0, 0, 0), 1.0, NodeType::vessel_end},
                 {Vec3(0, 0, 1), 0.9, NodeType::junction},
                 {Vec3(1, 0, 2), 0.5, NodeType::vessel_end},
                 {Vec3(-1, 0, 2), 0.6, NodeType::blind_end}};
  graph.edges = {{0, 1}, {1, 2}, {1, 3}};
  graph.edge_branch = {0, 1, 2};
  write_vtp(dir / "centerline.vtp", graph);
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((dir / "centerline.vtp").c_str());
  reader->Update();
  vtkPolyData* data = reader->GetOutput();
  ASSERT_EQ(data->GetNumberOfLines(), 3);
  EXPECT_EQ(data->GetPointData()->GetArray("NodeType")->GetTuple1(3), 3.0);
  EXPECT_EQ(data->GetPointData()->GetArray("Radius")->GetTuple1(1), 0.9);
  EXPECT_EQ(data->GetCellData()->GetArray("BranchId")->GetTuple1(2), 2.0);
}

/// A 2 x 2 x 2 block of unit hexes in VTK order, its 24 boundary quads facing out, and labels.
void hex_block(HexMesh& hexes, QuadMesh& boundary) {
  auto id = [](int i, int j, int k) { return i + 3 * j + 9 * k; };
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) hexes.points.emplace_back(i, j, k);
  std::vector<std::int32_t> branch;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        hexes.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
        branch.push_back(k);  // bottom layer branch 0, top layer branch 1
      }
  hexes.attributes.cell_data.push_back({"BranchId", branch});
  boundary.points = hexes.points;
  std::vector<std::int32_t> patch;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      boundary.quads.push_back({id(a, b, 0), id(a, b + 1, 0), id(a + 1, b + 1, 0), id(a + 1, b, 0)});  // z = 0: end 1
      patch.push_back(1);
      boundary.quads.push_back({id(a, b, 2), id(a + 1, b, 2), id(a + 1, b + 1, 2), id(a, b + 1, 2)});  // z = 2: end 2
      patch.push_back(2);
      boundary.quads.push_back({id(a, 0, b), id(a + 1, 0, b), id(a + 1, 0, b + 1), id(a, 0, b + 1)});
      boundary.quads.push_back({id(a, 2, b), id(a, 2, b + 1), id(a + 1, 2, b + 1), id(a + 1, 2, b)});
      boundary.quads.push_back({id(0, a, b), id(0, a, b + 1), id(0, a + 1, b + 1), id(0, a + 1, b)});
      boundary.quads.push_back({id(2, a, b), id(2, a + 1, b), id(2, a + 1, b + 1), id(2, a, b + 1)});
      patch.insert(patch.end(), {0, 0, 0, 0});
    }
  boundary.attributes.cell_data.push_back({"PatchId", patch});
}

TEST(WriteMesh, VtuReadBackByVtkAsHexahedra) {
  const auto dir = testing::fresh_temp_dir("io_write_vtu");
  HexMesh hexes;
  QuadMesh boundary;
  hex_block(hexes, boundary);
  write_vtu(dir / "hex.vtu", hexes);
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "hex.vtu").c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfCells(), 8);
  for (vtkIdType c = 0; c < 8; ++c) EXPECT_EQ(grid->GetCellType(c), 12);
  EXPECT_EQ(grid->GetCellData()->GetArray("BranchId")->GetTuple1(7), 1.0);
  const CellMesh back = read_cell_mesh(dir / "hex.vtu");
  EXPECT_EQ(back.hexes.hexes, hexes.hexes);
}

/// The labels of an OpenFOAM ASCII list file (owner, neighbour): the numbers between its parentheses.
std::vector<int> foam_labels(const std::filesystem::path& path) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream list(text.substr(text.find("\n(") + 2));
  std::vector<int> labels;
  for (int label = 0; list >> label;) labels.push_back(label);
  return labels;
}

TEST(WriteMesh, OpenFoamFacesAreOrientedFromTheirCellsInUpperTriangularOrder) {
  const auto dir = testing::fresh_temp_dir("io_write_foam");
  HexMesh hexes;
  QuadMesh boundary;
  hex_block(hexes, boundary);
  // The walls' PatchId 0 last, as the pipeline orders them.
  write_openfoam_case(dir, hexes, boundary, {{2, "outlet_1", "patch"}, {1, "inlet", "patch"}, {0, "walls", "wall"}},
                      {"inlet", 4.0, 0.02, 100.0, 2.0, 50});
  const std::vector<int> owner = foam_labels(dir / "constant/polyMesh/owner");
  const std::vector<int> neighbour = foam_labels(dir / "constant/polyMesh/neighbour");
  // 2 x 2 x 2 hexes: 12 inner faces, 24 boundary faces.
  ASSERT_EQ(owner.size(), 36u);
  ASSERT_EQ(neighbour.size(), 12u);
  for (std::size_t f = 0; f < neighbour.size(); ++f) {
    EXPECT_LT(owner[f], neighbour[f]);
    if (f > 0) {
      EXPECT_LE(std::pair(owner[f - 1], neighbour[f - 1]), std::pair(owner[f], neighbour[f]));
    }
  }
  std::ifstream in(dir / "constant/polyMesh/boundary");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_LT(text.find("outlet_1"), text.find("inlet"));
  EXPECT_NE(text.find("startFace       16;"), std::string::npos) << text;  // inlet after outlet_1's 4
  EXPECT_NE(text.find("inGroups        1(wall)"), std::string::npos) << text;
  for (const char* file : {"0/U", "0/p", "system/controlDict", "system/fvSchemes", "system/fvSolution",
                           "constant/transportProperties", "constant/polyMesh/cellZones"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / file)) << file;
  // OpenFOAM judges it where it is installed.
  const std::string check = "bash -c 'source /usr/share/openfoam/etc/bashrc >/dev/null 2>&1; checkMesh -case \"" +
                            dir.string() + "\" -allGeometry -allTopology' > \"" + (dir / "check.log").string() +
                            "\" 2>&1";
  if (std::system("test -f /usr/share/openfoam/etc/bashrc") != 0) GTEST_SKIP() << "OpenFOAM not installed";
  std::system(check.c_str());
  std::ifstream log(dir / "check.log");
  const std::string verdict((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(verdict.find("Mesh OK."), std::string::npos) << verdict;
}

TEST(WriteMesh, ExodusSideSetsAreTheBoundaryQuadsOfEachPatch) {
  const auto dir = testing::fresh_temp_dir("io_write_exodus");
  HexMesh hexes;
  QuadMesh boundary;
  hex_block(hexes, boundary);
  const auto path = dir / "hex.exo";
  write_exodus(path, hexes, boundary, {"walls", "inlet", "outlet_1"});
  // Read back through the library, whose own side numbering gives each side's nodes.
  int cpu_word = sizeof(double), io_word = 0;
  float version = 0.0f;
  const int exo = ex_open(path.c_str(), EX_READ, &cpu_word, &io_word, &version);
  ASSERT_GE(exo, 0);
  char title[MAX_LINE_LENGTH + 1] = {};
  int dimensions = 0, nodes = 0, elements = 0, blocks = 0, node_sets = 0, side_sets = 0;
  ASSERT_GE(ex_get_init(exo, title, &dimensions, &nodes, &elements, &blocks, &node_sets, &side_sets), 0);
  EXPECT_EQ(nodes, 27);
  EXPECT_EQ(elements, 8);
  EXPECT_EQ(blocks, 2);  // the two branches
  ASSERT_EQ(side_sets, 3);
  std::vector<std::string> names(3, std::string(MAX_STR_LENGTH + 1, '\0'));
  std::vector<char*> name_pointers;
  for (std::string& name : names) name_pointers.push_back(name.data());
  ASSERT_GE(ex_get_names(exo, EX_SIDE_SET, name_pointers.data()), 0);
  for (int set = 1; set <= 3; ++set) {
    const char* const want[] = {"walls", "inlet", "outlet_1"};
    EXPECT_STREQ(name_pointers[set - 1], want[set - 1]);
    std::set<std::array<int, 4>> expected;
    const auto* patch = std::get_if<std::vector<std::int32_t>>(&boundary.attributes.cell_data[0].values);
    for (std::size_t q = 0; q < boundary.quads.size(); ++q)
      if ((*patch)[q] == set - 1) {
        std::array<int, 4> key = boundary.quads[q];
        for (int& v : key) ++v;
        std::sort(key.begin(), key.end());
        expected.insert(key);
      }
    int sides = 0, factors = 0;
    ASSERT_GE(ex_get_side_set_param(exo, set, &sides, &factors), 0);
    ASSERT_EQ(static_cast<std::size_t>(sides), expected.size());
    std::vector<int> counts(sides), side_nodes(4 * sides);
    ASSERT_GE(ex_get_side_set_node_list(exo, set, counts.data(), side_nodes.data()), 0);
    std::set<std::array<int, 4>> found;
    for (int k = 0; k < sides; ++k) {
      ASSERT_EQ(counts[k], 4);
      std::array<int, 4> key{side_nodes[4 * k], side_nodes[4 * k + 1], side_nodes[4 * k + 2], side_nodes[4 * k + 3]};
      std::sort(key.begin(), key.end());
      found.insert(key);
    }
    EXPECT_EQ(found, expected) << "side set " << set;
  }
  ex_close(exo);
}

TEST(WriteMesh, MshIsReadByGmshWithPhysicalGroups) {
  if (std::system("command -v gmsh >/dev/null 2>&1") != 0) GTEST_SKIP() << "gmsh program not installed";
  const auto dir = testing::fresh_temp_dir("io_write_msh");
  HexMesh hexes;
  QuadMesh boundary;
  hex_block(hexes, boundary);
  const auto msh = dir / "hex.msh";
  write_msh(msh, hexes, boundary, {"walls", "inlet", "outlet_1"});
  const auto vtk = dir / "from_gmsh.vtk";
  const auto log = dir / "gmsh.log";
  const std::string command =
      "gmsh -v 2 '" + msh.string() + "' -0 -o '" + vtk.string() + "' -format vtk > '" + log.string() + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("Error"), std::string::npos) << text;
  vtkNew<vtkUnstructuredGridReader> reader;
  reader->SetFileName(vtk.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  int hex_cells = 0, quad_cells = 0;
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    hex_cells += grid->GetCellType(c) == 12;
    quad_cells += grid->GetCellType(c) == 9;
  }
  EXPECT_EQ(hex_cells, 8);
  EXPECT_EQ(quad_cells, 24);
  // The physical group names are in the file as written.
  std::ifstream msh_in(msh);
  const std::string msh_text((std::istreambuf_iterator<char>(msh_in)), std::istreambuf_iterator<char>());
  for (const char* name : {"\"walls\"", "\"inlet\"", "\"outlet_1\"", "\"branch_0\"", "\"branch_1\""})
    EXPECT_NE(msh_text.find(name), std::string::npos) << name;
  const CellMesh back = read_cell_mesh(msh);
  EXPECT_EQ(back.hexes.hexes.size(), 8u);
  EXPECT_EQ(back.quads.quads.size(), 24u);
}

}  // namespace
}  // namespace tubemesh
