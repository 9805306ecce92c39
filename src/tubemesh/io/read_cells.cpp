// SPDX-License-Identifier: GPL-3.0-or-later
// VTK reads the VTK XML files; Gmsh MSH 4.1 is parsed here (VTK 9.1 has no reader for it and the
// format is small), only as far as nodes and elements go.
#include "tubemesh/io/read_cells.h"

#include <vtkCellArray.h>
#include <vtkCellTypes.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <fstream>
#include <new>
#include <stdexcept>
#include <unordered_map>

#include "tubemesh/core/error.h"
#include "tubemesh/io/file_extension.h"
#include "tubemesh/io/vtk_messages.h"
#include "tubemesh/io/vtk_xml_checks.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "read";

void copy_points(vtkPoints* points, CellMesh& mesh) {
  if (points == nullptr) return;
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
    double p[3];
    points->GetPoint(i, p);
    mesh.hexes.points.emplace_back(p[0], p[1], p[2]);
  }
  mesh.quads.points = mesh.hexes.points;
}

template <std::size_t N>
std::array<int, N> cell_ids(vtkIdType count, const vtkIdType* ids, std::size_t n_points,
                            const std::filesystem::path& path) {
  std::array<int, N> cell{};
  for (std::size_t k = 0; k < N && static_cast<vtkIdType>(k) < count; ++k) {
    if (ids[k] < 0 || static_cast<std::size_t>(ids[k]) >= n_points)
      throw IoError(kStage, path.string() + ": cell refers to point " + std::to_string(ids[k]) + " of " +
                                std::to_string(n_points));
    cell[k] = static_cast<int>(ids[k]);
  }
  return cell;
}

CellMesh read_vtu(const std::filesystem::path& path) {
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  if (!reader->CanReadFile(path.c_str()))
    throw IoError(kStage, path.string() + ": not a VTK XML UnstructuredGrid file");
  reader->SetFileName(path.c_str());
  take_vtk_message();
  reader->Update();
  const std::string message = take_vtk_message();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (reader->GetErrorCode() != 0 || grid == nullptr || !message.empty())
    throw IoError(kStage, path.string() + ": cannot parse: " + message);
  CellMesh mesh;
  copy_points(grid->GetPoints(), mesh);
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    vtkIdType count = 0;
    const vtkIdType* ids = nullptr;
    grid->GetCellPoints(c, count, ids);
    const int type = grid->GetCellType(c);
    if (type == VTK_HEXAHEDRON && count == 8)
      mesh.hexes.hexes.push_back(cell_ids<8>(count, ids, mesh.hexes.points.size(), path));
    else if (type == VTK_QUAD && count == 4)
      mesh.quads.quads.push_back(cell_ids<4>(count, ids, mesh.quads.points.size(), path));
    else
      ++mesh.other_cells;
  }
  return mesh;
}

CellMesh read_vtp_cells(const std::filesystem::path& path) {
  vtkNew<vtkXMLPolyDataReader> reader;
  if (!reader->CanReadFile(path.c_str())) throw IoError(kStage, path.string() + ": not a VTK XML PolyData file");
  reader->SetFileName(path.c_str());
  take_vtk_message();
  reader->Update();
  const std::string message = take_vtk_message();
  vtkPolyData* data = reader->GetOutput();
  if (reader->GetErrorCode() != 0 || data == nullptr || !message.empty())
    throw IoError(kStage, path.string() + ": cannot parse: " + message);
  CellMesh mesh;
  copy_points(data->GetPoints(), mesh);
  vtkIdType count = 0;
  const vtkIdType* ids = nullptr;
  vtkCellArray* polys = data->GetPolys();
  for (polys->InitTraversal(); polys->GetNextCell(count, ids);) {
    if (count == 4)
      mesh.quads.quads.push_back(cell_ids<4>(count, ids, mesh.quads.points.size(), path));
    else
      ++mesh.other_cells;
  }
  mesh.other_cells +=
      static_cast<std::size_t>(data->GetNumberOfVerts() + data->GetNumberOfLines() + data->GetNumberOfStrips());
  return mesh;
}

/// Moves to the line after "$<section>", or throws.
void seek_section(std::ifstream& in, const std::string& section, const std::filesystem::path& path) {
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("$" + section, 0) == 0) return;
  throw IoError(kStage, path.string() + ": no $" + section + " section");
}

