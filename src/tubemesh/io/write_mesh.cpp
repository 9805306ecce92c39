// SPDX-License-Identifier: GPL-3.0-or-later
// Writers.  VTK XML is written with raw appended binary data (the fastest form VTK reads); the
// files are checked by reading them back with VTK's own readers in the tests, and the .msh file
// with the gmsh program, so our writers are tested by independent readers.
#include "tubemesh/io/write_mesh.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "tubemesh/core/error.h"
#include "tubemesh/io/file_extension.h"
#include "tubemesh/io/file_writing.h"
#include "tubemesh/io/mesh_sets.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "write";

/// VTK XML file with raw appended arrays: each array is a UInt64 byte count and its bytes.  The
/// arrays are written straight from the vectors given to `add`, which must live until `write`
/// (copying 45 MB of a large hex mesh into one buffer first cost a third of the writing).
class VtkXmlFile {
 public:
  template <typename T>
  void add(std::string& section, const std::string& name, const char* type, int components,
           const std::vector<T>& values) {
    add_bytes(section, name, type, components, reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  void add_fields(std::string& section, const std::vector<Field>& fields) {
    for (const Field& field : fields) {
      if (const auto* ints = std::get_if<std::vector<std::int32_t>>(&field.values))
        add(section, field.name, "Int32", 1, *ints);
      else
        add(section, field.name, "Float64", 1, std::get<std::vector<double>>(field.values));
    }
  }
  /// Eigen's fixed-size vectors are three packed doubles, so the points are written as they lie.
  void add_points(std::string& section, const std::vector<Vec3>& points) {
    static_assert(sizeof(Vec3) == 3 * sizeof(double));
    add_bytes(section, "Points", "Float64", 3, reinterpret_cast<const char*>(points.data()),
              points.size() * sizeof(Vec3));
  }
  void write(const std::filesystem::path& path, const std::string& type, const std::string& piece_attributes,
             const std::string& body) {
    PartFile file(path);
    auto& out = file.stream();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"" << type
        << "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <" << type << ">\n    <Piece "
        << piece_attributes << ">\n"
        << body << "    </Piece>\n  </" << type << ">\n  <AppendedData encoding=\"raw\">\n   _";
    for (const auto& [data, bytes] : arrays_) {
      out.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
      out.write(data, static_cast<std::streamsize>(bytes));
    }
    out << "\n  </AppendedData>\n</VTKFile>\n";
    file.commit();
  }

 private:
  void add_bytes(std::string& section, const std::string& name, const char* type, int components, const char* data,
                 std::uint64_t bytes) {
    section += "        <DataArray type=\"" + std::string(type) + "\"" +
               (name.empty() ? "" : " Name=\"" + name + "\"") + " NumberOfComponents=\"" + std::to_string(components) +
               "\" format=\"appended\" offset=\"" + std::to_string(offset_) + "\"/>\n";
    arrays_.push_back({data, bytes});
    offset_ += sizeof bytes + bytes;
  }

  std::vector<std::pair<const char*, std::uint64_t>> arrays_;
  std::uint64_t offset_ = 0;
};

void check_fields(const Attributes& attributes, std::size_t points, std::size_t cells,
                  const std::filesystem::path& path) {
  for (const Field& f : attributes.point_data)
    ensure(f.size() == points, kStage,
           path.string() + ": point array " + f.name + " has " + std::to_string(f.size()) + " values for " +
               std::to_string(points) + " points");
  for (const Field& f : attributes.cell_data)
    ensure(f.size() == cells, kStage,
           path.string() + ": cell array " + f.name + " has " + std::to_string(f.size()) + " values for " +
               std::to_string(cells) + " cells");
}

template <std::size_t N>
void write_polydata(const std::filesystem::path& path, const std::vector<Vec3>& points,
                    const std::vector<std::array<int, N>>& cells, const Attributes& attributes, bool lines) {
  check_fields(attributes, points.size(), cells.size(), path);
  VtkXmlFile file;
  std::string body = "      <PointData>\n";
  file.add_fields(body, attributes.point_data);
  body += "      </PointData>\n      <CellData>\n";
  file.add_fields(body, attributes.cell_data);
  body += "      </CellData>\n      <Points>\n";
  file.add_points(body, points);
  std::vector<std::int64_t> connectivity;
  std::vector<std::int64_t> offsets;
  connectivity.reserve(N * cells.size());
  offsets.reserve(cells.size());
  for (const auto& cell : cells) {
    connectivity.insert(connectivity.end(), cell.begin(), cell.end());
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
  const std::string kind = lines ? "Lines" : "Polys";
  body += "      </Points>\n      <" + kind + ">\n";
  file.add(body, "connectivity", "Int64", 1, connectivity);
  file.add(body, "offsets", "Int64", 1, offsets);
  body += "      </" + kind + ">\n";
  const std::string n = std::to_string(cells.size());
  file.write(path, "PolyData",
             "NumberOfPoints=\"" + std::to_string(points.size()) + "\" NumberOfVerts=\"0\" NumberOfLines=\"" +
                 (lines ? n : "0") + "\" NumberOfStrips=\"0\" NumberOfPolys=\"" + (lines ? "0" : n) + "\"",
             body);
}

void write_triangle_obj(std::ostream& out, const std::vector<Vec3>& points) {
  out.precision(17);
  out << "# written by tubemesh " << TUBEMESH_VERSION << "\n";
  for (const Vec3& p : points) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
}

}  // namespace

std::vector<int> int_field(const Attributes& attributes, const std::string& name, std::size_t count) {
  for (const Field& f : attributes.cell_data)
    if (f.name == name)
      if (const auto* v = std::get_if<std::vector<std::int32_t>>(&f.values); v && v->size() == count)
        return {v->begin(), v->end()};
  return std::vector<int>(count, 0);
}

void write_vtp(const std::filesystem::path& path, const TriangleMesh& mesh) {
  write_polydata(path, mesh.points, mesh.triangles, mesh.attributes, false);
}

void write_vtp(const std::filesystem::path& path, const QuadMesh& mesh) {
  write_polydata(path, mesh.points, mesh.quads, mesh.attributes, false);
}

void write_vtp(const std::filesystem::path& path, const CenterlineGraph& centerline) {
  std::vector<Vec3> points;
  Attributes attributes;
  std::vector<double> radius;
  std::vector<std::int32_t> type;
  for (const CenterlineNode& node : centerline.nodes) {
    points.push_back(node.position);
    radius.push_back(node.radius);
    type.push_back(static_cast<std::int32_t>(node.type));
  }
  std::vector<std::int32_t> branch(centerline.edge_branch.begin(), centerline.edge_branch.end());
  branch.resize(centerline.edges.size(), -1);
  attributes.point_data = {{"Radius", radius}, {"NodeType", type}};
  attributes.cell_data = {{"BranchId", branch}};
  write_polydata(path, points, centerline.edges, attributes, true);
}

void write_vtp_lines(const std::filesystem::path& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<int, 2>>& segments, const Attributes& attributes) {
  write_polydata(path, points, segments, attributes, true);
}

void write_vtu(const std::filesystem::path& path, const HexMesh& mesh) {
  check_fields(mesh.attributes, mesh.points.size(), mesh.hexes.size(), path);
  VtkXmlFile file;
  std::string body = "      <PointData>\n";
  file.add_fields(body, mesh.attributes.point_data);
  body += "      </PointData>\n      <CellData>\n";
  file.add_fields(body, mesh.attributes.cell_data);
  body += "      </CellData>\n      <Points>\n";
  file.add_points(body, mesh.points);
  std::vector<std::int64_t> connectivity;
  std::vector<std::int64_t> offsets;
  connectivity.reserve(8 * mesh.hexes.size());
  offsets.reserve(mesh.hexes.size());
  for (const auto& hex : mesh.hexes) {
    connectivity.insert(connectivity.end(), hex.begin(), hex.end());
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
  const std::vector<std::uint8_t> types(mesh.hexes.size(), 12);  // VTK_HEXAHEDRON
  body += "      </Points>\n      <Cells>\n";
  file.add(body, "connectivity", "Int64", 1, connectivity);
  file.add(body, "offsets", "Int64", 1, offsets);
  file.add(body, "types", "UInt8", 1, types);
  body += "      </Cells>\n";
  file.write(path, "UnstructuredGrid",
             "NumberOfPoints=\"" + std::to_string(mesh.points.size()) + "\" NumberOfCells=\"" +
                 std::to_string(mesh.hexes.size()) + "\"",
             body);
}

void write_stl(const std::filesystem::path& path, const TriangleMesh& mesh) {
  PartFile file(path);
  auto& out = file.stream();
  char header[80] = {};
  std::snprintf(header, sizeof header, "binary STL written by tubemesh %s", TUBEMESH_VERSION);
  out.write(header, 80);
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) {
    float record[12];
    const Vec3 n = triangle_area_normal(mesh, f).normalized();
    for (int k = 0; k < 3; ++k) record[k] = static_cast<float>(n[k]);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) record[3 + 3 * c + k] = static_cast<float>(mesh.points[mesh.triangles[f][c]][k]);
    out.write(reinterpret_cast<const char*>(record), sizeof record);
    const std::uint16_t attribute = 0;
    out.write(reinterpret_cast<const char*>(&attribute), 2);
  }
  file.commit();
}

void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh) {
  PartFile file(path);
  write_triangle_obj(file.stream(), mesh.points);
  for (const auto& t : mesh.triangles) file.stream() << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  file.commit();
}

