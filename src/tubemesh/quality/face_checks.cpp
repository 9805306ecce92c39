// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/quality/face_checks.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "tubemesh/core/error.h"

namespace tubemesh {

namespace {

// checkMesh's tolerance of the concave-cell test (primitiveMesh::planarCosAngle_).
constexpr double kPlanarCosine = 1e-6;

struct FaceGeometry {
  Vec3 centre;
  Vec3 area;  ///< area vector, along the face's orientation
};

/// OpenFOAM's face centre and area vector: the triangles from each edge to the points' mean.
FaceGeometry face_geometry(const std::array<Vec3, 4>& p) {
  const Vec3 mean = 0.25 * (p[0] + p[1] + p[2] + p[3]);
  Vec3 sum_n = Vec3::Zero(), sum_ac = Vec3::Zero();
  double sum_a = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Vec3& a = p[i];
    const Vec3& b = p[(i + 1) % 4];
    const Vec3 n = (b - a).cross(mean - a);
    sum_n += n;
    sum_a += n.norm();
    sum_ac += n.norm() * (a + b + mean);
  }
  if (!(sum_a > 1e-300)) return {mean, Vec3::Zero()};
  return {sum_ac / (3.0 * sum_a), 0.5 * sum_n};
}

std::array<Vec3, 4> face_points(const std::vector<Vec3>& points, const std::array<int, 8>& hex, int face) {
  std::array<Vec3, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = points[hex[kHexFaces[face][k]]];
  return p;
}

/// A hex's six faces' geometry, in kHexFaces order.
using HexFaces = std::array<FaceGeometry, 6>;

HexFaces hex_faces_of(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  HexFaces faces;
  for (int f = 0; f < 6; ++f) faces[f] = face_geometry(face_points(points, hex, f));
  return faces;
}

Vec3 centre_of(const HexFaces& faces) {
  Vec3 estimate = Vec3::Zero();
  for (const FaceGeometry& face : faces) estimate += face.centre / 6.0;
  Vec3 centre = Vec3::Zero();
  double volume = 0.0;
  for (const FaceGeometry& face : faces) {
    const double pyramid = face.area.dot(face.centre - estimate);
    centre += pyramid * (0.75 * face.centre + 0.25 * estimate);
    volume += pyramid;
  }
  return std::abs(volume) > 1e-300 ? Vec3(centre / volume) : estimate;
}

bool concave_of(const HexFaces& faces) {
  // d.a / (|d| |a|) > -kPlanarCosine, without the square roots.
  for (int f = 0; f < 6; ++f) {
    const double area2 = faces[f].area.squaredNorm();
    for (int g = 0; g < 6; ++g) {
      if (g == f) continue;
      const Vec3 d = faces[g].centre - faces[f].centre;
      const double dot = d.dot(faces[f].area);
      if (dot >= 0.0 || dot * dot < kPlanarCosine * kPlanarCosine * d.squaredNorm() * area2) return true;
    }
  }
  return false;
}

/// checkMesh's cell determinant: of the sum of the outer products of the cell's internal faces'
/// area vectors (those with a use `across`), each over their mean area, over 8 (a cube's); 0
/// without internal faces.
double determinant(const std::array<Vec3, 6>& face_area, const int* across) {
  std::array<Vec3, 6> area;
  double mean = 0.0;
  int count = 0;
  for (int f = 0; f < 6; ++f) {
    if (across[f] < 0) continue;
    area[count] = face_area[f];
    mean += area[count].norm();
    ++count;
  }
  if (count == 0 || !(mean > 1e-300)) return 0.0;
  mean /= count;
  Eigen::Matrix3d tensor = Eigen::Matrix3d::Zero();
  for (int i = 0; i < count; ++i) tensor += (area[i] / mean) * (area[i] / mean).transpose();
  return std::abs(tensor.determinant()) / 8.0;  // a cube's tensor is 2 I: 1
}

/// The face-tets margin (see face_tets_margin) of `p`, oriented out of the cell whose centre is
/// `inside`; `outside` is the centre of the cell across it, if any.
double tets_margin(const std::array<Vec3, 4>& p, const Vec3& face_centre, const Vec3& inside, const Vec3* outside) {
  double edge = 0.0;
  for (int i = 0; i < 4; ++i) edge += 0.25 * (p[(i + 1) % 4] - p[i]).norm();
  const double scale = edge * edge * edge;
  if (!(scale > 0.0)) return -1.0;
  // The smaller volume of the tetrahedra from the triangle (a, b, c), oriented as the face, to
  // the two cell centres, each on its own side.
  auto least = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a);
    double v = (a - inside).dot(n);
    if (outside != nullptr) v = std::min(v, (*outside - a).dot(n));
    return v / (6.0 * scale);
  };
  double centre = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i) centre = std::min(centre, least(face_centre, p[i], p[(i + 1) % 4]));
  double diagonal = -std::numeric_limits<double>::infinity();
  for (int d = 0; d < 2; ++d)
    diagonal = std::max(diagonal,
                        std::min(least(p[d], p[d + 1], p[(d + 2) % 4]), least(p[d], p[(d + 2) % 4], p[(d + 3) % 4])));
  return std::min(centre, diagonal);
}

