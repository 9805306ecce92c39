// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/solid_subdivision.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <string>
#include <utility>

#include "tubemesh/core/error.h"

namespace tubemesh {

namespace {

constexpr const char* kStage = "hex";

using FaceKey = std::array<int, 4>;

std::uint64_t edge_key(int a, int b) {
  const auto [low, high] = std::minmax(a, b);
  return (static_cast<std::uint64_t>(low) << 32) | static_cast<std::uint32_t>(high);
}

/// The faces and edges of a complex, each once, and which cells use which.
struct Topology {
  std::vector<int> occurrence_start;  ///< per face of a cell: where its loop starts in data (its size)
  std::vector<int> face_of_occurrence;
  std::vector<int> face_occurrence;  ///< per face, the first occurrence
  std::vector<int> face_uses;
  std::vector<std::uint64_t> edges;  ///< sorted (low << 32 | high)

  [[nodiscard]] std::array<int, 2> edge_ends(int e) const {
    return {static_cast<int>(edges[e] >> 32), static_cast<int>(edges[e] & 0xffffffffu)};
  }

  [[nodiscard]] int edge_id(int a, int b) const {
    const auto at = std::lower_bound(edges.begin(), edges.end(), edge_key(a, b));
    return static_cast<int>(at - edges.begin());
  }
};

Topology topology_of(const CellComplex& cells) {
  Topology topology;
  for (int c = 0; c < cells.cell_count(); ++c)
    for (int at = cells.offsets[c]; at < cells.offsets[c + 1]; at += cells.data[at] + 1)
      topology.occurrence_start.push_back(at);
  const std::size_t occurrences = topology.occurrence_start.size();
  std::vector<std::pair<FaceKey, int>> keys(occurrences);
  std::size_t edge_count = 0;
  for (std::size_t o = 0; o < occurrences; ++o) {
    const int at = topology.occurrence_start[o], k = cells.data[at];
    if (k < 3 || k > 4) throw InternalError(kStage, "a cell has a face with " + std::to_string(k) + " corners");
    FaceKey key{INT_MAX, INT_MAX, INT_MAX, INT_MAX};
    std::copy(cells.data.begin() + at + 1, cells.data.begin() + at + 1 + k, key.begin());
    std::sort(key.begin(), key.end());
    keys[o] = {key, static_cast<int>(o)};
    edge_count += k;
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  topology.face_of_occurrence.resize(occurrences);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i == 0 || keys[i].first != keys[i - 1].first) {
      topology.face_occurrence.push_back(keys[i].second);
      topology.face_uses.push_back(0);
    }
    const int face = static_cast<int>(topology.face_uses.size()) - 1;
    if (++topology.face_uses[face] > 2)
      throw InternalError(kStage,
                          "a face is shared by more than two cells (corner " + std::to_string(keys[i].first[0]) + ")");
    topology.face_of_occurrence[keys[i].second] = face;
  }
  topology.edges.reserve(edge_count);
  for (int at : topology.occurrence_start) {
    const int k = cells.data[at];
    for (int i = 0; i < k; ++i)
      topology.edges.push_back(edge_key(cells.data[at + 1 + i], cells.data[at + 1 + (i + 1) % k]));
  }
  tbb::parallel_sort(topology.edges.begin(), topology.edges.end());
  topology.edges.erase(std::unique(topology.edges.begin(), topology.edges.end()), topology.edges.end());
  return topology;
}

/// A face of one cell as seen from a corner: the corners before and after it in the loop.
struct FaceAtCorner {
  int face = -1;
  int previous = -1;
  int next = -1;
};

/// The hexes of cell c, one per corner, in VTK order.
void split_cell(const CellComplex& cells, const Topology& topology, int c, int first_occurrence, int cell_point,
                int edge_base, int face_base, std::vector<std::array<int, 8>>& hexes) {
  struct Face {
    int id, at, k;
  };
  std::array<Face, 8> faces{};
  int face_count = 0;
  std::array<int, 12> corners{};
  int corner_count = 0;
  for (int at = cells.offsets[c], o = first_occurrence; at < cells.offsets[c + 1]; at += cells.data[at] + 1, ++o) {
    if (face_count == 8) throw InternalError(kStage, "cell " + std::to_string(c) + " has more than 8 faces");
    faces[face_count++] = {topology.face_of_occurrence[o], at, cells.data[at]};
    for (int i = 0; i < cells.data[at]; ++i) {
      const int v = cells.data[at + 1 + i];
      if (std::find(corners.begin(), corners.begin() + corner_count, v) == corners.begin() + corner_count) {
        if (corner_count == 12) throw InternalError(kStage, "cell " + std::to_string(c) + " has more than 12 corners");
        corners[corner_count++] = v;
      }
    }
  }
  for (int n = 0; n < corner_count; ++n) {
    const int v = corners[n];
    std::array<FaceAtCorner, 3> around{};
    int count = 0;
    for (int f = 0; f < face_count; ++f) {
      const int* loop = &cells.data[faces[f].at + 1];
      const int k = faces[f].k;
      for (int i = 0; i < k; ++i)
        if (loop[i] == v) {
          if (count == 3)
            throw InternalError(kStage, "corner " + std::to_string(v) + " of cell " + std::to_string(c) +
                                            " has more than 3 faces: the cell is no prism, tetrahedron or hex");
          around[count++] = {faces[f].id, loop[(i + k - 1) % k], loop[(i + 1) % k]};
        }
    }
    if (count != 3)
      throw InternalError(kStage, "corner " + std::to_string(v) + " of cell " + std::to_string(c) + " has " +
                                      std::to_string(count) + " faces, not 3");
    const FaceAtCorner& first = around[0];
    // The faces around v, seen from outside, run first -> (the one holding v-previous) -> ...
    const FaceAtCorner& with_previous = around[1].next == first.previous ? around[1] : around[2];
    const FaceAtCorner& with_next = around[1].previous == first.next ? around[1] : around[2];
    if (with_previous.next != first.previous || with_next.previous != first.next ||
        with_previous.previous != with_next.next)
      throw InternalError(kStage, "the faces of cell " + std::to_string(c) + " around corner " + std::to_string(v) +
                                      " are not consistently oriented");
    const int third = with_previous.previous;
    hexes.push_back({v, edge_base + topology.edge_id(v, first.previous), face_base + first.face,
                     edge_base + topology.edge_id(v, first.next), edge_base + topology.edge_id(v, third),
                     face_base + with_previous.face, cell_point, face_base + with_next.face});
  }
}

Vec3 loop_centroid(const CellComplex& cells, int at) {
  Vec3 sum = Vec3::Zero();
  const int k = cells.data[at];
  for (int i = 0; i < k; ++i) sum += cells.points[cells.data[at + 1 + i]];
  return sum / k;
}

/// Per boundary point, what the Catmull-Clark vertex rule needs.
struct VertexRing {
  Vec3 neighbours = Vec3::Zero();
  Vec3 face_points = Vec3::Zero();
  int valence = 0;
  int creases = 0;
  std::array<int, 2> crease_neighbours{-1, -1};
};

}  // namespace

