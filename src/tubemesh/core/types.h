// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace tubemesh {

using Vec3 = Eigen::Vector3d;

/// \brief A named per-point or per-cell array, written to files under exactly this name.
struct Field {
  std::string name;
  std::variant<std::vector<std::int32_t>, std::vector<double>> values;
  [[nodiscard]] std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, values);
  }
};

/// \brief Per-point and per-cell arrays of a mesh.
struct Attributes {
  std::vector<Field> point_data;
  std::vector<Field> cell_data;
};

/// \brief Axis-aligned bounding box.
struct BoundingBox {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);
  [[nodiscard]] double diagonal() const { return (max - min).norm(); }
};

/// \brief The bounding box of `points` (all zero when empty).
BoundingBox bounding_box(const std::vector<Vec3>& points);

/// \brief "(x, y, z)" with enough digits to find the place again.
std::string format_position(const Vec3& p);

}  // namespace tubemesh