struct FaceUse {
  std::uint64_t high = 0, low = 0;  ///< the face's points, sorted, two to a word
  int hex = 0;
  int face = 0;
  [[nodiscard]] bool same_face(const FaceUse& other) const { return high == other.high && low == other.low; }
  bool operator<(const FaceUse& other) const {
    return high != other.high ? high < other.high
           : low != other.low ? low < other.low
           : hex != other.hex ? hex < other.hex
                              : face < other.face;
  }
};

/// Every (hex, face) use of a face, sorted so that the uses of one face are together: by their
/// smallest point (a counting sort), then within each of those few.
std::vector<FaceUse> sorted_face_uses(const std::vector<std::array<int, 8>>& hexes, std::size_t point_count) {
  std::vector<FaceUse> uses(6 * hexes.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hexes.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t h = range.begin(); h != range.end(); ++h)
                        for (int f = 0; f < 6; ++f) {
                          std::array<std::uint64_t, 4> key;
                          for (int k = 0; k < 4; ++k) key[k] = static_cast<std::uint32_t>(hexes[h][kHexFaces[f][k]]);
                          std::sort(key.begin(), key.end());
                          uses[6 * h + f] = {key[0] << 32 | key[1], key[2] << 32 | key[3], static_cast<int>(h), f};
                        }
                    });
  std::vector<std::size_t> offset(point_count + 1, 0);
  for (const FaceUse& use : uses) ++offset[(use.high >> 32) + 1];
  for (std::size_t v = 0; v < point_count; ++v) offset[v + 1] += offset[v];
  std::vector<FaceUse> by_point(uses.size());
  std::vector<std::size_t> next(offset.begin(), offset.end() - 1);
  for (const FaceUse& use : uses) by_point[next[use.high >> 32]++] = use;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, point_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t v = range.begin(); v != range.end(); ++v)
                        std::sort(by_point.begin() + static_cast<std::ptrdiff_t>(offset[v]),
                                  by_point.begin() + static_cast<std::ptrdiff_t>(offset[v + 1]));
                    });
  return by_point;
}

/// The start of every group of uses of one face, and the end.
std::vector<std::size_t> face_groups(const std::vector<FaceUse>& uses) {
  std::vector<std::size_t> starts;
  starts.reserve(uses.size() / 2 + 1);
  for (std::size_t i = 0; i < uses.size(); ++i)
    if (i == 0 || !uses[i].same_face(uses[i - 1])) starts.push_back(i);
  starts.push_back(uses.size());
  return starts;
}

/// Per hex * 6 + face, the use across it (hex * 6 + face) where exactly two hexes share it, else -1.
std::vector<int> across_of(const std::vector<FaceUse>& uses, const std::vector<std::size_t>& starts,
                           std::size_t hex_count) {
  std::vector<int> across(6 * hex_count, -1);
  for (std::size_t g = 0; g + 1 < starts.size(); ++g) {
    if (starts[g + 1] - starts[g] != 2) continue;
    const FaceUse& a = uses[starts[g]];
    const FaceUse& b = uses[starts[g] + 1];
    across[6 * a.hex + a.face] = 6 * b.hex + b.face;
    across[6 * b.hex + b.face] = 6 * a.hex + a.face;
  }
  return across;
}

/// The figures of a range of face groups, merged by the reduction.
/// OpenFOAM's face skewness (primitiveMeshTools::faceSkewness): how far the face centre lies
/// from where the line between the cell centres (at a boundary face, the face's normal through
/// the cell centre) crosses the face, over the distance from the centre to the face's edge in that
/// direction (at least 0.2 of the centres' distance; 0.4 of the normal's at a boundary).
double face_skewness(const std::array<Vec3, 4>& p, const FaceGeometry& face, const Vec3& own, const Vec3* neighbour) {
  constexpr double kTiny = 1e-300;
  const Vec3 to_face = face.centre - own;
  Vec3 d;
  double least = 0.0;
  if (neighbour != nullptr) {
    d = *neighbour - own;
    least = 0.2 * d.norm();
  } else {
    const Vec3 normal = face.area / (face.area.norm() + kTiny);
    d = normal * normal.dot(to_face);
    least = 0.4 * d.norm();
  }
  const Vec3 skew = to_face - (face.area.dot(to_face) / (face.area.dot(d) + kTiny)) * d;
  const Vec3 direction = skew / (skew.norm() + kTiny);
  double reach = least + kTiny;
  for (const Vec3& corner : p) reach = std::max(reach, std::abs(direction.dot(corner - face.centre)));
  return skew.norm() / reach;
}

