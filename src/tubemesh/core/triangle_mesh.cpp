// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/triangle_mesh.h"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

namespace tubemesh {

std::array<int, 2> halfedge_vertices(const TriangleMesh& mesh, int h) {
  const auto& t = mesh.triangles[static_cast<std::size_t>(h / 3)];
  return {t[static_cast<std::size_t>(h % 3)], t[static_cast<std::size_t>((h % 3 + 1) % 3)]};
}

TriangleAdjacency triangle_adjacency(const TriangleMesh& mesh) {
  TriangleAdjacency adjacency;
  const int halfedge_count = static_cast<int>(3 * mesh.triangles.size());
  adjacency.opposite.assign(static_cast<std::size_t>(halfedge_count), TriangleAdjacency::kBoundary);
  // Undirected edge -> first half-edge seen; a third half-edge on one edge marks it non-manifold.
  std::unordered_map<std::uint64_t, int> first_of_edge;
  first_of_edge.reserve(static_cast<std::size_t>(halfedge_count));
  for (int h = 0; h < halfedge_count; ++h) {
    auto [a, b] = halfedge_vertices(mesh, h);
    if (a > b) std::swap(a, b);
    const std::uint64_t key = (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
    auto [it, inserted] = first_of_edge.emplace(key, h);
    if (inserted) continue;
    const int g = it->second;
    auto& og = adjacency.opposite[static_cast<std::size_t>(g)];
    if (og == TriangleAdjacency::kBoundary) {
      og = h;
      adjacency.opposite[static_cast<std::size_t>(h)] = g;
      continue;
    }
    if (og != TriangleAdjacency::kNonManifold) {
      adjacency.opposite[static_cast<std::size_t>(og)] = TriangleAdjacency::kNonManifold;
      og = TriangleAdjacency::kNonManifold;
      ++adjacency.non_manifold_edge_count;
      if (adjacency.first_non_manifold_halfedge < 0) adjacency.first_non_manifold_halfedge = g;
    }
    adjacency.opposite[static_cast<std::size_t>(h)] = TriangleAdjacency::kNonManifold;
  }
  return adjacency;
}

int triangle_components(const TriangleMesh& mesh, const TriangleAdjacency& adjacency,
                        std::vector<int>& component_of_triangle) {
  const int n = static_cast<int>(mesh.triangles.size());
  component_of_triangle.assign(static_cast<std::size_t>(n), -1);
  int count = 0;
  std::vector<int> stack;
  for (int seed = 0; seed < n; ++seed) {
    if (component_of_triangle[static_cast<std::size_t>(seed)] >= 0) continue;
    component_of_triangle[static_cast<std::size_t>(seed)] = count;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int o = adjacency.opposite[static_cast<std::size_t>(3 * f + k)];
        if (o < 0) continue;
        const int g = TriangleAdjacency::face(o);
        if (component_of_triangle[static_cast<std::size_t>(g)] >= 0) continue;
        component_of_triangle[static_cast<std::size_t>(g)] = count;
        stack.push_back(g);
      }
    }
    ++count;
  }
  return count;
}

std::vector<std::vector<int>> boundary_loops(const TriangleMesh& mesh, const TriangleAdjacency& adjacency) {
  // Outgoing boundary half-edge per vertex; follow start -> end until the loop closes.
  std::unordered_map<int, int> outgoing;
  for (std::size_t h = 0; h < adjacency.opposite.size(); ++h) {
    if (adjacency.opposite[h] == TriangleAdjacency::kBoundary)
      outgoing.emplace(halfedge_vertices(mesh, static_cast<int>(h))[0], static_cast<int>(h));
  }
  std::vector<std::vector<int>> loops;
  std::unordered_map<int, bool> used;
  for (const auto& [start, h0] : outgoing) {
    if (used[start]) continue;
    std::vector<int> loop;
    int v = start;
    while (!used[v]) {
      used[v] = true;
      loop.push_back(v);
      const auto it = outgoing.find(v);
      if (it == outgoing.end()) break;
      v = halfedge_vertices(mesh, it->second)[1];
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

Vec3 triangle_area_normal(const TriangleMesh& mesh, int f) {
  const auto& t = mesh.triangles[static_cast<std::size_t>(f)];
  const Vec3& a = mesh.points[static_cast<std::size_t>(t[0])];
  const Vec3& b = mesh.points[static_cast<std::size_t>(t[1])];
  const Vec3& c = mesh.points[static_cast<std::size_t>(t[2])];
  return (b - a).cross(c - a);
}

Vec3 loop_centroid(const TriangleMesh& mesh, const std::vector<int>& loop) {
  Vec3 sum = Vec3::Zero();
  double length = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = mesh.points[loop[i]];
    const Vec3& b = mesh.points[loop[(i + 1) % loop.size()]];
    sum += 0.5 * (b - a).norm() * (a + b);
    length += (b - a).norm();
  }
  return length > 0.0 ? Vec3(sum / length) : mesh.points[loop.front()];
}

double surface_area(const TriangleMesh& mesh) {
  double area = 0.0;
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f) area += 0.5 * triangle_area_normal(mesh, f).norm();
  return area;
}

double enclosed_volume(const TriangleMesh& mesh) {
  auto tet = [](const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)) / 6.0; };
  double volume = 0.0;
  for (const auto& t : mesh.triangles)
    volume += tet(mesh.points[static_cast<std::size_t>(t[0])], mesh.points[static_cast<std::size_t>(t[1])],
                  mesh.points[static_cast<std::size_t>(t[2])]);
  // A boundary loop runs opposite to the orientation of the fan that would close it.
  for (const auto& loop : boundary_loops(mesh, triangle_adjacency(mesh))) {
    Vec3 centre = Vec3::Zero();
    for (int v : loop) centre += mesh.points[static_cast<std::size_t>(v)];
    centre /= static_cast<double>(loop.size());
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Vec3& a = mesh.points[static_cast<std::size_t>(loop[i])];
      const Vec3& b = mesh.points[static_cast<std::size_t>(loop[(i + 1) % loop.size()])];
      volume += tet(b, a, centre);
    }
  }
  return volume;
}

std::vector<std::vector<int>> vertex_neighbours(std::size_t point_count,
                                                const std::vector<std::array<int, 3>>& triangles) {
  std::vector<std::vector<int>> neighbours(point_count);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) {
      neighbours[t[k]].push_back(t[(k + 1) % 3]);
      neighbours[t[(k + 1) % 3]].push_back(t[k]);
    }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return neighbours;
}

}  // namespace tubemesh