void CellComplex::add_cell(const std::vector<std::vector<int>>& faces, int branch) {
  for (const auto& face : faces) {
    data.push_back(static_cast<int>(face.size()));
    data.insert(data.end(), face.begin(), face.end());
  }
  offsets.push_back(static_cast<int>(data.size()));
  cell_branch.push_back(branch);
}

std::vector<std::vector<int>> hex_faces(const std::array<int, 8>& h) {
  return {{h[0], h[3], h[2], h[1]}, {h[4], h[5], h[6], h[7]}, {h[0], h[1], h[5], h[4]},
          {h[1], h[2], h[6], h[5]}, {h[2], h[3], h[7], h[6]}, {h[3], h[0], h[4], h[7]}};
}

SubdividedMesh subdivide(const CellComplex& cells) {
  const Topology topology = topology_of(cells);
  const int points = static_cast<int>(cells.points.size());
  const int edges = static_cast<int>(topology.edges.size());
  const int faces = static_cast<int>(topology.face_uses.size());
  const int cell_count = cells.cell_count();
  const int edge_base = points, face_base = points + edges, cell_base = points + edges + faces;

  SubdividedMesh fine;
  fine.hexes.reserve(static_cast<std::size_t>(cell_count) * 8);
  for (int c = 0, o = 0; c < cell_count; ++c) {
    const std::size_t before = fine.hexes.size();
    split_cell(cells, topology, c, o, cell_base + c, edge_base, face_base, fine.hexes);
    fine.hex_branch.insert(fine.hex_branch.end(), fine.hexes.size() - before, cells.cell_branch[c]);
    fine.hex_parent.insert(fine.hex_parent.end(), fine.hexes.size() - before, c);
    for (int at = cells.offsets[c]; at < cells.offsets[c + 1]; at += cells.data[at] + 1) ++o;
  }

  // Linear subdivision: midpoints and centroids.
  std::vector<Vec3> linear(static_cast<std::size_t>(cell_base + cell_count));
  std::copy(cells.points.begin(), cells.points.end(), linear.begin());
  tbb::parallel_for(0, edges, [&](int e) {
    const auto [a, b] = topology.edge_ends(e);
    linear[edge_base + e] = 0.5 * (cells.points[a] + cells.points[b]);
  });
  tbb::parallel_for(0, faces, [&](int f) {
    linear[face_base + f] = loop_centroid(cells, topology.occurrence_start[topology.face_occurrence[f]]);
  });
  tbb::parallel_for(0, cell_count, [&](int c) {
    Vec3 sum = Vec3::Zero();
    int n = 0;
    for (int at = cells.offsets[c]; at < cells.offsets[c + 1]; at += cells.data[at] + 1) {
      sum += loop_centroid(cells, at) * cells.data[at];
      n += cells.data[at];
    }
    linear[cell_base + c] = sum / n;  // every corner counted once per face around it, 3 times in all
  });

  // Averaging: every point inside moves to the mean of the centroids of its hexes.
  std::vector<Vec3> averaged(linear.size(), Vec3::Zero());
  std::vector<int> around(linear.size(), 0);
  for (const auto& hex : fine.hexes) {
    Vec3 centroid = Vec3::Zero();
    for (int v : hex) centroid += linear[v];
    centroid /= 8.0;
    for (int v : hex) {
      averaged[v] += centroid;
      ++around[v];
    }
  }
  fine.points.resize(linear.size());
  tbb::parallel_for(std::size_t{0}, linear.size(), [&](std::size_t v) { fine.points[v] = averaged[v] / around[v]; });

  // The boundary: faces of one cell, with the patch of a point inside it.
  std::vector<int> boundary_faces, boundary_patch;
  for (int f = 0; f < faces; ++f) {
    if (topology.face_uses[f] != 1) continue;
    const int at = topology.occurrence_start[topology.face_occurrence[f]];
    int patch = 0;
    Vec3 centre = Vec3::Zero();
    bool inside = false;  // a point inside the volume: the face is a crack between cells, not wall
    for (int i = 0; i < cells.data[at]; ++i) {
      const int v = cells.data[at + 1 + i];
      patch = std::max(patch, cells.point_label[v]);
      inside = inside || cells.point_label[v] == kInteriorPoint;
      centre += cells.points[v] / cells.data[at];
    }
    if (inside)
      throw InternalError(kStage, "the volume is cracked: a face at " + format_position(centre) +
                                      " bounds one cell but has a point inside the volume");
    boundary_faces.push_back(f);
    boundary_patch.push_back(patch);
  }
  std::vector<std::array<int, 2>> edge_faces(edges, {-1, -1});
  for (std::size_t b = 0; b < boundary_faces.size(); ++b) {
    const int at = topology.occurrence_start[topology.face_occurrence[boundary_faces[b]]], k = cells.data[at];
    for (int i = 0; i < k; ++i) {
      const int e = topology.edge_id(cells.data[at + 1 + i], cells.data[at + 1 + (i + 1) % k]);
      auto& pair = edge_faces[e];
      if (pair[1] >= 0)
        throw InternalError(kStage, "the boundary is not a 2-manifold: edge (" +
                                        std::to_string(cells.data[at + 1 + i]) + ", " +
                                        std::to_string(cells.data[at + 1 + (i + 1) % k]) + ") at " +
                                        format_position(cells.points[cells.data[at + 1 + i]]) +
                                        " lies in more than two boundary faces");
      pair[pair[0] < 0 ? 0 : 1] = static_cast<int>(b);
    }
  }
  std::vector<VertexRing> ring(points);
  std::vector<bool> on_boundary(points, false);  // old points on the boundary
  for (int e = 0; e < edges; ++e) {
    const auto [f0, f1] = edge_faces[e];
    if (f0 < 0) continue;
    const auto [a, b] = topology.edge_ends(e);
    if (f1 < 0)
      throw InternalError(kStage,
                          "the boundary is open at edge (" + std::to_string(a) + ", " + std::to_string(b) + ")");
    const bool crease = boundary_patch[f0] != boundary_patch[f1];
    const Vec3 f0_point = linear[face_base + boundary_faces[f0]], f1_point = linear[face_base + boundary_faces[f1]];
    fine.points[edge_base + e] =
        crease ? linear[edge_base + e] : 0.25 * (cells.points[a] + cells.points[b] + f0_point + f1_point);
    for (const auto& [v, w] : {std::pair{a, b}, std::pair{b, a}}) {
      VertexRing& r = ring[v];
      r.neighbours += cells.points[w];
      ++r.valence;
      if (crease && r.creases++ < 2) r.crease_neighbours[r.creases - 1] = w;
    }
  }
  for (std::size_t b = 0; b < boundary_faces.size(); ++b) {
    const int f = boundary_faces[b];
    const int at = topology.occurrence_start[topology.face_occurrence[f]], k = cells.data[at];
    fine.points[face_base + f] = linear[face_base + f];
    for (int i = 0; i < k; ++i) {
      const int v = cells.data[at + 1 + i];
      ring[v].face_points += linear[face_base + f];
      on_boundary[v] = true;
      // The new boundary quad at corner v, outward like its face.
      fine.boundary.quads.push_back({v, edge_base + topology.edge_id(v, cells.data[at + 1 + (i + 1) % k]),
                                     face_base + f,
                                     edge_base + topology.edge_id(cells.data[at + 1 + (i + k - 1) % k], v)});
      fine.boundary_patch.push_back(boundary_patch[b]);
    }
  }
  for (int v = 0; v < points; ++v) {
    if (!on_boundary[v]) continue;
    const VertexRing& r = ring[v];
    const Vec3& p = cells.points[v];
    if (r.creases == 2)
      fine.points[v] = (cells.points[r.crease_neighbours[0]] + 6.0 * p + cells.points[r.crease_neighbours[1]]) / 8.0;
    else if (r.creases > 2)
      fine.points[v] = p;
    else {
      const double n = r.valence;
      fine.points[v] = ((n - 2.0) * p + r.neighbours / n + r.face_points / n) / n;
    }
  }

  fine.point_label.assign(linear.size(), kInteriorPoint);
  std::copy(cells.point_label.begin(), cells.point_label.end(), fine.point_label.begin());
  for (int e = 0; e < edges; ++e) {
    const auto [f0, f1] = edge_faces[e];
    if (f0 >= 0)
      fine.point_label[edge_base + e] = boundary_patch[f0] != boundary_patch[f1] ? kRimPoint : boundary_patch[f0];
  }
  for (std::size_t b = 0; b < boundary_faces.size(); ++b)
    fine.point_label[face_base + boundary_faces[b]] = boundary_patch[b];
  return fine;
}

