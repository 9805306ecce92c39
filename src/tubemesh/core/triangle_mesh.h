// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief Indexed triangle surface mesh; attributes are per point and per triangle.
struct TriangleMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
  Attributes attributes;
};

/// \brief Half-edge connectivity over an indexed triangle mesh.
///
/// Half-edge `h = 3 f + k` runs from `triangles[f][k]` to `triangles[f][(k + 1) % 3]`.
/// `opposite[h]` is the half-edge of the neighbouring triangle across the same edge, `kBoundary`
/// on an open edge and `kNonManifold` on an edge shared by more than two triangles.
struct TriangleAdjacency {
  static constexpr int kBoundary = -1;
  static constexpr int kNonManifold = -2;
  std::vector<int> opposite;
  int non_manifold_edge_count = 0;
  int first_non_manifold_halfedge = -1;

  [[nodiscard]] static int face(int h) { return h / 3; }
  [[nodiscard]] static int next(int h) { return h - h % 3 + (h % 3 + 1) % 3; }
  [[nodiscard]] static int prev(int h) { return h - h % 3 + (h % 3 + 2) % 3; }
};

/// \brief Start and end vertex of half-edge `h`.
[[nodiscard]] std::array<int, 2> halfedge_vertices(const TriangleMesh& mesh, int h);

/// \brief The half-edge connectivity of `mesh`; never throws, records non-manifold edges instead.
[[nodiscard]] TriangleAdjacency triangle_adjacency(const TriangleMesh& mesh);

/// \brief Component id per triangle (triangles joined across manifold edges); returns the count.
int triangle_components(const TriangleMesh& mesh, const TriangleAdjacency& adjacency,
                        std::vector<int>& component_of_triangle);

/// \brief The closed loops of boundary half-edges, as vertex loops in half-edge order.
/// \pre every vertex has at most one outgoing boundary half-edge (vertex-manifold mesh)
[[nodiscard]] std::vector<std::vector<int>> boundary_loops(const TriangleMesh& mesh,
                                                           const TriangleAdjacency& adjacency);

/// \brief Per point, its neighbours over the triangles' edges, sorted, each once.
[[nodiscard]] std::vector<std::vector<int>> vertex_neighbours(std::size_t point_count,
                                                              const std::vector<std::array<int, 3>>& triangles);

/// \brief Area-weighted unit normal of triangle `f` scaled by twice its area.
[[nodiscard]] Vec3 triangle_area_normal(const TriangleMesh& mesh, int f);

/// \brief The centroid of the closed vertex loop `loop`, each edge weighted by its length (the
/// loop's first point when its length is 0).
[[nodiscard]] Vec3 loop_centroid(const TriangleMesh& mesh, const std::vector<int>& loop);

/// \brief Total surface area.
[[nodiscard]] double surface_area(const TriangleMesh& mesh);

/// \brief Signed enclosed volume (divergence theorem); open loops are closed by a fan to their
/// centroid, so the figure is meaningful for tubes with open ends too.
[[nodiscard]] double enclosed_volume(const TriangleMesh& mesh);

}  // namespace tubemesh
