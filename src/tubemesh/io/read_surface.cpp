// SPDX-License-Identifier: GPL-3.0-or-later
// Surface readers.  VTK 9.1 reads STL, OBJ, PLY, VTP and legacy VTK (it knows every VTP
// encoding: ASCII, base64, appended raw, zlib); CGAL reads OFF, which VTK lacks.  Before handing
// a file to a reader we check what a reader would trust blindly (sizes, counts), so that a
// truncated or hostile file is refused with a message instead of crashing or allocating wildly.
#include "tubemesh/io/read_surface.h"

#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkSTLReader.h>
#include <vtkXMLPolyDataReader.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OFF.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "tubemesh/core/error.h"
#include "tubemesh/io/vtk_messages.h"
#include "tubemesh/io/vtk_xml_checks.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "read";

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string read_prefix(const std::filesystem::path& path, std::size_t count) {
  std::ifstream in(path, std::ios::binary);
  std::string prefix(count, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(count));
  prefix.resize(static_cast<std::size_t>(in.gcount()));
  return prefix;
}

/// Binary STL is exactly 84 + 50 n bytes; anything else must be ASCII ("solid ... facet").
void check_stl(const std::filesystem::path& path, std::uintmax_t size) {
  const std::string head = read_prefix(path, 84);
  if (head.size() == 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, head.data() + 80, 4);
    if (size == 84 + 50ULL * count) return;
  }
  const std::string text = read_prefix(path, 4096);
  // VTK picks ASCII or binary itself, from the share of non-text bytes in the first 256: a
  // "solid ... facet" file with binary bytes there would be read as binary with an unchecked count.
  const bool text_head =
      std::all_of(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(256, text.size())),
                  [](unsigned char c) { return (c >= 0x20 && c <= 0x7f) || c == '\n' || c == '\r' || c == '\t'; });
  const bool ascii =
      text_head && text.rfind("solid", 0) == 0 && (text.find("facet") != std::string::npos || size < 4096);
  if (ascii) return;
  if (head.size() < 84)
    throw IoError(kStage, path.string() + ": not an STL file: " + std::to_string(size) +
                              " bytes, shorter than a binary STL header (84 bytes) and not ASCII STL");
  std::uint32_t count = 0;
  std::memcpy(&count, head.data() + 80, 4);
  throw IoError(kStage, path.string() + ": truncated or corrupt binary STL: header announces " + std::to_string(count) +
                            " triangles (" + std::to_string(84 + 50ULL * count) + " bytes), file has " +
                            std::to_string(size) + " bytes");
}

/// OFF header counts must be plausible for the file size before CGAL reserves memory for them.
void check_off(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path);
  std::string word;
  in >> word;
  // [ST][C][N][4]OFF, as CGAL reads them; anything else makes CGAL and us disagree on the counts.
  const bool magic = word.size() >= 3 && word.compare(word.size() - 3, 3, "OFF") == 0 &&
                     word.find_first_not_of("STCN4") == word.size() - 3;
  if (!magic)
    throw IoError(kStage, path.string() + ": not an OFF file or an unsupported variant (first word '" +
                              word.substr(0, 20) + "')");
  // CGAL 5.5 indexes past the numbers of a COFF line whose colour is cut short.
  if (word.find('C') != std::string::npos)
    throw IoError(kStage, path.string() + ": coloured OFF ('" + word + "') is not read; save it as plain OFF");
  std::string line;
  std::streampos after_magic = in.tellg();
  std::getline(in, line);
  const bool binary = line.find("BINARY") != std::string::npos;
  if (!binary) in.seekg(after_magic);
  long long vertices = -1;
  long long faces = -1;
  while (std::getline(in, line)) {
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    // Exactly "vertices faces [edges]": CGAL would read what follows as the first face.
    std::istringstream counts(line.substr(0, line.find('#')));
    const bool read = static_cast<bool>(counts >> vertices >> faces);
    std::vector<std::string> extra;
    for (std::string w; counts >> w;) extra.push_back(w);
    const bool edges =
        extra.empty() || (extra.size() == 1 && extra[0].find_first_not_of("0123456789") == std::string::npos);
    if (!read || !edges) vertices = -1;
    break;
  }
  // Every vertex takes at least "0 0 0\n" (6 bytes), every face "3 0 1 2\n" (8 bytes).
  if (vertices < 0 || faces < 0 || 6.0 * vertices + 8.0 * faces > static_cast<double>(size))
    throw IoError(kStage, path.string() + ": malformed OFF header: " + std::to_string(vertices) + " vertices and " +
                              std::to_string(faces) + " faces cannot fit in " + std::to_string(size) + " bytes");
  if (binary) return;
  // CGAL reads a face line as doubles and casts them to std::size_t, which is undefined for a
  // negative or huge value: check them first (one vertex, then one face, per data line).
  long long data_line = 0;
  while (std::getline(in, line) && data_line < vertices + faces) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (data_line++ < vertices) continue;
    std::istringstream numbers(line);
    std::vector<double> entries;
    for (double d = 0; numbers >> d;) entries.push_back(d);
    const double corners = entries.empty() ? -1 : entries[0];
    bool valid = corners >= 0 && corners == std::floor(corners) && corners < static_cast<double>(entries.size());
    for (std::size_t k = 1; valid && k <= static_cast<std::size_t>(corners); ++k)
      valid = entries[k] >= 0 && entries[k] < static_cast<double>(vertices);
    if (!valid)
      throw IoError(kStage, path.string() + ": OFF face " + std::to_string(data_line - vertices - 1) + " ('" +
                                line.substr(0, 40) + "') is not a corner count followed by indices below " +
                                std::to_string(vertices));
  }
}

