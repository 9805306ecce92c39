// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quality/scaled_jacobian.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

// Verdict's VERDICT_DBL_MIN: squared lengths / lengths at or below it count as zero.
constexpr double kVerdictTiny = 1.0e-30;

// Arithmetic spelled out in Verdict's (VerdictVector's) operation order, so that our results
// agree with vtkMeshQuality to the last bit and the thresholds flip on the same inputs.
struct V3 {
  double x, y, z;
};

V3 v3(const Vec3& p) {
  return {p.x(), p.y(), p.z()};
}
V3 operator-(const V3& a, const V3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
double dot(const V3& a, const V3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
double length_squared(const V3& a) {
  return a.x * a.x + a.y * a.y + a.z * a.z;
}
V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// Like VerdictVector::normalize(): a zero vector stays zero.
V3 normalized(const V3& a) {
  const double mag = std::sqrt(length_squared(a));
  if (mag == 0.0) return a;
  return {a.x / mag, a.y / mag, a.z / mag};
}

// Verdict's final `min(v, DBL_MAX)` / `max(v, -DBL_MAX)`; a NaN comes out as -1e30 as there.
double clamp_like_verdict(double v) {
  if (v > 0) return v < kVerdictDegenerate ? v : kVerdictDegenerate;
  return v > -kVerdictDegenerate ? v : -kVerdictDegenerate;
}

// (p[first] + ... ) - (p[second] + ...), accumulated left to right like v_calc_hex_efg.
V3 axis_sum(const std::array<Vec3, 8>& p, const std::array<int, 4>& plus, const std::array<int, 4>& minus) {
  V3 s = v3(p[static_cast<std::size_t>(plus[0])]);
  for (int k = 1; k < 4; ++k) {
    const V3 q = v3(p[static_cast<std::size_t>(plus[static_cast<std::size_t>(k)])]);
    s = {s.x + q.x, s.y + q.y, s.z + q.z};
  }
  for (int k : minus) s = s - v3(p[static_cast<std::size_t>(k)]);
  return s;
}

// The three edges leaving each corner, in VTK order (a, b, c with det[a, b, c] > 0 for a cube).
constexpr std::array<std::array<int, 4>, 8> kHexCornerFrames = {
    {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7}, {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}}};

// Triangle 0-1-2 branch of v_quad_scaled_jacobian (v_tri_scaled_jacobian without normals).
double collapsed_quad_scaled_jacobian(const std::array<Vec3, 4>& corners) {
  const V3 p0 = v3(corners[0]), p1 = v3(corners[1]), p2 = v3(corners[2]);
  const V3 e0 = p1 - p0, e1 = p2 - p0, e2 = p2 - p1;
  double jacobian = std::sqrt(length_squared(cross(e1 - e0, e2 - e0)));
  const double l0 = std::sqrt(length_squared(e0));
  const double l1 = std::sqrt(length_squared(e1));
  const double l2 = std::sqrt(length_squared(e2));
  const double p12 = l1 * l2, p02 = l0 * l2, p01 = l0 * l1;
  const double inner = p12 > p02 ? p12 : p02;
  const double max_product = p01 > inner ? p01 : inner;
  if (max_product < kVerdictTiny) return 0.0;
  static const double two_over_root3 = 2.0 / std::sqrt(3.0);
  jacobian *= two_over_root3;
  jacobian /= max_product;
  return clamp_like_verdict(jacobian);
}

void check_indices(std::size_t cell, const int* ids, int count, std::size_t point_count, const char* kind) {
  for (int k = 0; k < count; ++k) {
    if (ids[k] < 0 || static_cast<std::size_t>(ids[k]) >= point_count) {
      throw InvalidInputError("quality", std::string(kind) + " " + std::to_string(cell) + " refers to point " +
                                             std::to_string(ids[k]) + ", but the mesh has " +
                                             std::to_string(point_count) + " points");
    }
  }
}

template <std::size_t N, typename Measure>
std::vector<double> measure_all(const std::vector<Vec3>& points, const std::vector<std::array<int, N>>& cells,
                                const char* kind, Measure measure) {
  for (std::size_t c = 0; c < cells.size(); ++c)
    check_indices(c, cells[c].data(), static_cast<int>(N), points.size(), kind);
  std::vector<double> values(cells.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::array<Vec3, N> corners;
                      for (std::size_t c = range.begin(); c != range.end(); ++c) {
                        for (std::size_t k = 0; k < N; ++k) corners[k] = points[static_cast<std::size_t>(cells[c][k])];
                        values[c] = measure(corners);
                      }
                    });
  return values;
}

}  // namespace

