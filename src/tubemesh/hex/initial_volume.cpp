// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/initial_volume.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>

#include "tubemesh/core/error.h"

namespace tubemesh {

namespace {

constexpr const char* kStage = "hex";

/// The core's rings are the surface's, shrunk to this fraction about their axis point.  Between
/// them, a shell of hexes; inside, the paper's prisms.  The prisms' triangles make, in every
/// cross-section, an interior point of 3 cells (at most sin 120 = 0.87) per triangle and the axis
/// of V cells; with the prisms only in the core, 14 % of the hexes of two steps touch them instead
/// of 33 %, and the wall gets a layer of hexes with edges normal to it.
constexpr double kCoreScale = 0.5;

/// Builds the cells and keeps count.
class VolumeBuilder {
 public:
  explicit VolumeBuilder(InitialVolume& volume) : volume_(volume) {}

  int add_point(const Vec3& p, int label) {
    volume_.cells.points.push_back(p);
    volume_.cells.point_label.push_back(label);
    return static_cast<int>(volume_.cells.points.size()) - 1;
  }

  Vec3 centroid(const std::vector<int>& ring) const {
    Vec3 sum = Vec3::Zero();
    for (int p : ring) sum += volume_.cells.points[p];
    return sum / static_cast<double>(ring.size());
  }

  /// The core point under surface point p, on the way to its ring's axis point.
  int core(int p, int axis) {
    const auto [at, inserted] = core_.emplace(p, -1);
    if (inserted) {
      const Vec3& centre = volume_.cells.points[axis];
      const Vec3 position = centre + kCoreScale * (volume_.cells.points[p] - centre);
      // Under a vessel end's rim the core lies inside the end's disk.
      const int label = volume_.cells.point_label[p] == kRimPoint ? volume_.cells.point_label[axis] : kInteriorPoint;
      at->second = add_point(position, label);
    }
    return at->second;
  }

  /// Under the outward quad (a, b, c, d), edge a-b on the ring around axis point x and edge d-c
  /// on the ring around y: a shell hex down to the core's quad, and the prism under that.
  void add_column(const std::array<int, 4>& q, int x, int y, int branch) {
    const auto [a, b, c, d] = q;
    const int ca = core(a, x), cb = core(b, x), cc = core(c, y), cd = core(d, y);
    volume_.cells.add_cell(
        {{a, b, c, d}, {ca, cd, cc, cb}, {b, a, ca, cb}, {c, b, cb, cc}, {d, c, cc, cd}, {a, d, cd, ca}}, branch);
    volume_.cells.add_cell({{ca, cb, cc, cd}, {cb, ca, x}, {cd, cc, y}, {cc, cb, x, y}, {ca, cd, y, x}}, branch);
    ++volume_.shell_hexes;
    ++volume_.prisms;
  }

  /// Under the outward triangle (a, b, c) of a blind end's centre: a shell prism down to the
  /// core's triangle, and the tetrahedron from that to axis point x.
  void add_cap_column(int a, int b, int c, int x, int branch) {
    const int ca = core(a, x), cb = core(b, x), cc = core(c, x);
    volume_.cells.add_cell({{a, b, c}, {ca, cc, cb}, {b, a, ca, cb}, {c, b, cb, cc}, {a, c, cc, ca}}, branch);
    volume_.cells.add_cell({{ca, cb, cc}, {cb, ca, x}, {cc, cb, x}, {ca, cc, x}}, branch);
    ++volume_.prisms;
    ++volume_.tetrahedra;
  }