struct Tally {
  std::size_t internal = 0, boundary = 0, non_manifold = 0, severe = 0, errors = 0, negative_tets = 0, skewed = 0;
  double max_angle = -1.0, cosine_sum = 0.0, max_skewness = 0.0;
  Vec3 worst_at = Vec3::Zero(), most_skewed_at = Vec3::Zero();
  std::size_t first_negative = SIZE_MAX;
  Vec3 first_negative_at = Vec3::Zero();
  std::vector<int> failing;  // hexes

  void merge(const Tally& o) {
    internal += o.internal;
    boundary += o.boundary;
    non_manifold += o.non_manifold;
    severe += o.severe;
    errors += o.errors;
    negative_tets += o.negative_tets;
    skewed += o.skewed;
    if (o.max_skewness > max_skewness) {
      max_skewness = o.max_skewness;
      most_skewed_at = o.most_skewed_at;
    }
    failing.insert(failing.end(), o.failing.begin(), o.failing.end());
    cosine_sum += o.cosine_sum;
    if (o.max_angle > max_angle) {
      max_angle = o.max_angle;
      worst_at = o.worst_at;
    }
    if (o.first_negative < first_negative) {
      first_negative = o.first_negative;
      first_negative_at = o.first_negative_at;
    }
  }
};

}  // namespace

bool is_concave(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  return concave_of(hex_faces_of(points, hex));
}

Vec3 hex_centre(const std::vector<Vec3>& points, const std::array<int, 8>& hex) {
  return centre_of(hex_faces_of(points, hex));
}

double cell_determinant(const std::vector<Vec3>& points, const std::array<int, 8>& hex, const int* across) {
  const HexFaces faces = hex_faces_of(points, hex);
  std::array<Vec3, 6> areas;
  for (int f = 0; f < 6; ++f) areas[f] = faces[f].area;
  return determinant(areas, across);
}

double face_tets_margin(const std::vector<Vec3>& points, const std::array<int, 8>& hex, int face, const Vec3& centre,
                        const Vec3* other_centre) {
  const std::array<Vec3, 4> p = face_points(points, hex, face);
  return tets_margin(p, face_geometry(p).centre, centre, other_centre);
}

std::vector<int> faces_across(const std::vector<std::array<int, 8>>& hexes, std::size_t point_count) {
  const std::vector<FaceUse> uses = sorted_face_uses(hexes, point_count);
  return across_of(uses, face_groups(uses), hexes.size());
}