CellMesh read_msh(const std::filesystem::path& path) {
  const auto file_size = static_cast<long long>(std::filesystem::file_size(path));
  std::ifstream in(path);
  seek_section(in, "MeshFormat", path);
  double version = 0;
  int binary = 1;
  in >> version >> binary;
  if (!in || version < 4.0 || version >= 5.0 || binary != 0)
    throw IoError(kStage, path.string() + ": only Gmsh MSH 4.x ASCII is read (found version " +
                              std::to_string(version) + (binary != 0 ? ", binary" : "") + ")");
  CellMesh mesh;
  std::unordered_map<long long, int> index_of_tag;
  seek_section(in, "Nodes", path);
  long long blocks = 0, total = 0, min_tag = 0, max_tag = 0;
  in >> blocks >> total >> min_tag >> max_tag;
  for (long long b = 0; in && b < blocks; ++b) {
    long long dim = 0, entity = 0, parametric = 0, count = 0;
    in >> dim >> entity >> parametric >> count;
    // A node takes at least 8 bytes ("1\n0 0 0\n"), so a count beyond the file size is corrupt.
    if (parametric != 0 || count < 0 || count > total || count > file_size)
      throw IoError(kStage,
                    path.string() + ": unsupported or corrupt node block (" + std::to_string(count) + " nodes)");
    std::vector<long long> tags(static_cast<std::size_t>(count));
    for (auto& t : tags) in >> t;
    for (long long t : tags) {
      double x = 0, y = 0, z = 0;
      in >> x >> y >> z;
      index_of_tag[t] = static_cast<int>(mesh.hexes.points.size());
      mesh.hexes.points.emplace_back(x, y, z);
    }
  }
  if (!in) throw IoError(kStage, path.string() + ": truncated $Nodes section");
  mesh.quads.points = mesh.hexes.points;
  auto node = [&](long long tag) {
    const auto it = index_of_tag.find(tag);
    if (it == index_of_tag.end())
      throw IoError(kStage, path.string() + ": element refers to unknown node " + std::to_string(tag));
    return it->second;
  };
  seek_section(in, "Elements", path);
  in >> blocks >> total >> min_tag >> max_tag;
  for (long long b = 0; in && b < blocks; ++b) {
    long long dim = 0, entity = 0, type = 0, count = 0;
    in >> dim >> entity >> type >> count;
    const int nodes = type == 5    ? 8
                      : type == 3  ? 4
                      : type == 2  ? 3
                      : type == 1  ? 2
                      : type == 15 ? 1
                      : type == 4  ? 4
                      : type == 6  ? 6
                      : type == 7  ? 5
                                   : -1;
    if (nodes < 0 || count < 0 || count > total)
      throw IoError(kStage, path.string() + ": unsupported element type " + std::to_string(type));
    for (long long e = 0; in && e < count; ++e) {
      long long tag = 0;
      in >> tag;
      std::array<int, 8> ids{};
      for (int k = 0; k < nodes; ++k) {
        long long t = 0;
        in >> t;
        ids[k] = node(t);
      }
      if (type == 5)
        mesh.hexes.hexes.push_back(ids);
      else if (type == 3)
        mesh.quads.quads.push_back({ids[0], ids[1], ids[2], ids[3]});
      else
        ++mesh.other_cells;
    }
  }
  if (!in) throw IoError(kStage, path.string() + ": truncated $Elements section");
  return mesh;
}

}  // namespace

CellMesh read_cell_mesh(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) throw IoError(kStage, path.string() + ": no such file");
  const std::string ext = lower_extension(path);
  try {
    if (ext == ".vtu" || ext == ".vtp") check_vtk_xml_counts(path, std::filesystem::file_size(path));
    if (ext == ".vtu") return read_vtu(path);
    if (ext == ".vtp") return read_vtp_cells(path);
    if (ext == ".msh") return read_msh(path);
  } catch (const std::bad_alloc&) {
    throw IoError(kStage, path.string() + ": file announces more data than memory can hold (corrupt?)");
  } catch (const std::length_error&) {
    throw IoError(kStage, path.string() + ": file announces more data than memory can hold (corrupt?)");
  }
  throw IoError(kStage, path.string() + ": unknown mesh extension '" + ext + "' (readable: .vtu .vtp .msh)");
}

}  // namespace tubemesh