void write_obj(const std::filesystem::path& path, const QuadMesh& mesh) {
  PartFile file(path);
  write_triangle_obj(file.stream(), mesh.points);
  for (const auto& q : mesh.quads)
    file.stream() << "f " << q[0] + 1 << ' ' << q[1] + 1 << ' ' << q[2] + 1 << ' ' << q[3] + 1 << '\n';
  file.commit();
}

void write_surface(const std::filesystem::path& path, const TriangleMesh& mesh) {
  const std::string ext = lower_extension(path);
  if (ext == ".stl") return write_stl(path, mesh);
  if (ext == ".obj") return write_obj(path, mesh);
  if (ext == ".vtp") return write_vtp(path, mesh);
  throw IoError(kStage,
                path.string() + ": cannot write surfaces with extension '" + ext + "' (writable: .stl .obj .vtp)");
}

void write_msh(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
               const std::vector<std::string>& patch_names) {
  const std::vector<int> branch = int_field(hexes.attributes, "BranchId", hexes.hexes.size());
  const std::vector<int> patch = int_field(boundary.attributes, "PatchId", boundary.quads.size());
  // One geometric entity (and physical group) per patch and per branch.
  std::map<int, std::vector<std::size_t>> quads_of_patch;
  std::map<int, std::vector<std::size_t>> hexes_of_branch;
  for (std::size_t i = 0; i < patch.size(); ++i) quads_of_patch[patch[i]].push_back(i);
  for (std::size_t i = 0; i < branch.size(); ++i) hexes_of_branch[branch[i]].push_back(i);

  PartFile file(path);
  auto& out = file.stream();
  out.precision(17);
  out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n"
      << quads_of_patch.size() + hexes_of_branch.size() << '\n';
  int tag = 1;
  std::map<int, int> patch_tag;
  std::map<int, int> branch_tag;
  for (const auto& [id, quads] : quads_of_patch) {
    patch_tag[id] = tag;
    if (id < 0 || static_cast<std::size_t>(id) >= patch_names.size() || patch_names[id].empty())
      throw InternalError(kStage, path.string() + ": PatchId " + std::to_string(id) + " has no name");
    out << "2 " << tag++ << " \"" << patch_names[id] << "\"\n";
  }
  for (const auto& [id, cells] : hexes_of_branch) {
    branch_tag[id] = tag;
    out << "3 " << tag++ << " \"branch_" << id << "\"\n";
  }
  out << "$EndPhysicalNames\n$Entities\n0 0 " << quads_of_patch.size() << ' ' << hexes_of_branch.size() << '\n';
  const BoundingBox box = bounding_box(hexes.points);
  const std::string bbox = std::to_string(box.min.x()) + ' ' + std::to_string(box.min.y()) + ' ' +
                           std::to_string(box.min.z()) + ' ' + std::to_string(box.max.x()) + ' ' +
                           std::to_string(box.max.y()) + ' ' + std::to_string(box.max.z());
  for (const auto& [id, quads] : quads_of_patch)
    out << patch_tag[id] << ' ' << bbox << " 1 " << patch_tag[id] << " 0\n";
  for (const auto& [id, cells] : hexes_of_branch)
    out << branch_tag[id] << ' ' << bbox << " 1 " << branch_tag[id] << " 0\n";
  out << "$EndEntities\n";
  // All nodes in the first volume entity: gmsh accepts nodes of any entity for any element.
  const std::size_t n = hexes.points.size();
  const int node_entity = hexes_of_branch.empty() ? 1 : branch_tag.begin()->second;
  out << "$Nodes\n1 " << n << " 1 " << n << "\n3 " << node_entity << " 0 " << n << '\n';
  {
    NumberWriter numbers(out);
    for (std::size_t i = 1; i <= n; ++i) numbers.number(i).text('\n');
    for (const Vec3& p : hexes.points) numbers.number(p.x()).text(' ').number(p.y()).text(' ').number(p.z()).text('\n');
  }
  out << "$EndNodes\n$Elements\n"
      << quads_of_patch.size() + hexes_of_branch.size() << ' ' << boundary.quads.size() + hexes.hexes.size() << " 1 "
      << boundary.quads.size() + hexes.hexes.size() << '\n';
  std::size_t element = 1;
  for (const auto& [id, quads] : quads_of_patch) {
    out << "2 " << patch_tag[id] << " 3 " << quads.size() << '\n';  // 3: 4-node quadrangle
    NumberWriter numbers(out);
    for (std::size_t q : quads) {
      numbers.number(element++);
      for (int v : boundary.quads[q]) numbers.text(' ').number(v + 1);
      numbers.text('\n');
    }
  }
  for (const auto& [id, cells] : hexes_of_branch) {
    out << "3 " << branch_tag[id] << " 5 " << cells.size() << '\n';  // 5: 8-node hexahedron, VTK order
    NumberWriter numbers(out);
    for (std::size_t c : cells) {
      numbers.number(element++);
      for (int v : hexes.hexes[c]) numbers.text(' ').number(v + 1);
      numbers.text('\n');
    }
  }
  out << "$EndElements\n";
  file.commit();
}

