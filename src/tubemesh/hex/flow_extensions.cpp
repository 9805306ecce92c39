// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/flow_extensions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "tubemesh/core/error.h"
#include "tubemesh/hex/end_patches.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "hex";
constexpr double kClearance = 0.5;  // the distance kept from the rest of the mesh, x the end's radius
constexpr double kReach = 1.5;      // the cylinder around the axis searched for it, x the radius
// The steps along an extension grow from the end's own by this ratio up to this many times it:
// the flow's gradients are at the joint, and 5 diameters at the end's step took 80 hexes along.
constexpr double kGrowth = 1.1;
constexpr double kMostStretch = 4.0;

/// The distances of an extension's layers from its end, the last `length`: steps from `step`
/// growing by kGrowth to kMostStretch x, the count whose sum is nearest `length`, scaled to it.
std::vector<double> layer_distances(double length, double step) {
  std::vector<double> distances;
  double sum = 0.0, next = step;
  while (sum + 0.5 * next < length) {
    sum += next;
    distances.push_back(sum);
    next = std::min(next * kGrowth, kMostStretch * step);
  }
  if (distances.empty()) distances.push_back(length);
  const double scale = length / distances.back();
  for (double& d : distances) d *= scale;
  return distances;
}

using Face = std::array<int, 4>;

/// A vessel end's patch as the extension needs it.
struct EndFace {
  std::vector<int> quads;                // indices into the boundary
  std::vector<std::pair<int, int>> rim;  // its boundary edges, directed as in their quads
  std::vector<int> points;               // its points, each once
  Vec3 centre = Vec3::Zero(), normal = Vec3::Zero();
  double area = 0.0, radius = 0.0, step = 0.0;
};

EndFace end_face(const SubdividedMesh& mesh, const EndPatch& patch) {
  EndFace end;
  const std::vector<Vec3>& p = mesh.points;
  end.centre = patch.centre;
  end.normal = patch.normal;
  end.area = patch.area;
  std::map<std::pair<int, int>, int> edge_uses;
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q) {
    if (mesh.boundary_patch[q] != patch.patch) continue;
    end.quads.push_back(static_cast<int>(q));
    const Face& quad = mesh.boundary.quads[q];
    for (int k = 0; k < 4; ++k) {
      ++edge_uses[std::minmax(quad[k], quad[(k + 1) % 4])];
      end.points.push_back(quad[k]);
    }
  }
  if (end.quads.empty()) return end;
  std::sort(end.points.begin(), end.points.end());
  end.points.erase(std::unique(end.points.begin(), end.points.end()), end.points.end());
  double rim_length = 0.0;
  for (int q : end.quads) {
    const Face& quad = mesh.boundary.quads[q];
    for (int k = 0; k < 4; ++k) {
      const int a = quad[k], b = quad[(k + 1) % 4];
      if (edge_uses[std::minmax(a, b)] != 1) continue;
      end.rim.emplace_back(a, b);
      rim_length += (p[b] - p[a]).norm();
      const Vec3 off_axis = p[a] - end.centre;
      end.radius = std::max(end.radius, (off_axis - off_axis.dot(end.normal) * end.normal).norm());
    }
  }
  // The step along: the wall's edges leaving the rim, as long on average (the rim's own without any).
  std::vector<char> on_end(p.size(), 0);
  for (int v : end.points) on_end[v] = 1;
  double leaving = 0.0;
  int leaving_count = 0;
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q) {
    if (mesh.boundary_patch[q] != 0) continue;
    const Face& quad = mesh.boundary.quads[q];
    for (int k = 0; k < 4; ++k) {
      const int a = quad[k], b = quad[(k + 1) % 4];
      if (on_end[a] != on_end[b]) {
        leaving += (p[b] - p[a]).norm();
        ++leaving_count;
      }
    }
  }
  end.step = leaving_count > 0 ? leaving / leaving_count
                               : (end.rim.empty() ? 0.0 : rim_length / static_cast<double>(end.rim.size()));
  return end;
}