 private:
  InitialVolume& volume_;
  std::map<int, int> core_;
};

}  // namespace

InitialVolume initial_volume(const RefinedSurface& surface, const DecompositionResult& decomposition) {
  const QuadResult& quad = surface.quad;
  const ParameterizationResult& parameterization = surface.parameterization;
  const int branch_count = static_cast<int>(quad.grid.size());
  ensure(branch_count == static_cast<int>(decomposition.branches.size()) &&
             branch_count == static_cast<int>(parameterization.branches.size()),
         kStage,
         "the surface has " + std::to_string(branch_count) + " branch grids and " +
             std::to_string(parameterization.branches.size()) + " parameterized branches for " +
             std::to_string(decomposition.branches.size()) + " branches");
  ensure(surface.fit.control.points.size() == quad.mesh.points.size(), kStage,
         "the control mesh has " + std::to_string(surface.fit.control.points.size()) + " points for " +
             std::to_string(quad.mesh.points.size()) + " quad-mesh points");
  for (int b = 0; b < branch_count; ++b) {
    const int V = parameterization.branches[b].v_intervals;
    const std::size_t size = quad.grid[b].size();
    ensure(V >= 3 && size >= 2 * static_cast<std::size_t>(V) && size % V == 0, kStage,
           describe_branch(decomposition.centerline, b) + ": a grid of " + std::to_string(size) + " points for " +
               std::to_string(V) + " around");
  }
  InitialVolume volume;
  volume.cells.points = surface.fit.control.points;
  volume.cells.point_label.assign(volume.cells.points.size(), 0);
  VolumeBuilder builder(volume);
  const auto& ends = decomposition.centerline.end_node_of_vessel_end;
  volume.end_patches = static_cast<int>(ends.size());
  std::vector<int> patch_uses(ends.size(), 0);

  // One axis point per junction, at the centroid of all its contours' points.
  std::map<int, std::set<int>> junction_points;
  for (int b = 0; b < branch_count; ++b) {
    const int V = parameterization.branches[b].v_intervals;
    const int U = static_cast<int>(quad.grid[b].size()) / V - 1;
    for (int e = 0; e < 2; ++e) {
      const Contour& contour = decomposition.branches[b].contours[e];
      const auto row = quad.grid[b].begin() + (e == 0 ? 0 : static_cast<std::ptrdiff_t>(U) * V);
      if (contour.kind == ContourKind::junction) junction_points[contour.node].insert(row, row + V);
      if (contour.kind == ContourKind::vessel_end) {
        // The fit leaves the rim's control points off the end's plane by up to 1e-4 of the
        // diagonal; on it, the end's disk is flat, as the end was cut.
        const std::vector<int> rim(row, row + V);
        const Vec3 centre = builder.centroid(rim);
        Vec3 normal = Vec3::Zero();
        for (int k = 0; k < V; ++k)
          normal += (volume.cells.points[rim[k]] - centre).cross(volume.cells.points[rim[(k + 1) % V]] - centre);
        normal.normalize();
        for (int p : rim) {
          volume.cells.points[p] -= (volume.cells.points[p] - centre).dot(normal) * normal;
          volume.cells.point_label[p] = kRimPoint;
        }
      }
    }
  }
  std::map<int, int> junction_axis;
  for (const auto& [node, points] : junction_points)
    junction_axis[node] = builder.add_point(builder.centroid({points.begin(), points.end()}), kInteriorPoint);

  std::map<int, int> cap_axis;  // point of a blind end's contour -> its ring's axis point
  for (int b = 0; b < branch_count; ++b) {
    const std::vector<int>& grid = quad.grid[b];
    const int V = parameterization.branches[b].v_intervals;
    const int U = static_cast<int>(grid.size()) / V - 1;
    std::vector<int> axis(U + 1);
    for (int i = 0; i <= U; ++i) {
      const std::vector<int> ring(grid.begin() + static_cast<std::ptrdiff_t>(i) * V,
                                  grid.begin() + static_cast<std::ptrdiff_t>(i + 1) * V);
      const Contour* contour = i == 0   ? &decomposition.branches[b].contours[0]
                               : i == U ? &decomposition.branches[b].contours[1]
                                        : nullptr;
      if (contour != nullptr && contour->kind == ContourKind::junction) {
        axis[i] = junction_axis.at(contour->node);
        continue;
      }
      int label = kInteriorPoint;
      if (contour != nullptr && contour->kind == ContourKind::vessel_end) {
        const auto end = std::find(ends.begin(), ends.end(), contour->node);
        ensure(end != ends.end(), kStage,
               describe_branch(decomposition.centerline, b) + " ends at node " + std::to_string(contour->node) +
                   ", which closes no vessel end");
        // Patch k closes vessel end k - 1 of the repaired surface, as report.json lists them.
        label = static_cast<int>(end - ends.begin()) + 1;
        ensure(++patch_uses[label - 1] == 1, kStage,
               "vessel end " + std::to_string(label - 1) + " closes more than one branch");
      }
      axis[i] = builder.add_point(builder.centroid(ring), label);
      if (contour != nullptr && contour->kind == ContourKind::blind_cap)
        for (int p : ring) cap_axis[p] = axis[i];
    }
    for (int i = 0; i < U; ++i) {
      if (axis[i] == axis[i + 1])
        throw NotMeshableError(kStage, describe_branch(decomposition.centerline, b) +
                                           " leaves and rejoins one junction with no ring between; the volume "
                                           "would have no axis along it");
      for (int j = 0; j < V; ++j) {
        const int jn = (j + 1) % V;
        builder.add_column({grid[i * V + j], grid[i * V + jn], grid[(i + 1) * V + jn], grid[(i + 1) * V + j]}, axis[i],
                           axis[i + 1], b);
      }
    }
  }

  for (const CapGrid& cap : quad.caps) {
    const int V = static_cast<int>(cap.rings.front().size());
    const int rings = static_cast<int>(cap.rings.size()) - 1;
    const auto found = cap_axis.find(cap.rings.front().front());
    ensure(found != cap_axis.end(), kStage,
           "the cap of " + describe_branch(decomposition.centerline, cap.branch) + " starts on no blind-end contour");
    std::vector<int> axis{found->second};
    for (int r = 1; r <= rings; ++r) axis.push_back(builder.add_point(builder.centroid(cap.rings[r]), kInteriorPoint));
    for (int r = 0; r < rings; ++r)
      for (int k = 0; k < V; ++k)
        builder.add_column(quad.mesh.quads[cap.first_quad + r * V + k], axis[r], axis[r + 1], cap.branch);
    const auto& points = volume.cells.points;
    for (int q = cap.first_quad + rings * V; q < cap.first_quad + rings * V + cap.n * cap.m; ++q) {
      const auto [a, b, c, d] = quad.mesh.quads[q];
      if ((points[a] - points[c]).squaredNorm() <= (points[b] - points[d]).squaredNorm()) {
        builder.add_cap_column(a, b, c, axis.back(), cap.branch);
        builder.add_cap_column(a, c, d, axis.back(), cap.branch);
      } else {
        builder.add_cap_column(a, b, d, axis.back(), cap.branch);
        builder.add_cap_column(b, c, d, axis.back(), cap.branch);
      }
    }
  }
  return volume;
}

}  // namespace tubemesh
