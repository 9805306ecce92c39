// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/decomposition/split_triangles.h"

#include <algorithm>
#include <map>

namespace tubemesh {
namespace {

/// Builds the output mesh: points are the input's plus the cut and centre points.
class Splitter {
 public:
  Splitter(const TriangleMesh& mesh, const std::vector<int>& label, const EdgeCrossing& crossing, double snap,
           const std::vector<bool>& keep_apart)
      : mesh_(mesh), label_(label), crossing_(crossing), snap_(snap), keep_apart_(keep_apart) {
    out_.mesh.points = mesh.points;
  }

  LabelledSurface run() {
    for (int f = 0; f < static_cast<int>(mesh_.triangles.size()); ++f) split(f);
    return std::move(out_);
  }

 private:
  /// The point where the boundary crosses edge a-b: a new point, or `a` or `b` when the crossing
  /// is within `snap` of it.  Computed once per edge, from its lower-numbered end.
  int cut(int a, int b) {
    const auto key = std::minmax(a, b);
    const auto found = cuts_.find(key);
    if (found != cuts_.end()) return found->second;
    const double t = std::clamp(crossing_(key.first, key.second), 1e-9, 1.0 - 1e-9);
    auto apart = [&](int v) { return v < static_cast<int>(keep_apart_.size()) && keep_apart_[v]; };
    int point = key.first;
    if (t >= 1.0 - snap_ && !apart(key.second)) {
      point = key.second;
    } else if (t > snap_ || apart(key.first)) {
      const Vec3& p = mesh_.points[key.first];
      const Vec3& q = mesh_.points[key.second];
      out_.mesh.points.push_back(p + t * (q - p));
      point = static_cast<int>(out_.mesh.points.size() - 1);
    }
    cuts_.emplace(key, point);
    return point;
  }

  void emit(int a, int b, int c, int label, int parent) {
    if (a == b || b == c || c == a) return;  // collapsed by a snapped cut
    out_.mesh.triangles.push_back({a, b, c});
    out_.triangle_label.push_back(label);
    out_.parent_triangle.push_back(parent);
  }

  /// Quad a-b-c-d split along its shorter diagonal.
  void emit_quad(int a, int b, int c, int d, int label, int parent) {
    const auto& p = out_.mesh.points;
    if ((p[a] - p[c]).squaredNorm() <= (p[b] - p[d]).squaredNorm()) {
      emit(a, b, c, label, parent);
      emit(a, c, d, label, parent);
    } else {
      emit(a, b, d, label, parent);
      emit(b, c, d, label, parent);
    }
  }

  void split(int f) {
    const auto& v = mesh_.triangles[f];
    const int l0 = label_[v[0]], l1 = label_[v[1]], l2 = label_[v[2]];
    if (l0 == l1 && l1 == l2) {
      emit(v[0], v[1], v[2], l0, f);
      return;
    }
    if (l0 != l1 && l1 != l2 && l0 != l2) {
      // Three regions meet inside: each corner keeps the quad up to the centre of the cuts.
      const int c01 = cut(v[0], v[1]), c12 = cut(v[1], v[2]), c20 = cut(v[2], v[0]);
      const auto& p = out_.mesh.points;
      out_.mesh.points.push_back((p[c01] + p[c12] + p[c20]) / 3.0);
      const int centre = static_cast<int>(out_.mesh.points.size() - 1);
      emit_quad(v[0], c01, centre, c20, l0, f);
      emit_quad(v[1], c12, centre, c01, l1, f);
      emit_quad(v[2], c20, centre, c12, l2, f);
      return;
    }
    // Two labels: the lone corner k keeps a triangle, the other two a quad.
    const int k = l1 == l2 ? 0 : (l0 == l2 ? 1 : 2);
    const int a = v[k], b = v[(k + 1) % 3], c = v[(k + 2) % 3];
    const int ab = cut(a, b), ca = cut(c, a);
    // A cut snapped to the lone corner on one edge only leaves that corner no area: the whole
    // triangle is the others', with a cut point on one of its edges.  Its quad's shorter diagonal
    // could then join that point to the far end of its own edge, a triangle of zero area that the
    // neighbour across the edge makes too, in reverse (a doubled face, seen in the sweep's seed 122).
    if (ab == a && ca != a) {
      emit(a, b, ca, label_[b], f);
      emit(b, c, ca, label_[b], f);
      return;
    }
    if (ca == a && ab != a) {
      emit(ab, b, c, label_[b], f);
      emit(ab, c, a, label_[b], f);
      return;
    }
    emit(a, ab, ca, label_[a], f);
    emit_quad(ab, b, c, ca, label_[b], f);
  }

  const TriangleMesh& mesh_;
  const std::vector<int>& label_;
  const EdgeCrossing& crossing_;
  double snap_;
  const std::vector<bool>& keep_apart_;
  std::map<std::pair<int, int>, int> cuts_;
  LabelledSurface out_;
};

}  // namespace

LabelledSurface split_triangles(const TriangleMesh& mesh, const std::vector<int>& vertex_label,
                                const EdgeCrossing& crossing, double snap, const std::vector<bool>& keep_apart) {
  return Splitter(mesh, vertex_label, crossing, snap, keep_apart).run();
}

std::vector<bool> pinched_vertices(const LabelledSurface& surface) {
  const TriangleAdjacency adjacency = triangle_adjacency(surface.mesh);
  std::map<std::pair<int, int>, int> leaving;  // (vertex, label) -> boundary half-edges leaving it
  for (int h = 0; h < static_cast<int>(adjacency.opposite.size()); ++h) {
    const int f = TriangleAdjacency::face(h);
    const int o = adjacency.opposite[h];
    if (o >= 0 && surface.triangle_label[TriangleAdjacency::face(o)] == surface.triangle_label[f]) continue;
    ++leaving[{halfedge_vertices(surface.mesh, h)[0], surface.triangle_label[f]}];
  }
  std::vector<bool> pinched(surface.mesh.points.size(), false);
  for (const auto& [key, count] : leaving)
    if (count > 1) pinched[key.first] = true;
  return pinched;
}

}  // namespace tubemesh