std::string format_length(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

}  // namespace

double FlowExtensionOptions::length_of(int patch) const {
  for (const auto& [end, length] : per_end)
    if (end == patch) return length;
  return length;
}

bool FlowExtensionOptions::any() const {
  return length > 0.0 ||
         std::any_of(per_end.begin(), per_end.end(), [](const std::pair<int, double>& e) { return e.second > 0.0; });
}

void FlowExtensionOptions::validate(std::size_t end_count) const {
  const auto check_length = [](double value, const std::string& what) {
    if (!(value >= 0.0 && value <= kMostExtension))
      throw InvalidInputError(kStage, what + "'s flow extension must be between 0 and " +
                                          format_length(kMostExtension) + " of its diameters, not " +
                                          format_length(value));
  };
  check_length(length, "every end");
  std::vector<int> named;
  for (const auto& [end, value] : per_end) {
    if (end < 1 || static_cast<std::size_t>(end) > end_count)
      throw InvalidInputError(kStage, "--extend " + std::to_string(end) + ":" + format_length(value) +
                                          ": the surface has " + std::to_string(end_count) +
                                          " vessel end(s), numbered from 1 as in report.json's input.ends");
    check_length(value, "vessel end " + std::to_string(end));
    named.push_back(end);
  }
  std::sort(named.begin(), named.end());
  if (const auto twice = std::adjacent_find(named.begin(), named.end()); twice != named.end())
    throw InvalidInputError(kStage, "--extend names vessel end " + std::to_string(*twice) + " twice");
}