CellComplex as_complex(SubdividedMesh mesh) {
  CellComplex cells;
  cells.points = std::move(mesh.points);
  cells.point_label = std::move(mesh.point_label);
  cells.offsets.reserve(mesh.hexes.size() + 1);
  cells.data.reserve(mesh.hexes.size() * 30);
  cells.cell_branch = std::move(mesh.hex_branch);
  for (const auto& h : mesh.hexes) {
    for (const auto& face : hex_faces(h)) {
      cells.data.push_back(4);
      cells.data.insert(cells.data.end(), face.begin(), face.end());
    }
    cells.offsets.push_back(static_cast<int>(cells.data.size()));
  }
  return cells;
}

std::vector<Vec3> limit_positions(const SubdividedMesh& mesh) {
  const auto& quads = mesh.boundary.quads;
  const std::size_t n_points = mesh.points.size();
  std::vector<Vec3> edge_sum(n_points, Vec3::Zero()), diagonal_sum(n_points, Vec3::Zero());
  std::vector<int> valence(n_points, 0);
  std::vector<std::array<int, 2>> rim_neighbours(n_points, {-1, -1});
  std::vector<int> rim_count(n_points, 0);
  for (const auto& q : quads)
    for (int i = 0; i < 4; ++i) {
      const int v = q[i], next = q[(i + 1) % 4];
      edge_sum[v] += mesh.points[next];
      diagonal_sum[v] += mesh.points[q[(i + 2) % 4]];
      ++valence[v];
      // Each edge runs v -> next in one of its quads and back in the other: counted once.
      if (v < next && mesh.point_label[v] == kRimPoint && mesh.point_label[next] == kRimPoint) {
        for (const auto& [a, b] : {std::pair{v, next}, std::pair{next, v}})
          if (rim_count[a]++ < 2) rim_neighbours[a][rim_count[a] - 1] = b;
      }
    }
  std::vector<Vec3> limit = mesh.points;
  for (std::size_t v = 0; v < n_points; ++v) {
    if (valence[v] == 0) continue;
    if (mesh.point_label[v] == kRimPoint) {
      if (rim_count[v] != 2) continue;
      limit[v] = (mesh.points[rim_neighbours[v][0]] + 4.0 * mesh.points[v] + mesh.points[rim_neighbours[v][1]]) / 6.0;
    } else {
      const double n = valence[v];
      limit[v] = (n * n * mesh.points[v] + 4.0 * edge_sum[v] + diagonal_sum[v]) / (n * (n + 5.0));
    }
  }
  return limit;
}

std::vector<Vec3> wall_normals(const SubdividedMesh& mesh) {
  const std::vector<Vec3>& points = mesh.points;
  std::vector<Vec3> normal(points.size(), Vec3::Zero());
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q) {
    if (mesh.boundary_patch[q] != 0) continue;
    const auto& c = mesh.boundary.quads[q];
    const Vec3 n = 0.5 * (points[c[2]] - points[c[0]]).cross(points[c[3]] - points[c[1]]);
    for (int v : c) normal[v] += n;
  }
  for (Vec3& n : normal)
    if (n.squaredNorm() > 0.0) n.normalize();
  return normal;
}

double max_limit_deviation(const SubdividedMesh& mesh) {
  const std::vector<Vec3> limit = limit_positions(mesh);
  double deviation = 0.0;
  for (std::size_t v = 0; v < limit.size(); ++v) deviation = std::max(deviation, (limit[v] - mesh.points[v]).norm());
  return deviation;
}

}  // namespace tubemesh
