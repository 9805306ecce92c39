// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/types.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace tubemesh {
namespace {

Vec3 shown_origin = Vec3::Zero();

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

Vec3 centring_origin(const std::vector<Vec3>& points) {
  const BoundingBox box = bounding_box(points);
  const double largest = std::max(box.min.cwiseAbs().maxCoeff(), box.max.cwiseAbs().maxCoeff());
  if (!std::isfinite(largest) || largest == 0.0) return Vec3::Zero();
  const double spacing = number_spacing(largest, std::numeric_limits<double>::digits);
  const Vec3 centre = 0.5 * (box.min + box.max);
  return Vec3(std::round(centre.x() / spacing) * spacing, std::round(centre.y() / spacing) * spacing,
              std::round(centre.z() / spacing) * spacing);
}

ShownFrame::ShownFrame(const Vec3& origin) : previous_(shown_origin) {
  shown_origin = origin;
}

ShownFrame::~ShownFrame() {
  shown_origin = previous_;
}

Vec3 shown_position(const Vec3& p) {
  return p + shown_origin;
}

std::string format_position(const Vec3& p) {
  const Vec3 shown = shown_position(p);
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.6g, %.6g, %.6g)", shown.x(), shown.y(), shown.z());
  return buffer;
}

}  // namespace tubemesh