double hex_scaled_jacobian(const std::array<Vec3, 8>& corners) {
  // Centre first, then corners 0..7, as Verdict does; a zero-length vector anywhere ends it.
  std::array<std::array<V3, 3>, 9> frames;
  frames[0] = {axis_sum(corners, {1, 2, 5, 6}, {0, 3, 4, 7}), axis_sum(corners, {2, 3, 6, 7}, {0, 1, 4, 5}),
               axis_sum(corners, {4, 5, 6, 7}, {0, 1, 2, 3})};
  for (std::size_t k = 0; k < 8; ++k) {
    const auto& f = kHexCornerFrames[k];
    const V3 origin = v3(corners[static_cast<std::size_t>(f[0])]);
    for (std::size_t j = 0; j < 3; ++j) frames[k + 1][j] = v3(corners[static_cast<std::size_t>(f[j + 1])]) - origin;
  }
  double min_scaled = kVerdictDegenerate;
  for (const auto& [a, b, c] : frames) {
    const double det = dot(a, cross(b, c));
    const double la = length_squared(a), lb = length_squared(b), lc = length_squared(c);
    if (la <= kVerdictTiny || lb <= kVerdictTiny || lc <= kVerdictTiny) return kVerdictDegenerate;
    const double scaled = det / std::sqrt(la * lb * lc);
    if (scaled < min_scaled) min_scaled = scaled;
  }
  return clamp_like_verdict(min_scaled);
}

double quad_scaled_jacobian(const std::array<Vec3, 4>& corners) {
  // Verdict treats a quad whose last two corners coincide exactly as the triangle 0-1-2.
  if (corners[3].x() == corners[2].x() && corners[3].y() == corners[2].y() && corners[3].z() == corners[2].z())
    return collapsed_quad_scaled_jacobian(corners);

  const V3 p0 = v3(corners[0]), p1 = v3(corners[1]), p2 = v3(corners[2]), p3 = v3(corners[3]);
  const std::array<V3, 4> e = {p1 - p0, p2 - p1, p3 - p2, p0 - p3};
  const V3 normal = normalized(cross(e[0] - e[2], e[1] - e[3]));
  std::array<double, 4> length{};
  for (std::size_t i = 0; i < 4; ++i) length[i] = std::sqrt(length_squared(e[i]));
  for (double l : length)
    if (l < kVerdictTiny) return 0.0;

  double min_scaled = kVerdictDegenerate;
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t prev = (i + 3) % 4;
    const double area = dot(normal, cross(e[prev], e[i]));
    const double scaled = area / (length[i] * length[prev]);
    if (scaled < min_scaled) min_scaled = scaled;
  }
  return clamp_like_verdict(min_scaled);
}

std::vector<double> scaled_jacobians(const HexMesh& mesh) {
  return measure_all(mesh.points, mesh.hexes, "hex",
                     [](const std::array<Vec3, 8>& c) { return hex_scaled_jacobian(c); });
}

std::vector<double> scaled_jacobians(const QuadMesh& mesh) {
  return measure_all(mesh.points, mesh.quads, "quad",
                     [](const std::array<Vec3, 4>& c) { return quad_scaled_jacobian(c); });
}

QualitySummary summarize(std::vector<double> values) {
  QualitySummary summary;
  if (values.empty()) return summary;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) throw InvalidInputError("quality", "summarize: value " + std::to_string(i) + " is NaN");
  }
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  summary.count = n;
  summary.min = values.front();
  summary.max = values.back();
  summary.median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  const auto above = std::count_if(values.begin(), values.end(), [](double v) { return v > 0.5; });
  summary.fraction_above_half = static_cast<double>(above) / static_cast<double>(n);
  summary.inverted =
      static_cast<std::size_t>(std::count_if(values.begin(), values.end(), [](double v) { return v <= 0.0; }));
  return summary;
}

}  // namespace tubemesh
