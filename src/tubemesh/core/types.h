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
using Mat3 = Eigen::Matrix3d;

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

/// \brief The centre of a bounding box, rounded to a multiple of the spacing of the doubles at
/// its largest coordinate: for a model far from the origin, subtracting it and adding it back
/// give the same numbers again (Sterbenz), and elsewhere lose at most that last bit.
[[nodiscard]] Vec3 centring_origin(const BoundingBox& box);

/// \brief The frame the stages work in: the input's moved to `origin` and turned to `axes`
/// (columns: the working frame's x, y and z in the input's).
struct WorkingFrame {
  Vec3 origin = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  [[nodiscard]] Vec3 to_working(const Vec3& input) const { return axes.transpose() * (input - origin); }
  [[nodiscard]] Vec3 to_input(const Vec3& working) const { return axes * working + origin; }
  [[nodiscard]] Vec3 direction_to_input(const Vec3& working) const { return axes * working; }
};

/// \brief The frame a surface is meshed in, so that the mesh does not depend on where the model
/// sits nor on how it is turned: the origin at its bounding box's centre (centring_origin: a scan
/// far from the origin keeps as many digits in differences of positions as one around it), the
/// axes its principal axes (the second moments of its area, the largest first), each pointing to
/// the side where the area's third moment along it is positive.
/// \details A turned copy of the surface gets the same working coordinates up to round-off.
/// Where the axes are not set by the surface beyond round-off (two moments, or a third moment,
/// equal within 1e-9 of the largest: a model whose coordinates are exactly symmetric), the
/// input's axes are kept.  Polygons with an index out of range are skipped (the repair refuses
/// them).
[[nodiscard]] WorkingFrame working_frame(const std::vector<Vec3>& points,
                                         const std::vector<std::vector<int>>& polygons);

/// \brief While one lives, positions and directions shown to the user (format_position,
/// report.json) are taken by `frame` back from the pipeline's working frame into the input's.
/// \details One at a time per process (it restores the previous frame when it dies); the
/// stages' threads read it, so it is set before they start.
class ShownFrame {
 public:
  explicit ShownFrame(const WorkingFrame& frame);
  ~ShownFrame();
  ShownFrame(const ShownFrame&) = delete;
  ShownFrame& operator=(const ShownFrame&) = delete;

 private:
  WorkingFrame previous_;
};

/// \brief `p` in the frame positions are shown in (see ShownFrame).
[[nodiscard]] Vec3 shown_position(const Vec3& p);

/// \brief The direction `d` in the frame positions are shown in (see ShownFrame).
[[nodiscard]] Vec3 shown_direction(const Vec3& d);

/// \brief "(x, y, z)" of shown_position(p), with enough digits to find the place again.
std::string format_position(const Vec3& p);

}  // namespace tubemesh
