// SPDX-License-Identifier: GPL-3.0-or-later
// Writes the small valid seed files of fuzz/seeds/<format>/: a tetrahedron and a short open tube
// (3 rings x 8 segments) in every encoding the readers accept.  Usage: fuzz_make_seeds <seeds dir>
#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPLYWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>
#include <vtkSTLWriter.h>
#include <vtkXMLPolyDataWriter.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <vector>

namespace {

struct Shape {
  std::vector<std::array<double, 3>> points;
  std::vector<std::vector<int>> polygons;  // quads or triangles
};

Shape tube(bool quads) {
  constexpr int rings = 3;
  constexpr int segments = 8;
  Shape s;
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * std::numbers::pi * k / segments;
      s.points.push_back({std::cos(a), std::sin(a), 1.0 * r});
    }
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const int a = r * segments + k, b = r * segments + (k + 1) % segments;
      const int c = b + segments, d = a + segments;
      if (quads)
        s.polygons.push_back({a, b, c, d});
      else {
        s.polygons.push_back({a, b, c});
        s.polygons.push_back({a, c, d});
      }
    }
  return s;
}

Shape tetrahedron() {
  return {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}};
}

vtkNew<vtkPolyData> polydata(const Shape& s) {
  vtkNew<vtkPolyData> data;
  vtkNew<vtkPoints> points;
  for (const auto& p : s.points) points->InsertNextPoint(p[0], p[1], p[2]);
  vtkNew<vtkCellArray> polys;
  for (const auto& f : s.polygons) {
    polys->InsertNextCell(static_cast<vtkIdType>(f.size()));
    for (int v : f) polys->InsertCellPoint(v);
  }
  data->SetPoints(points);
  data->SetPolys(polys);
  return data;
}

std::array<double, 3> normal(const Shape& s, const std::vector<int>& f) {
  const auto &a = s.points[f[0]], &b = s.points[f[1]], &c = s.points[f[2]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

void ascii_stl(const std::filesystem::path& path, const Shape& s) {
  std::ofstream out(path);
  out << "solid seed\n";
  for (const auto& f : s.polygons) {
    const auto n = normal(s, f);
    out << "facet normal " << n[0] << ' ' << n[1] << ' ' << n[2] << "\nouter loop\n";
    for (int v : f) out << "vertex " << s.points[v][0] << ' ' << s.points[v][1] << ' ' << s.points[v][2] << '\n';
    out << "endloop\nendfacet\n";
  }
  out << "endsolid seed\n";
}

void obj(const std::filesystem::path& path, const Shape& s, bool attributes) {
  std::ofstream out(path);
  out << "# seed\no seed\n";
  for (const auto& p : s.points) out << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  if (attributes)
    for (const auto& p : s.points)
      out << "vt " << 0.5 * (p[0] + 1) << ' ' << 0.5 * p[2] << "\nvn " << p[0] << ' ' << p[1] << " 0\n";
  for (const auto& f : s.polygons) {
    out << 'f';
    for (int v : f) {
      out << ' ' << v + 1;
      if (attributes) out << '/' << v + 1 << '/' << v + 1;
    }
    out << '\n';
  }
}

void ascii_ply(const std::filesystem::path& path, const Shape& s) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\ncomment seed\nelement vertex " << s.points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << s.polygons.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : s.points) out << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const auto& f : s.polygons) {
    out << f.size();
    for (int v : f) out << ' ' << v;
    out << '\n';
  }
}

void off(const std::filesystem::path& path, const Shape& s) {
  std::ofstream out(path);
  out << "OFF\n# seed\n" << s.points.size() << ' ' << s.polygons.size() << " 0\n";
  for (const auto& p : s.points) out << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const auto& f : s.polygons) {
    out << f.size();
    for (int v : f) out << ' ' << v;
    out << '\n';
  }
}

/// Two unit hexes stacked along z and their 10 boundary quads, Gmsh MSH 4.1 ASCII.
void msh(const std::filesystem::path& path) {
  std::ofstream out(path);
  out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 12 1 12\n3 1 0 12\n";
  for (int i = 1; i <= 12; ++i) out << i << '\n';
  for (int z = 0; z < 3; ++z) out << "0 0 " << z << "\n1 0 " << z << "\n1 1 " << z << "\n0 1 " << z << '\n';
  out << "$EndNodes\n$Elements\n2 12 1 12\n3 1 5 2\n"
      << "1 1 2 3 4 5 6 7 8\n2 5 6 7 8 9 10 11 12\n"
      << "2 1 3 10\n"
      << "3 1 4 3 2\n4 9 10 11 12\n"
      << "5 1 2 6 5\n6 2 3 7 6\n7 3 4 8 7\n8 4 1 5 8\n"
      << "9 5 6 10 9\n10 6 7 11 10\n11 7 8 12 11\n12 8 5 9 12\n$EndElements\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds <seeds dir>\n";
    return 2;
  }
  const std::filesystem::path root = argv[1];
  for (const char* f : {"stl", "obj", "ply", "off", "vtp", "vtk", "msh"}) std::filesystem::create_directories(root / f);
  const Shape tri = tube(false), quad = tube(true), tet = tetrahedron();

  ascii_stl(root / "stl/tube_ascii.stl", tri);
  ascii_stl(root / "stl/tetra_ascii.stl", tet);
  {
    vtkNew<vtkSTLWriter> w;
    w->SetInputData(polydata(tri));
    w->SetFileTypeToBinary();
    w->SetFileName((root / "stl/tube_binary.stl").c_str());
    w->Write();
  }
  obj(root / "obj/tube_quads_vt_vn.obj", quad, true);
  obj(root / "obj/tetra.obj", tet, false);
  ascii_ply(root / "ply/tube_ascii.ply", quad);
  {
    vtkNew<vtkPLYWriter> w;
    w->SetInputData(polydata(tri));
    w->SetFileTypeToBinary();
    w->SetFileName((root / "ply/tube_binary.ply").c_str());
    w->Write();
  }
  off(root / "off/tube_quads.off", quad);
  off(root / "off/tetra.off", tet);
  for (int mode = 0; mode < 4; ++mode) {
    static const char* names[] = {"ascii", "binary", "appended", "zlib"};
    vtkNew<vtkXMLPolyDataWriter> w;
    w->SetInputData(polydata(mode == 1 ? quad : tri));
    if (mode == 0) w->SetDataModeToAscii();
    if (mode == 1) w->SetDataModeToBinary();
    if (mode >= 2) w->SetDataModeToAppended();
    if (mode == 3)
      w->SetCompressorTypeToZLib();
    else
      w->SetCompressorTypeToNone();
    w->SetEncodeAppendedData(mode == 3);
    w->SetFileName((root / (std::string("vtp/tube_") + names[mode] + ".vtp")).c_str());
    w->Write();
  }
  for (int binary = 0; binary < 2; ++binary) {
    vtkNew<vtkPolyDataWriter> w;
    w->SetInputData(polydata(binary ? tri : quad));
    if (binary)
      w->SetFileTypeToBinary();
    else
      w->SetFileTypeToASCII();
    w->SetFileName((root / (binary ? "vtk/tube_binary.vtk" : "vtk/tube_quads_ascii.vtk")).c_str());
    w->Write();
  }
  msh(root / "msh/two_hexes.msh");
  return 0;
}
