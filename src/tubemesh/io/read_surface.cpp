// SPDX-License-Identifier: GPL-3.0-or-later
// Surface readers.  VTK 9.1 reads STL, OBJ, VTP (every encoding: ASCII, base64, appended raw,
// zlib) and legacy VTK; CGAL reads OFF, which VTK lacks, and PLY, which VTK reads unsafely.  Before
// handing a file to a reader we check what a reader would trust blindly (sizes, counts, indices),
// so that a truncated or hostile file is refused with a message instead of crashing or allocating
// wildly (surface_checks.h, vtk_xml_checks.h).
#include "tubemesh/io/read_surface.h"

#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkSTLReader.h>
#include <vtkXMLPolyDataReader.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/PLY.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <limits>
#include <sstream>

#include "tubemesh/core/error.h"
#include "tubemesh/io/file_extension.h"
#include "tubemesh/io/surface_checks.h"
#include "tubemesh/io/vtk_messages.h"
#include "tubemesh/io/vtk_xml_checks.h"

namespace tubemesh {
namespace {

using namespace detail;

constexpr const char* kStage = "read";

/// The spacing of numbers of `bits` significant bits at the largest coordinate of `points`.
double resolution(const std::vector<Vec3>& points, int bits) {
  double largest = 0.0;
  for (const Vec3& p : points)
    if (p.allFinite()) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  return number_spacing(largest, bits);
}

PolygonSoup soup_from_polydata(vtkPolyData* data) {
  PolygonSoup soup;
  if (data == nullptr) return soup;
  if (vtkPoints* points = data->GetPoints()) {
    soup.points.resize(static_cast<std::size_t>(points->GetNumberOfPoints()));
    for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
      double p[3];
      points->GetPoint(i, p);
      soup.points[static_cast<std::size_t>(i)] = Vec3(p[0], p[1], p[2]);
    }
    const bool floats = points->GetDataType() == VTK_FLOAT;
    soup.resolution =
        resolution(soup.points, floats ? std::numeric_limits<float>::digits : std::numeric_limits<double>::digits);
  }
  const auto n_points = static_cast<vtkIdType>(soup.points.size());
  auto copy_cell = [&](vtkIdType count, const vtkIdType* ids, std::vector<int>& out) {
    out.clear();
    for (vtkIdType k = 0; k < count; ++k) {
      if (ids[k] < 0 || ids[k] >= n_points)
        throw IoError(kStage, "cell refers to point " + std::to_string(ids[k]) + " but the file has " +
                                  std::to_string(n_points) + " points");
      out.push_back(static_cast<int>(ids[k]));
    }
  };
  vtkIdType count = 0;
  const vtkIdType* ids = nullptr;
  std::vector<int> cell;
  if (vtkCellArray* polys = data->GetPolys()) {
    for (polys->InitTraversal(); polys->GetNextCell(count, ids);) {
      copy_cell(count, ids, cell);
      soup.polygons.push_back(cell);
    }
  }
  if (vtkCellArray* strips = data->GetStrips()) {
    // A strip (a b c d ...) is the triangles (a b c), (c b d), ... with alternating orientation.
    for (strips->InitTraversal(); strips->GetNextCell(count, ids);) {
      copy_cell(count, ids, cell);
      for (std::size_t k = 2; k < cell.size(); ++k) {
        if (k % 2 == 0)
          soup.polygons.push_back({cell[k - 2], cell[k - 1], cell[k]});
        else
          soup.polygons.push_back({cell[k - 1], cell[k - 2], cell[k]});
      }
    }
  }
  soup.ignored_cells = static_cast<std::size_t>(data->GetNumberOfVerts() + data->GetNumberOfLines());
  return soup;
}

template <typename Reader>
PolygonSoup read_with_vtk(const std::filesystem::path& path, Reader* reader) {
  take_vtk_message();  // drop anything an earlier reader left
  reader->SetFileName(path.c_str());
  reader->Update();
  const std::string message = take_vtk_message();
  if (reader->GetErrorCode() != 0 || !message.empty())
    throw IoError(kStage, path.string() + ": " + (message.empty() ? "VTK reader failed" : message));
  return soup_from_polydata(reader->GetOutput());
}

/// A polygon soup read by one of CGAL's soup readers, with every index checked against the points.
template <typename ReadSoup>
PolygonSoup read_with_cgal(const std::filesystem::path& path, const char* format, ReadSoup read_soup) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  std::ifstream in(path, std::ios::binary);
  if (!read_soup(in, points, polygons)) throw IoError(kStage, path.string() + ": malformed " + format + " file");
  PolygonSoup soup;
  for (const Point& p : points) soup.points.emplace_back(p.x(), p.y(), p.z());
  soup.resolution = resolution(soup.points, std::numeric_limits<double>::digits);
  for (const auto& polygon : polygons) {
    std::vector<int> cell;
    for (std::size_t v : polygon) {
      if (v >= points.size())
        throw IoError(kStage, path.string() + ": face refers to vertex " + std::to_string(v) + " but the file has " +
                                  std::to_string(points.size()) + " vertices");
      cell.push_back(static_cast<int>(v));
    }
    soup.polygons.push_back(std::move(cell));
  }
  return soup;
}