std::vector<std::pair<std::size_t, int>> boundary_quad_faces(const std::filesystem::path& path, const HexMesh& hexes,
                                                             const QuadMesh& boundary) {
  // The quads by their sorted corners, then every hex face looked up.
  std::map<std::array<int, 4>, std::size_t> quad_of;
  for (std::size_t q = 0; q < boundary.quads.size(); ++q) {
    std::array<int, 4> key = boundary.quads[q];
    std::sort(key.begin(), key.end());
    quad_of.emplace(key, q);
  }
  std::vector<std::pair<std::size_t, int>> face_of(boundary.quads.size(), {0, -1});
  for (std::size_t h = 0; h < hexes.hexes.size(); ++h)
    for (int f = 0; f < 6; ++f) {
      std::array<int, 4> key{};
      for (int k = 0; k < 4; ++k) key[k] = hexes.hexes[h][kHexFaces[f][k]];
      std::sort(key.begin(), key.end());
      if (const auto found = quad_of.find(key); found != quad_of.end()) face_of[found->second] = {h, f};
    }
  for (std::size_t q = 0; q < boundary.quads.size(); ++q)
    if (face_of[q].second < 0)
      throw InternalError(kStage, path.string() + ": boundary quad " + std::to_string(q) + " is no hex face");
  return face_of;
}