FlowExtensionsResult add_flow_extensions(SubdividedMesh& mesh, int end_count, const FlowExtensionOptions& options) {
  options.validate(static_cast<std::size_t>(end_count));
  FlowExtensionsResult result;
  // Every end's patch as it is before any is extended (extending one leaves the others' faces).
  const std::vector<EndPatch> patches = end_patches(mesh.points, mesh.boundary.quads, mesh.boundary_patch, end_count);
  const std::size_t original_points = mesh.points.size();
  std::vector<char> obstacle(original_points, 0);
  for (const Face& quad : mesh.boundary.quads)
    for (int v : quad) obstacle[v] = 1;
  std::vector<char> removed(mesh.boundary.quads.size(), 0);
  std::vector<Face> added_quads;
  std::vector<int> added_patch;

  for (int patch = 1; patch <= end_count; ++patch) {
    const double diameters = options.length_of(patch);
    if (!(diameters > 0.0)) continue;
    const EndFace end = end_face(mesh, patches[static_cast<std::size_t>(patch - 1)]);
    if (end.quads.empty() || end.step <= 0.0)
      throw InternalError(kStage, "vessel end " + std::to_string(patch) + " has no faces with a rim to extend");
    EndExtension extension;
    extension.patch = patch;
    const double diameter = 2.0 * std::sqrt(end.area / std::numbers::pi);
    extension.requested = extension.length = diameters * diameter;
    // The nearest point ahead of the end within the cylinder, of the mesh or of an extension before.
    double ahead = extension.requested + kClearance * end.radius;
    std::optional<Vec3> nearest;
    for (std::size_t v = 0; v < mesh.points.size(); ++v) {
      if (v < original_points && !obstacle[v]) continue;
      const Vec3 offset = mesh.points[v] - end.centre;
      const double along = offset.dot(end.normal);
      if (along <= 1e-6 * end.radius || along >= ahead) continue;
      if ((offset - along * end.normal).norm() >= kReach * end.radius) continue;
      ahead = along;
      nearest = mesh.points[v];
    }
    if (nearest) {
      extension.length = std::max(0.0, ahead - kClearance * end.radius);
      const bool built = extension.length >= 0.5 * end.step;
      extension.shortened =
          "vessel end " + std::to_string(patch) + "'s extension of " + format_length(diameters) + " diameters (" +
          format_length(extension.requested) + ") would come within " + format_length(kClearance) +
          " radius of the mesh at " + format_position(*nearest) +
          (built ? ": shortened to " + format_length(extension.length / diameter) + " diameters" : ": not built");
      if (!built) extension.length = 0.0;
    }
    if (extension.length > 0.0) {
      // An end whose faces all but collapsed (a step of 0 is refused above) would be extended by
      // millions of layers.
      if (!(end.step > 1e-6 * extension.length))
        throw InternalError(kStage, "vessel end " + std::to_string(patch) + "'s faces are " + std::to_string(end.step) +
                                        " deep, too thin to step an extension of " + format_length(extension.length) +
                                        " along");
      const std::vector<double> distance = layer_distances(extension.length, end.step);
      const int layers = static_cast<int>(distance.size());
      extension.layers = layers;
      // Point i of the end at layer j (1..layers) is first + (j - 1) * n + i.
      const int n = static_cast<int>(end.points.size());
      const int first = static_cast<int>(mesh.points.size());
      std::unordered_map<int, int> slot;
      for (int i = 0; i < n; ++i) slot.emplace(end.points[i], i);
      const auto at = [&](int v, int j) { return j == 0 ? v : first + (j - 1) * n + slot.at(v); };
      for (int j = 1; j <= layers; ++j)
        for (int v : end.points) {
          mesh.points.push_back(mesh.points[v] + distance[j - 1] * end.normal);
          const bool rim = mesh.point_label[v] == kRimPoint;
          mesh.point_label.push_back(j < layers ? (rim ? 0 : kInteriorPoint) : mesh.point_label[v]);
        }
      for (int v : end.points) mesh.point_label[v] = mesh.point_label[v] == kRimPoint ? 0 : kInteriorPoint;
      std::vector<Face> faces;
      for (int q : end.quads) faces.push_back(mesh.boundary.quads[q]);
      const std::vector<int> owner = face_owners(mesh.hexes, faces);
      for (std::size_t f = 0; f < faces.size(); ++f) {
        if (owner[f] < 0)
          throw InternalError(kStage, "a face of vessel end " + std::to_string(patch) + " belongs to no hex");
        const Face& q = faces[f];
        for (int j = 1; j <= layers; ++j) {
          mesh.hexes.push_back({at(q[0], j - 1), at(q[1], j - 1), at(q[2], j - 1), at(q[3], j - 1), at(q[0], j),
                                at(q[1], j), at(q[2], j), at(q[3], j)});
          mesh.hex_branch.push_back(mesh.hex_branch[owner[f]]);
          if (!mesh.hex_parent.empty()) mesh.hex_parent.push_back(mesh.hex_parent[owner[f]]);
        }
        added_quads.push_back({at(q[0], layers), at(q[1], layers), at(q[2], layers), at(q[3], layers)});
        added_patch.push_back(patch);
        removed[end.quads[f]] = 1;
      }
      for (const auto& [a, b] : end.rim)
        for (int j = 1; j <= layers; ++j) {
          added_quads.push_back({at(a, j - 1), at(b, j - 1), at(b, j), at(a, j)});
          added_patch.push_back(0);
        }
      result.hexes += layers * static_cast<int>(faces.size());
    }
    result.ends.push_back(std::move(extension));
  }

  QuadMesh boundary;
  std::vector<int> patch;
  for (std::size_t q = 0; q < mesh.boundary.quads.size(); ++q)
    if (!removed[q]) {
      boundary.quads.push_back(mesh.boundary.quads[q]);
      patch.push_back(mesh.boundary_patch[q]);
    }
  result.first_quad = boundary.quads.size();
  boundary.quads.insert(boundary.quads.end(), added_quads.begin(), added_quads.end());
  patch.insert(patch.end(), added_patch.begin(), added_patch.end());
  mesh.boundary.quads = std::move(boundary.quads);
  mesh.boundary_patch = std::move(patch);
  return result;
}

}  // namespace tubemesh
