// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/types.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace tubemesh {
namespace {

WorkingFrame shown_frame;

}  // namespace

BoundingBox bounding_box(const std::vector<Vec3>& points) {
  BoundingBox box;
  if (points.empty()) return box;
  box.min = box.max = points.front();
  for (const Vec3& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

double number_spacing(double magnitude, int significant_bits) {
  return magnitude > 0.0 ? std::ldexp(1.0, std::ilogb(magnitude) - significant_bits + 1) : 0.0;
}

namespace {

/// The largest coordinate of `box`'s corners.
double largest_coordinate(const BoundingBox& box) {
  return std::max(box.min.cwiseAbs().maxCoeff(), box.max.cwiseAbs().maxCoeff());
}

/// `p` rounded to a multiple of the spacing of the doubles at `largest`.
Vec3 rounded_at(const Vec3& p, double largest) {
  if (!std::isfinite(largest) || largest == 0.0) return Vec3::Zero();
  const double spacing = number_spacing(largest, std::numeric_limits<double>::digits);
  return Vec3(std::round(p.x() / spacing) * spacing, std::round(p.y() / spacing) * spacing,
              std::round(p.z() / spacing) * spacing);
}

}  // namespace

Vec3 centring_origin(const BoundingBox& box) {
  return rounded_at(0.5 * (box.min + box.max), largest_coordinate(box));
}

WorkingFrame working_frame(const std::vector<Vec3>& points, const std::vector<std::vector<int>>& polygons) {
  WorkingFrame frame;
  const BoundingBox input_box = bounding_box(points);
  frame.origin = centring_origin(input_box);
  // The polygons' triangle fans as area-weighted shells, visited once per moment (a copy of the
  // triangles would cost more memory than the input on a fine segmentation).
  const auto for_each_triangle = [&](const auto& visit) {
    for (const auto& polygon : polygons) {
      if (polygon.size() < 3 || std::any_of(polygon.begin(), polygon.end(), [&](int v) {
            return v < 0 || static_cast<std::size_t>(v) >= points.size();
          }))
        continue;
      const Vec3 a = points[polygon[0]] - frame.origin;
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        const Vec3 b = points[polygon[k]] - frame.origin, c = points[polygon[k + 1]] - frame.origin;
        visit(a, b, c, 0.5 * (b - a).cross(c - a).norm());
      }
    }
  };
  double area = 0.0;
  Vec3 centroid = Vec3::Zero();
  for_each_triangle([&](const Vec3& a, const Vec3& b, const Vec3& c, double triangle_area) {
    area += triangle_area;
    centroid += triangle_area * (a + b + c) / 3.0;
  });
  if (!(area > 0.0) || !std::isfinite(area) || !centroid.allFinite()) return frame;
  centroid /= area;
  // Second moments, exact for a triangle of uniform density: A / 12 (s s^T + a a^T + b b^T + c c^T),
  // s = a + b + c, about the centroid.
  Mat3 second = Mat3::Zero();
  for_each_triangle([&](const Vec3& a0, const Vec3& b0, const Vec3& c0, double triangle_area) {
    const Vec3 a = a0 - centroid, b = b0 - centroid, c = c0 - centroid, s = a + b + c;
    second += triangle_area / 12.0 * (s * s.transpose() + a * a.transpose() + b * b.transpose() + c * c.transpose());
  });
  const Eigen::SelfAdjointEigenSolver<Mat3> solver(second);
  if (solver.info() != Eigen::Success) return frame;
  const Vec3 moments = solver.eigenvalues();  // rising
  constexpr double kTie = 1e-9;
  if (!(moments[2] > 0.0) || moments[2] - moments[1] <= kTie * moments[2] ||
      moments[1] - moments[0] <= kTie * moments[2])
    return frame;
  Mat3 axes;
  for (int k = 0; k < 3; ++k) axes.col(k) = solver.eigenvectors().col(2 - k);
  std::array<double, 2> third{0.0, 0.0};  // of the triangles' centroids: enough to tell the sides apart
  for_each_triangle([&](const Vec3& a, const Vec3& b, const Vec3& c, double triangle_area) {
    for (int k = 0; k < 2; ++k) {
      const double x = ((a + b + c) / 3.0 - centroid).dot(axes.col(k));
      third[k] += triangle_area * x * x * x;
    }
  });
  for (int k = 0; k < 2; ++k) {
    const double spread = std::sqrt(moments[2 - k] / area);  // the standard deviation along the axis
    if (!(std::abs(third[k]) > kTie * area * spread * spread * spread)) return frame;
    if (third[k] < 0.0) axes.col(k) = -axes.col(k);
  }
  axes.col(2) = axes.col(0).cross(axes.col(1));
  // Centred on the bounding box in the turned frame, which a turned copy shares.
  BoundingBox box{Vec3::Constant(std::numeric_limits<double>::infinity()),
                  Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec3& p : points) {
    const Vec3 turned = axes.transpose() * (p - frame.origin);
    box.min = box.min.cwiseMin(turned);
    box.max = box.max.cwiseMax(turned);
  }
  frame.origin = rounded_at(frame.origin + axes * (0.5 * (box.min + box.max)), largest_coordinate(input_box));
  frame.axes = axes;
  return frame;
}

ShownFrame::ShownFrame(const WorkingFrame& frame) : previous_(shown_frame) {
  shown_frame = frame;
}

ShownFrame::~ShownFrame() {
  shown_frame = previous_;
}

Vec3 shown_position(const Vec3& p) {
  return shown_frame.to_input(p);
}

Vec3 shown_direction(const Vec3& d) {
  return shown_frame.direction_to_input(d);
}

std::string format_position(const Vec3& p) {
  const Vec3 shown = shown_position(p);
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.6g, %.6g, %.6g)", shown.x(), shown.y(), shown.z());
  return buffer;
}

}  // namespace tubemesh