std::map<int, std::vector<std::size_t>> quads_by_patch(const std::filesystem::path& path, const QuadMesh& boundary,
                                                       const std::vector<std::string>& patch_names) {
  const std::vector<int> patch = int_field(boundary.attributes, "PatchId", boundary.quads.size());
  std::map<int, std::vector<std::size_t>> quads_of_patch;
  for (std::size_t q = 0; q < boundary.quads.size(); ++q) {
    if (patch[q] < 0 || static_cast<std::size_t>(patch[q]) >= patch_names.size() || patch_names[patch[q]].empty())
      throw InternalError(kStage, path.string() + ": PatchId " + std::to_string(patch[q]) + " has no name");
    quads_of_patch[patch[q]].push_back(q);
  }
  return quads_of_patch;
}

void write_inp(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
               const std::vector<std::string>& patch_names) {
  const std::vector<int> branch = int_field(hexes.attributes, "BranchId", hexes.hexes.size());
  const std::vector<std::pair<std::size_t, int>> face_of = boundary_quad_faces(path, hexes, boundary);
  const std::map<int, std::vector<std::size_t>> quads_of_patch = quads_by_patch(path, boundary, patch_names);
  std::map<int, std::vector<std::size_t>> hexes_of_branch;
  for (std::size_t h = 0; h < branch.size(); ++h) hexes_of_branch[branch[h]].push_back(h);

  PartFile file(path);
  {
    NumberWriter out(file.stream());
    out.text(std::string("*HEADING\nhex mesh written by tubemesh ") + TUBEMESH_VERSION + "\n*NODE, NSET=NALL\n");
    for (std::size_t v = 0; v < hexes.points.size(); ++v) {
      const Vec3& p = hexes.points[v];
      // 14 digits: -1.2345678901234e-05 is CalculiX's longest field, 20 characters.
      out.number(v + 1).text(", ").number(p.x(), 14).text(", ").number(p.y(), 14).text(", ");
      out.number(p.z(), 14).text('\n');
    }
    for (const auto& [id, members] : hexes_of_branch) {
      out.text("*ELEMENT, TYPE=C3D8, ELSET=branch_" + std::to_string(id) + "\n");
      for (std::size_t h : members) {
        out.number(h + 1);
        for (int v : hexes.hexes[h]) out.text(", ").number(v + 1);
        out.text('\n');
      }
    }
    out.text("*ELSET, ELSET=EALL\n");
    for (const auto& [id, members] : hexes_of_branch) out.text("branch_" + std::to_string(id) + "\n");
    // C3D8's faces S1..S6 are kHexFaces 0..5.
    for (const auto& [id, quads] : quads_of_patch) {
      std::vector<int> nodes;
      for (std::size_t q : quads) nodes.insert(nodes.end(), boundary.quads[q].begin(), boundary.quads[q].end());
      std::sort(nodes.begin(), nodes.end());
      nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
      out.text("*NSET, NSET=" + patch_names[id] + "\n");
      for (std::size_t i = 0; i < nodes.size(); ++i) {  // 8 a line
        if (i % 8 != 0) out.text(", ");
        out.number(nodes[i] + 1);
        if (i % 8 == 7 || i + 1 == nodes.size()) out.text('\n');
      }
      out.text("*SURFACE, NAME=" + patch_names[id] + "_faces, TYPE=ELEMENT\n");
      for (std::size_t q : quads) out.number(face_of[q].first + 1).text(", S").number(face_of[q].second + 1).text('\n');
    }
  }
  file.commit();
}

}  // namespace tubemesh
