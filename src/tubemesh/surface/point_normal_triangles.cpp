// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/surface/point_normal_triangles.h"

namespace tubemesh {

PointNormalTriangles::PointNormalTriangles(const TriangleMesh& mesh)
    : mesh_(mesh), normal_(mesh.points.size(), Vec3::Zero()) {
  for (const auto& t : mesh.triangles) {
    const Vec3 n = (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]);
    for (int v : t) normal_[static_cast<std::size_t>(v)] += n;  // twice the area times the unit normal
  }
  for (Vec3& n : normal_)
    if (n.norm() > 0.0) n.normalize();
}

Vec3 PointNormalTriangles::curved(const SurfacePoint& flat) const {
  const auto& t = mesh_.triangles[static_cast<std::size_t>(flat.triangle)];
  const Vec3 &p1 = mesh_.points[t[0]], &p2 = mesh_.points[t[1]], &p3 = mesh_.points[t[2]];
  const Vec3 &n1 = normal_[t[0]], &n2 = normal_[t[1]], &n3 = normal_[t[2]];
  // Barycentric coordinates (a, b, c) of the flat point.
  const Vec3 e1 = p2 - p1, e2 = p3 - p1, e = flat.point - p1;
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2), d1 = e.dot(e1), d2 = e.dot(e2);
  const double denominator = d11 * d22 - d12 * d12;
  if (!(denominator > 1e-300)) return flat.point;
  const double b = (d22 * d1 - d12 * d2) / denominator, c = (d11 * d2 - d12 * d1) / denominator, a = 1.0 - b - c;
  // Edge control points: a third of the way along the edge, projected into the corner's tangent plane.
  auto edge = [](const Vec3& from, const Vec3& to, const Vec3& n) {
    return (2.0 * from + to - (to - from).dot(n) * n) / 3.0;
  };
  const Vec3 b210 = edge(p1, p2, n1), b120 = edge(p2, p1, n2), b021 = edge(p2, p3, n2), b012 = edge(p3, p2, n3),
             b102 = edge(p3, p1, n3), b201 = edge(p1, p3, n1);
  const Vec3 mean_edge = (b210 + b120 + b021 + b012 + b102 + b201) / 6.0, centroid = (p1 + p2 + p3) / 3.0;
  const Vec3 b111 = mean_edge + 0.5 * (mean_edge - centroid);
  return a * a * a * p1 + b * b * b * p2 + c * c * c * p3 +
         3.0 * (a * a * b * b210 + a * b * b * b120 + a * a * c * b201 + b * b * c * b021 + a * c * c * b102 +
                b * c * c * b012) +
         6.0 * a * b * c * b111;
}

}  // namespace tubemesh