/// Every index of an OBJ face, line or point element ("v", "v/vt", "v//vn", "v/vt/vn", negative =
/// relative) must name a v / vt / vn defined before it: vtkOBJReader 9.1 does not check the vt
/// and vn indices and corrupts memory on "f 4/4" with no texture coordinates.
void check_obj(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, more;
  long long defined[3] = {0, 0, 0};  // v, vt, vn so far
  static const char* kinds[3] = {"vertex", "texture coordinate", "normal"};
  for (long long number = 1; std::getline(in, line); ++number) {
    while (!line.empty() && (line.back() == '\r' || line.back() == '\\') && std::getline(in, more)) {
      if (line.back() == '\r') line.pop_back();
      if (line.empty() || line.back() != '\\') break;
      line.back() = ' ';
      line += more;
    }
    std::istringstream words(line);
    std::string key, word;
    words >> key;
    if (key == "v")
      ++defined[0];
    else if (key == "vt")
      ++defined[1];
    else if (key == "vn")
      ++defined[2];
    if (key != "f" && key != "l" && key != "p") continue;
    // vtkOBJReader 9.1 takes the form of the first corner for all of them and dereferences
    // missing texture coordinates or normals when a later corner has another form.
    std::string first_form;
    while (words >> word) {
      std::string form;
      for (std::size_t at = 0, end = 0; at <= word.size(); at = end + 1) {
        end = std::min(word.find('/', at), word.size());
        form += end > at ? "n" : "-";
      }
      if (form != "n" && form != "nn" && form != "n-n" && form != "nnn")
        throw IoError(kStage, path.string() + ": line " + std::to_string(number) + ": malformed index '" +
                                  word.substr(0, 20) + "' (v, v/vt, v//vn or v/vt/vn)");
      if (first_form.empty()) first_form = form;
      if (form != first_form)
        throw IoError(kStage, path.string() + ": line " + std::to_string(number) + " mixes index forms ('" +
                                  word.substr(0, 20) + "' after a corner of another form)");
      std::size_t start = 0;
      for (int k = 0; k < 3 && start <= word.size(); ++k) {
        const std::size_t slash = std::min(word.find('/', start), word.size());
        const std::string part = word.substr(start, slash - start);
        start = slash + 1;
        if (part.empty()) continue;
        char* end = nullptr;
        const long long index = std::strtoll(part.c_str(), &end, 10);
        if (end == part.c_str()) continue;  // not a number: VTK reports it
        if (index == 0 || index > defined[k] || index < -defined[k])
          throw IoError(kStage, path.string() + ": line " + std::to_string(number) + " refers to " + kinds[k] + " " +
                                    std::to_string(index) + " but " + std::to_string(defined[k]) +
                                    " are defined before it");
        if (slash == word.size()) break;
      }
    }
  }
}