/// Whether a PLY header (checked already) declares the vertex's x as a 32-bit float.
bool ply_coordinates_are_floats(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
    std::istringstream words(line);
    std::string property, type, name;
    if (words >> property >> type >> name && property == "property" && name == "x")
      return type == "float" || type == "float32";
  }
  return false;
}

PolygonSoup read_by_extension(const std::filesystem::path& path, const std::string& ext, std::uintmax_t size) {
  if (ext == ".stl") {
    check_stl(path, size);
    vtkNew<vtkSTLReader> reader;
    return read_with_vtk(path, reader.Get());
  }
  if (ext == ".obj") {
    check_obj(path);
    vtkNew<vtkOBJReader> reader;
    return read_with_vtk(path, reader.Get());
  }
  if (ext == ".ply") {
    // VTK's PLY reader crashes on headers it half understands even after our checks (fuzzing
    // kept finding new ways); CGAL's soup reader is used instead, behind the same checks.
    if (read_prefix(path, 3) != "ply") throw IoError(kStage, path.string() + ": not a PLY file (no 'ply' magic)");
    check_ply(path, size);
    PolygonSoup soup = read_with_cgal(path, "PLY", [](std::istream& in, auto& points, auto& polygons) {
      return CGAL::IO::read_PLY(in, points, polygons, CGAL::parameters::verbose(false));
    });
    if (ply_coordinates_are_floats(path)) soup.resolution = resolution(soup.points, std::numeric_limits<float>::digits);
    return soup;
  }
  if (ext == ".vtp") {
    check_vtk_xml_counts(path, size);
    vtkNew<vtkXMLPolyDataReader> reader;
    return read_with_vtk(path, reader.Get());
  }
  if (ext == ".vtk") {
    vtkNew<vtkPolyDataReader> reader;
    reader->SetFileName(path.c_str());
    take_vtk_message();
    if (!reader->IsFilePolyData()) {
      const std::string message = take_vtk_message();
      throw IoError(kStage,
                    path.string() + ": not a legacy VTK PolyData file" + (message.empty() ? "" : ": " + message));
    }
    check_legacy_vtk(path, size);
    return read_with_vtk(path, reader.Get());
  }
  if (ext == ".off") {
    check_off(path, size);
    return read_with_cgal(path, "OFF", [](std::istream& in, auto& points, auto& polygons) {
      return CGAL::IO::read_OFF(in, points, polygons, CGAL::parameters::verbose(false));
    });
  }
  std::string known;
  for (const auto& e : readable_surface_extensions()) known += (known.empty() ? "" : " ") + e;
  throw IoError(kStage, path.string() + ": unknown file extension '" + ext + "' (readable: " + known + ")");
}

}  // namespace

std::vector<std::string> readable_surface_extensions() {
  return {".stl", ".obj", ".ply", ".off", ".vtp", ".vtk"};
}

PolygonSoup read_polygon_soup(const std::filesystem::path& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) throw IoError(kStage, path.string() + ": no such file");
  if (!std::filesystem::is_regular_file(status)) throw IoError(kStage, path.string() + ": not a regular file");
  if (!std::ifstream(path, std::ios::binary).good())
    throw IoError(kStage, path.string() + ": cannot open for reading (permission denied?)");
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error || size == 0) throw IoError(kStage, path.string() + ": file is empty");

  PolygonSoup soup;
  try {
    soup = read_by_extension(path, lower_extension(path), size);
  } catch (const std::bad_alloc&) {
    throw IoError(kStage, path.string() + ": file announces more data than memory can hold (corrupt?)");
  } catch (const IoError&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError(kStage, path.string() + ": " + e.what());
  }
  if (soup.polygons.empty())
    throw IoError(kStage, path.string() + ": no polygons found (" + std::to_string(soup.points.size()) +
                              " points); is the extension '" + lower_extension(path) + "' right?");
  return soup;
}

}  // namespace tubemesh
