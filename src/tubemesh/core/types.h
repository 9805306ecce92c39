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

/// \brief The spacing of the numbers of `significant_bits` bits (24 for float, 53 for double) at
/// `magnitude`: the step in which a coordinate that large is resolved (0 for a magnitude of 0).
[[nodiscard]] double number_spacing(double magnitude, int significant_bits);

/// \brief The centre of the points' bounding box, rounded to a multiple of the spacing of the
/// doubles at the largest coordinate: for a model far from the origin, subtracting it and adding
/// it back give the same numbers again (Sterbenz), and elsewhere lose at most that last bit.
/// \details The pipeline works in a frame with this origin: a scan in scanner coordinates, far
/// from the origin, then keeps as many digits in differences of positions (volumes, planes, small
/// moves) as one around it.
[[nodiscard]] Vec3 centring_origin(const std::vector<Vec3>& points);

/// \brief While one lives, positions shown to the user (format_position, report.json) are
/// moved by `origin`: back from the pipeline's working frame into the input's.
/// \details One at a time per process (it restores the previous origin when it dies); the
/// stages' threads read it, so it is set before they start.
class ShownFrame {
 public:
  explicit ShownFrame(const Vec3& origin);
  ~ShownFrame();
  ShownFrame(const ShownFrame&) = delete;
  ShownFrame& operator=(const ShownFrame&) = delete;

 private:
  Vec3 previous_;
};

/// \brief `p` in the frame positions are shown in (see ShownFrame).
[[nodiscard]] Vec3 shown_position(const Vec3& p);

/// \brief "(x, y, z)" of shown_position(p), with enough digits to find the place again.
std::string format_position(const Vec3& p);

}  // namespace tubemesh