/// Bytes one PLY value of `type` takes in a binary file (1 for a type we do not know).
std::size_t ply_type_size(const std::string& type) {
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 1;
}

/// PLY element counts must fit in the file before vtkPLY allocates for them (when that fails it
/// also leaks its state).  An ASCII value takes at least 2 bytes ("0 "), a binary one its size.
void check_ply(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool binary = false, format = false;
  long double needed = 0, count = 0, bytes = 0;
  std::uintmax_t header = 0;
  std::string element, have;  // `have`: "x", "y", "z" of vertex and "l" of face seen
  while (std::getline(in, line)) {
    header += line.size() + 1;
    std::istringstream words(line);
    std::string word, type;
    words >> word;
    if (word == "format") {
      words >> type;
      format = true;
      binary = type != "ascii";
    } else if (word == "element") {
      needed += count * std::max<long double>(bytes, 1);
      words >> element >> count;
      if (!words || !(count >= 0))
        throw IoError(kStage, path.string() + ": malformed PLY header line '" + line.substr(0, 60) + "'");
      bytes = 0;
    } else if (word == "property") {
      words >> type;
      const bool list = type == "list";
      std::string item = type;
      if (list) words >> type >> item;  // a list takes at least its length
      words >> word;
      static const std::vector<std::string> known = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                                     "float", "double", "int8",    "uint8",  "int16", "uint16",
                                                     "int32", "uint32", "float32", "float64"};
      // vtkPLY 9.1 reads past its tables on an unknown type or a property line cut short.
      if (!words || std::find(known.begin(), known.end(), type) == known.end() ||
          std::find(known.begin(), known.end(), item) == known.end())
        throw IoError(kStage, path.string() + ": malformed PLY property line '" + line.substr(0, 60) + "'");
      bytes += binary ? static_cast<long double>(ply_type_size(type)) : 2;
      if (element == "vertex" && !list && (word == "x" || word == "y" || word == "z")) have += word;
      if (element == "face" && list) have += "l";
    } else if (word == "end_header") {
      needed += count * std::max<long double>(bytes, 1);
      // vtkPLYReader 9.1 dereferences missing elements and properties instead of reporting them.
      std::sort(have.begin(), have.end());
      have.erase(std::unique(have.begin(), have.end()), have.end());
      if (!format || have != "lxyz")
        throw IoError(kStage, path.string() +
                                  ": PLY header needs a format line, element vertex with properties "
                                  "x y z and element face with a list property");
      if (needed > static_cast<long double>(size - std::min(size, header)))
        throw IoError(kStage, path.string() + ": PLY header announces elements needing at least " +
                                  std::to_string(static_cast<double>(needed)) + " bytes, file has " +
                                  std::to_string(size) + " bytes (truncated or corrupt)");
      return;
    }
  }
  throw IoError(kStage, path.string() + ": PLY header has no end_header");
}

