// SPDX-License-Identifier: GPL-3.0-or-later
#include <exodusII.h>

#include <algorithm>
#include <array>
#include <map>

#include "tubemesh/core/error.h"
#include "tubemesh/io/mesh_sets.h"
#include "tubemesh/io/write_mesh.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "write";

/// Exodus's HEX8 side of each kHexFaces face: (1 2 6 5), (2 3 7 6), (3 4 8 7), (1 5 8 4),
/// (1 4 3 2), (5 6 7 8) are its sides 1 to 6.
constexpr std::array<int, 6> kExodusSide = {5, 6, 1, 2, 3, 4};

/// An open Exodus file, closed (and removed unless committed) on every way out.
class ExodusFile {
 public:
  explicit ExodusFile(std::filesystem::path path) : path_(std::move(path)), part_(path_.string() + ".part") {
    int cpu_word = sizeof(double), io_word = 8;
    id_ = ex_create(part_.c_str(), EX_CLOBBER, &cpu_word, &io_word);
    if (id_ < 0) throw IoError(kStage, path_.string() + ": cannot create the Exodus file");
  }
  ExodusFile(const ExodusFile&) = delete;
  ExodusFile& operator=(const ExodusFile&) = delete;
  ~ExodusFile() {
    if (id_ >= 0) ex_close(id_);
    if (!committed_) {
      std::error_code ignored;
      std::filesystem::remove(part_, ignored);
    }
  }
  /// Throws when an Exodus call failed.
  void check(int status, const char* what) const {
    if (status < 0) throw IoError(kStage, path_.string() + ": Exodus could not write " + what);
  }
  [[nodiscard]] int id() const { return id_; }
  void commit() {
    check(ex_close(id_), "the file's end");
    id_ = -1;
    std::error_code error;
    std::filesystem::rename(part_, path_, error);
    if (error) throw IoError(kStage, path_.string() + ": cannot rename from .part: " + error.message());
    committed_ = true;
  }

 private:
  std::filesystem::path path_, part_;
  int id_ = -1;
  bool committed_ = false;
};

/// Names for ex_put_names: C strings that live as long as `names`.
std::vector<char*> c_names(std::vector<std::string>& names) {
  std::vector<char*> pointers;
  for (std::string& name : names) pointers.push_back(name.data());
  return pointers;
}

}  // namespace

void write_exodus(const std::filesystem::path& path, const HexMesh& hexes, const QuadMesh& boundary,
                  const std::vector<std::string>& patch_names) {
  const std::vector<int> branch = int_field(hexes.attributes, "BranchId", hexes.hexes.size());
  const std::vector<std::pair<std::size_t, int>> face_of = boundary_quad_faces(path, hexes, boundary);
  const std::map<int, std::vector<std::size_t>> quads_of_patch = quads_by_patch(path, boundary, patch_names);
  std::map<int, std::vector<std::size_t>> hexes_of_branch;
  for (std::size_t h = 0; h < branch.size(); ++h) hexes_of_branch[branch[h]].push_back(h);
  // Exodus numbers the elements block by block.
  std::vector<int> element(hexes.hexes.size());
  int next = 1;
  for (const auto& [id, members] : hexes_of_branch)
    for (std::size_t h : members) element[h] = next++;

  ExodusFile file(path);
  const int exo = file.id();
  const auto count = [](std::size_t n) { return static_cast<int>(n); };
  file.check(ex_put_init(exo, "hex mesh written by tubemesh", 3, count(hexes.points.size()), count(hexes.hexes.size()),
                         count(hexes_of_branch.size()), count(quads_of_patch.size()), count(quads_of_patch.size())),
             "its sizes");
  std::vector<double> x, y, z;
  for (const Vec3& p : hexes.points) {
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
  }
  file.check(ex_put_coord(exo, x.data(), y.data(), z.data()), "the coordinates");
  std::vector<std::string> block_names;
  for (const auto& [id, members] : hexes_of_branch) {
    const int block = id + 1;  // Exodus ids are positive
    file.check(ex_put_elem_block(exo, block, "HEX8", count(members.size()), 8, 0), "an element block");
    std::vector<int> connectivity;
    for (std::size_t h : members)
      for (int v : hexes.hexes[h]) connectivity.push_back(v + 1);
    file.check(ex_put_elem_conn(exo, block, connectivity.data()), "an element block's connectivity");
    block_names.push_back("branch_" + std::to_string(id));
  }
  std::vector<char*> names = c_names(block_names);
  file.check(ex_put_names(exo, EX_ELEM_BLOCK, names.data()), "the element blocks' names");
  std::vector<std::string> set_names;
  for (const auto& [id, quads] : quads_of_patch) {
    const int set = id + 1;
    std::vector<int> elements, sides, nodes;
    for (std::size_t q : quads) {
      elements.push_back(element[face_of[q].first]);
      sides.push_back(kExodusSide[face_of[q].second]);
      for (int v : boundary.quads[q]) nodes.push_back(v + 1);
    }
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    file.check(ex_put_side_set_param(exo, set, count(elements.size()), 0), "a side set");
    file.check(ex_put_side_set(exo, set, elements.data(), sides.data()), "a side set's faces");
    file.check(ex_put_node_set_param(exo, set, count(nodes.size()), 0), "a node set");
    file.check(ex_put_node_set(exo, set, nodes.data()), "a node set's nodes");
    set_names.push_back(patch_names[id]);
  }
  names = c_names(set_names);
  if (!set_names.empty()) {
    file.check(ex_put_names(exo, EX_SIDE_SET, names.data()), "the side sets' names");
    file.check(ex_put_names(exo, EX_NODE_SET, names.data()), "the node sets' names");
  }
  file.commit();
}

}  // namespace tubemesh