FaceChecks check_faces(const HexMesh& mesh, std::vector<int>* across) {
  const auto& points = mesh.points;
  const auto& hexes = mesh.hexes;
  for (std::size_t h = 0; h < hexes.size(); ++h)
    for (int v : hexes[h])
      if (v < 0 || static_cast<std::size_t>(v) >= points.size())
        throw InvalidInputError("quality", "check_faces: hex " + std::to_string(h) + " refers to point " +
                                               std::to_string(v) + ", but the mesh has " +
                                               std::to_string(points.size()) + " points");
  std::vector<Vec3> centres(hexes.size());
  std::vector<std::array<Vec3, 6>> areas(hexes.size());  // each hex's faces' area vectors, outward
  std::vector<char> concave(hexes.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hexes.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t h = range.begin(); h != range.end(); ++h) {
                        const HexFaces faces = hex_faces_of(points, hexes[h]);
                        centres[h] = centre_of(faces);
                        concave[h] = concave_of(faces);
                        for (int f = 0; f < 6; ++f) areas[h][f] = faces[f].area;
                      }
                    });
  const std::vector<FaceUse> uses = sorted_face_uses(hexes, points.size());
  const std::vector<std::size_t> starts = face_groups(uses);
  // The faces between two hexes (checkMesh's determinant uses only those) have a use across.
  std::vector<int> across_uses = across_of(uses, starts, hexes.size());
  std::vector<char> small_determinant(hexes.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hexes.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t h = range.begin(); h != range.end(); ++h)
                        small_determinant[h] = determinant(areas[h], &across_uses[6 * h]) < kSmallDeterminant;
                    });

  const double cos_severe = std::cos(kSevereNonOrthogonality * std::numbers::pi / 180.0);
  const Tally tally = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, starts.size() - 1, 1024), Tally{},
      [&](const tbb::blocked_range<std::size_t>& range, Tally t) {
        for (std::size_t g = range.begin(); g != range.end(); ++g) {
          const std::size_t first = starts[g], count = starts[g + 1] - first;
          const FaceUse& own = uses[first];
          const std::array<Vec3, 4> p = face_points(points, hexes[own.hex], own.face);
          const FaceGeometry geometry = face_geometry(p);
          bool tets = true;
          double skewness = 0.0;
          if (count == 1) {
            tets = tets_margin(p, geometry.centre, centres[own.hex], nullptr) > 0.0;
            skewness = face_skewness(p, geometry, centres[own.hex], nullptr);
            ++t.boundary;
          } else if (count == 2) {
            ++t.internal;
            const FaceUse& other = uses[first + 1];
            // The two hexes must use the face in opposite senses.
            if (areas[other.hex][other.face].dot(geometry.area) >= 0.0) ++t.non_manifold;
            tets = tets_margin(p, geometry.centre, centres[own.hex], &centres[other.hex]) > 0.0;
            skewness = face_skewness(p, geometry, centres[own.hex], &centres[other.hex]);
            const Vec3 d = centres[other.hex] - centres[own.hex];
            const double denominator = d.norm() * geometry.area.norm();
            const double cosine = denominator > 0.0 ? std::clamp(d.dot(geometry.area) / denominator, -1.0, 1.0) : -1.0;
            const double angle = std::acos(cosine) * 180.0 / std::numbers::pi;
            t.cosine_sum += cosine;
            if (cosine < cos_severe) ++t.severe;
            if (cosine <= 0.0) ++t.errors;
            if (angle > t.max_angle) {
              t.max_angle = angle;
              t.worst_at = geometry.centre;
            }
          } else {
            ++t.non_manifold;
          }
          if (skewness > kHighSkewness) ++t.skewed;
          if (skewness > t.max_skewness) {
            t.max_skewness = skewness;
            t.most_skewed_at = geometry.centre;
          }
          if (!tets) {
            ++t.negative_tets;
            for (std::size_t u = first; u < first + count; ++u) t.failing.push_back(uses[u].hex);
            if (g < t.first_negative) {
              t.first_negative = g;
              t.first_negative_at = geometry.centre;
            }
          }
        }
        return t;
      },
      [](Tally a, const Tally& b) {
        a.merge(b);
        return a;
      });
  FaceChecks checks;
  checks.internal_faces = tally.internal;
  checks.boundary_faces = tally.boundary;
  checks.non_manifold_faces = tally.non_manifold;
  checks.max_non_orthogonality = std::max(tally.max_angle, 0.0);
  checks.mean_non_orthogonality =
      tally.internal > 0
          ? std::acos(std::min(1.0, tally.cosine_sum / static_cast<double>(tally.internal))) * 180.0 / std::numbers::pi
          : 0.0;
  checks.severely_non_orthogonal = tally.severe;
  checks.non_orthogonality_errors = tally.errors;
  checks.worst_non_orthogonal_at = tally.worst_at;
  checks.max_skewness = tally.max_skewness;
  checks.skewed_faces = tally.skewed;
  checks.most_skewed_at = tally.most_skewed_at;
  checks.negative_face_tets = tally.negative_tets;
  checks.first_negative_face_tet_at = tally.first_negative_at;
  checks.concave_cells = static_cast<std::size_t>(std::count(concave.begin(), concave.end(), 1));
  checks.small_determinant_cells =
      static_cast<std::size_t>(std::count(small_determinant.begin(), small_determinant.end(), 1));
  auto first_centre = [&](const std::vector<char>& flagged) {
    const auto at = std::find(flagged.begin(), flagged.end(), 1);
    Vec3 centre = Vec3::Zero();
    if (at != flagged.end())
      for (int v : hexes[at - flagged.begin()]) centre += points[v] / 8.0;
    return centre;
  };
  checks.first_concave_at = first_centre(concave);
  checks.first_small_determinant_at = first_centre(small_determinant);
  checks.failing_hexes = tally.failing;
  for (std::size_t h = 0; h < hexes.size(); ++h)
    if (concave[h] || small_determinant[h]) checks.failing_hexes.push_back(static_cast<int>(h));
  std::sort(checks.failing_hexes.begin(), checks.failing_hexes.end());
  checks.failing_hexes.erase(std::unique(checks.failing_hexes.begin(), checks.failing_hexes.end()),
                             checks.failing_hexes.end());
  if (across != nullptr) *across = std::move(across_uses);
  return checks;
}

}  // namespace tubemesh