/// How many values a legacy VTK keyword line announces (0 for other lines); `tuples` is the count
/// of the current POINT_DATA / CELL_DATA section.
long double legacy_vtk_values(const std::string& line, long double& tuples) {
  std::istringstream words(line);
  std::string key, word;
  words >> key;
  // vtkDataReader lower-cases a keyword and compares its first letters only ("FIELDxyz" is FIELD).
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::toupper(c); });
  for (const char* known : {"POINT_DATA", "CELL_DATA", "POINTS", "VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS",
                            "SCALARS", "VECTORS", "NORMALS", "TENSORS6", "TENSORS", "TEXTURE_COORDINATES",
                            "COLOR_SCALARS", "GLOBAL_IDS", "PEDIGREE_IDS", "LOOKUP_TABLE", "FIELD", "INFORMATION"})
    if (key.rfind(known, 0) == 0) {
      key = known;
      break;
    }
  std::vector<std::string> rest;
  while (rest.size() < 4 && words >> word) rest.push_back(word);
  auto number = [&](std::size_t i) -> long double {
    if (i >= rest.size()) return 1;
    char* end = nullptr;
    const long double value = std::strtold(rest[i].c_str(), &end);
    return end == rest[i].c_str() ? 0 : std::fabs(value);
  };
  static const std::vector<std::string> types = {
      "bit",          "unsigned_char", "char",          "short",      "unsigned_short", "int",
      "unsigned_int", "long",          "unsigned_long", "float",      "double",         "vtkIdType",
      "vtktypeint64", "vtktypeuint64", "string",        "utf8_string"};
  auto count = [&](std::size_t i) {
    return i < rest.size() && rest[i].find_first_not_of("0123456789") == std::string::npos;
  };
  // vtkPolyDataReader 9.1 goes on reading after a malformed section and dereferences null.
  if ((key == "POINTS" &&
       !(count(0) && rest.size() > 1 && std::find(types.begin(), types.end(), rest[1]) != types.end())) ||
      ((key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS") &&
       !(count(0) && count(1))))
    return -1;
  if (key == "POINTS") return 3 * number(0);
  if (key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS")
    return std::max(number(0), number(1));
  if (key == "POINT_DATA" || key == "CELL_DATA") return tuples = number(0);
  if (key == "SCALARS") return tuples * (rest.size() > 2 ? number(2) : 1);
  if (key == "VECTORS" || key == "NORMALS") return 3 * tuples;
  if (key == "TENSORS" || key == "TENSORS6") return 9 * tuples;
  if (key == "TEXTURE_COORDINATES" || key == "COLOR_SCALARS") return tuples * number(1);
  if (key == "GLOBAL_IDS" || key == "PEDIGREE_IDS") return tuples;
  if (key == "LOOKUP_TABLE") return rest.size() > 1 ? 4 * number(1) : 0;
  if (key == "FIELD") return number(1);
  if (key == "INFORMATION") return number(0);
  // A FIELD array header: "name components tuples type".
  if (rest.size() == 3 && std::find(types.begin(), types.end(), rest[2]) != types.end()) return number(0) * number(1);
  return 0;
}

/// Every count a legacy VTK file announces must fit in the file before vtkPolyDataReader
/// allocates for it (each value takes at least one byte).
void check_legacy_vtk(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  long double tuples = 0;
  bool attributes = false;  // inside POINT_DATA / CELL_DATA
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.size() > 200 || number <= 2) continue;  // data or the title, not a keyword line
    std::string key = line.substr(0, line.find_first_of(" \t\r"));
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
    attributes = attributes || key.rfind("point_data", 0) == 0 || key.rfind("cell_data", 0) == 0;
    // vtkPolyDataReader 9.1 dereferences a null field when a dataset-level FIELD block is malformed.
    if (!attributes && key.rfind("field", 0) == 0)
      throw IoError(kStage, path.string() + ": legacy VTK dataset-level FIELD data (line " + std::to_string(number) +
                                ") is not read; remove it or convert the file to .vtp");
    const long double values = legacy_vtk_values(line, tuples);
    if (values < 0)
      throw IoError(kStage, path.string() + ": malformed legacy VTK line " + std::to_string(number) + " '" +
                                line.substr(0, 60) + "' (expected a count and a type, or two counts)");
    if (values > static_cast<long double>(size))
      throw IoError(kStage, path.string() + ": legacy VTK line '" + line.substr(0, 60) +
                                "' announces more values than a file of " + std::to_string(size) + " bytes holds");
  }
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

PolygonSoup read_off(const std::filesystem::path& path) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  std::ifstream in(path);
  if (!CGAL::IO::read_OFF(in, points, polygons, CGAL::parameters::verbose(false)))
    throw IoError(kStage, path.string() + ": malformed OFF file");
  PolygonSoup soup;
  for (const Point& p : points) soup.points.emplace_back(p.x(), p.y(), p.z());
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
    if (read_prefix(path, 3) != "ply") throw IoError(kStage, path.string() + ": not a PLY file (no 'ply' magic)");
    check_ply(path, size);
    vtkNew<vtkPLYReader> reader;
    return read_with_vtk(path, reader.Get());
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
    return read_off(path);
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
