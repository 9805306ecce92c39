// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/hex/initial_volume.h"

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>

#include "tubemesh/core/error.h"

namespace tubemesh {

namespace {

constexpr const char* kStage = "hex";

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

/// Per branch and end, the boundary patch of the disk closing it: k for vessel end k - 1 of the
/// repaired surface (as report.json lists them), kInteriorPoint at a junction or a blind end.
std::vector<std::array<int, 2>> end_labels(const DecompositionResult& decomposition) {
  const auto& ends = decomposition.centerline.end_node_of_vessel_end;
  std::vector<int> patch_uses(ends.size(), 0);
  std::vector<std::array<int, 2>> label(decomposition.branches.size(), {kInteriorPoint, kInteriorPoint});
  for (std::size_t b = 0; b < label.size(); ++b)
    for (int e = 0; e < 2; ++e) {
      const Contour& contour = decomposition.branches[b].contours[e];
      if (contour.kind != ContourKind::vessel_end) continue;
      const auto end = std::find(ends.begin(), ends.end(), contour.node);
      ensure(end != ends.end(), kStage,
             describe_branch(decomposition.centerline, static_cast<int>(b)) + " ends at node " +
                 std::to_string(contour.node) + ", which closes no vessel end");
      label[b][e] = static_cast<int>(end - ends.begin()) + 1;
      ensure(++patch_uses[label[b][e] - 1] == 1, kStage,
             "vessel end " + std::to_string(label[b][e] - 1) + " closes more than one branch");
    }
  return label;
}

/// The O-grid core's rings are pulled this far from the shrunk surface ring onto the straight
/// lines between its key points (the block's corners, and at a junction the spine's ends), so
/// that the block's sides are nearly straight and its corners open to about a right angle.
constexpr double kStraighten = 0.5;

/// Transfinite (Coons) interpolation inside an X x Y grid from its boundary.
Vec3 coons(const std::function<Vec3(int, int)>& boundary, int X, int Y, int x, int y) {
  const double s = static_cast<double>(x) / X, t = static_cast<double>(y) / Y;
  return (1 - t) * boundary(x, 0) + t * boundary(x, Y) + (1 - s) * boundary(0, y) + s * boundary(X, y) -
         ((1 - s) * (1 - t) * boundary(0, 0) + s * (1 - t) * boundary(X, 0) + (1 - s) * t * boundary(0, Y) +
          s * t * boundary(X, Y));
}

/// The O-grid volume: under every surface quad the shell's hexes down to its ring's core, and
/// inside every ring's core a block of P x Q cells, swept along the branch.  At a bifurcation the
/// three branches' blocks meet on three sheets hinged on one spine of k cells (a side of every
/// block there) from one triple point of the contours through the junction's centre to the other:
/// each block is the two sheets of its contour's two segments, glued along the spine.
class BlockVolume {
 public:
  BlockVolume(InitialVolume& volume, const RefinedSurface& surface, const DecompositionResult& decomposition,
              int shell_layers)
      : shell_layers_(shell_layers),
        volume_(volume),
        surface_(surface),
        decomposition_(decomposition),
        builder_(volume),
        spines_(surface.parameterization.spine_intervals),
        half_spines_(surface.parameterization.half_spines),
        inner_pieces_(surface.parameterization.inner_pieces) {}

  void build(const std::vector<std::array<int, 2>>& end_label, const std::map<int, Vec3>& junction_centre) {
    const QuadResult& quad = surface_.quad;
    // Triple points: contour points on all three junction rings of their node.
    for (int b = 0; b < static_cast<int>(quad.grid.size()); ++b)
      for (int e = 0; e < 2; ++e) {
        const Contour& contour = decomposition_.branches[b].contours[e];
        if (contour.kind != ContourKind::junction) continue;
        const int V = surface_.parameterization.branches[b].v_intervals;
        const int U = static_cast<int>(quad.grid[b].size()) / V - 1;
        const auto row = quad.grid[b].begin() + (e == 0 ? 0 : static_cast<std::ptrdiff_t>(U) * V);
        for (int j = 0; j < V; ++j) ++uses_at_junction_[{contour.node, row[j]}];
        rings_at_junction_[contour.node].emplace_back(row, row + V);
      }
    for (int b = 0; b < static_cast<int>(quad.grid.size()); ++b) build_branch(b, end_label[b], junction_centre);
  }

 private:
  struct Block {
    int V = 0, P = 0, Q = 0, corner = 0;

    /// The ring index of boundary point (x, y), counter-clockwise from the first corner.
    [[nodiscard]] int ring_index(int x, int y) const {
      int k = 0;
      if (y == 0)
        k = x;
      else if (x == P)
        k = P + y;
      else if (y == Q)
        k = P + Q + (P - x);
      else
        k = 2 * P + Q + (Q - y);
      return (corner + k) % V;
    }
    /// (x, y) of ring index j on the boundary.
    [[nodiscard]] std::array<int, 2> boundary_point(int j) const {
      const int k = ((j - corner) % V + V) % V;
      if (k <= P) return {k, 0};
      if (k <= P + Q) return {P, k - P};
      if (k <= 2 * P + Q) return {P - (k - P - Q), Q};
      return {0, Q - (k - 2 * P - Q)};
    }
    [[nodiscard]] int at(int x, int y) const { return y * (P + 1) + x; }
  };

  /// The core point under surface point ring[j], shared by every ring through it: the ring shrunk
  /// about `centre` and pulled onto the chord between the key points on either side of j.
  int core_point(const std::vector<int>& ring, int j, const Vec3& centre, const std::vector<int>& keys, int label) {
    const auto [at, inserted] = core_.emplace(ring[j], -1);
    if (!inserted) return at->second;
    const int V = static_cast<int>(ring.size());
    const auto shrunk = [&](int k) { return Vec3(centre + kCoreScale * (volume_.cells.points[ring[k % V]] - centre)); };
    int before = keys.back() - V, after = keys.front() + V;  // the keys around j, unwrapped
    for (int key : keys) {
      if (key <= j) before = key;
      if (key >= j && after == keys.front() + V) after = key;
    }
    Vec3 position = shrunk(j);
    if (after > before) {
      const Vec3 chord = shrunk((before + V) % V) + (shrunk(after % V) - shrunk((before + V) % V)) *
                                                        (static_cast<double>(j - before) / (after - before));
      position = (1.0 - kStraighten) * position + kStraighten * chord;
    }
    const int point_label = volume_.cells.point_label[ring[j]] == kRimPoint ? label : kInteriorPoint;
    at->second = builder_.add_point(position, point_label);
    return at->second;
  }

  /// Point `layer` of the shell's layers from surface point p (0) to its core point (the last),
  /// evenly spaced between them.
  int shell_point(int p, int layer) {
    if (layer == 0) return p;
    const int core = core_.at(p);
    if (layer == shell_layers_) return core;
    const auto [at, inserted] = shell_.emplace(std::make_pair(p, layer), -1);
    if (inserted) {
      const double t = static_cast<double>(layer) / shell_layers_;
      const Vec3& from = volume_.cells.points[p];
      const Vec3 position = from + t * (volume_.cells.points[core] - from);
      at->second = builder_.add_point(position, volume_.cells.point_label[core]);
    }
    return at->second;
  }

  /// The spine from triple point `from` to `to` (the lower id first) at the junction at `node`,
  /// bending through the centre of the contours it separates: at a bifurcation the junction's
  /// centre, in a chain the three contours through both its ends.
  const std::vector<int>& spine(int node, int from, int to) {
    const auto [at, inserted] = spine_points_.emplace(std::make_pair(from, to), std::vector<int>{});
    if (!inserted) return at->second;
    std::set<int> around;
    for (const std::vector<int>& ring : rings_at_junction_.at(node))
      if (std::find(ring.begin(), ring.end(), from) != ring.end() &&
          std::find(ring.begin(), ring.end(), to) != ring.end())
        around.insert(ring.begin(), ring.end());
    const Vec3 centre = builder_.centroid({around.begin(), around.end()});
    const int k = spines_[node];
    const Vec3 a = volume_.cells.points[core_.at(from)], c = volume_.cells.points[core_.at(to)];
    const Vec3 control = 2.0 * centre - 0.5 * (a + c);  // the quadratic through the centre at its middle
    at->second.push_back(core_.at(from));
    for (int i = 1; i < k; ++i) {
      const double t = static_cast<double>(i) / k;
      at->second.push_back(
          builder_.add_point((1 - t) * (1 - t) * a + 2 * t * (1 - t) * control + t * t * c, kInteriorPoint));
    }
    at->second.push_back(core_.at(to));
    return at->second;
  }

  void build_branch(int b, std::array<int, 2> label, const std::map<int, Vec3>& junction_centre) {
    const QuadResult& quad = surface_.quad;
    const BranchParameterization& branch = surface_.parameterization.branches[b];
    const std::vector<int>& grid = quad.grid[b];
    Block block;
    block.V = branch.v_intervals;
    block.P = branch.block_side;
    block.Q = block.V / 2 - block.P;
    block.corner = branch.block_corner;
    const int U = static_cast<int>(grid.size()) / block.V - 1;
    const std::string where = describe_branch(decomposition_.centerline, b);
    ensure(block.V % 2 == 0 && block.P >= 1 && block.Q >= 1, kStage,
           where + ": an O-grid block of " + std::to_string(block.P) + " for " + std::to_string(block.V) + " around");
    const auto& contours = decomposition_.branches[b].contours;
    if (contours[0].kind == ContourKind::junction && contours[1].kind == ContourKind::junction &&
        contours[0].node == contours[1].node)
      throw NotMeshableError(kStage, where +
                                         " leaves and rejoins one junction with no ring between; the volume "
                                         "would have no core along it");
    std::vector<std::vector<int>> blocks(U + 1);
    for (int i = 0; i <= U; ++i) {
      const std::vector<int> ring(grid.begin() + static_cast<std::ptrdiff_t>(i) * block.V,
                                  grid.begin() + static_cast<std::ptrdiff_t>(i + 1) * block.V);
      const Contour* contour = i == 0 ? &contours[0] : i == U ? &contours[1] : nullptr;
      const bool junction = contour != nullptr && contour->kind == ContourKind::junction;
      const int ring_label = contour != nullptr ? label[i == 0 ? 0 : 1] : kInteriorPoint;
      const Vec3 centre = junction ? junction_centre.at(contour->node) : builder_.centroid(ring);
      std::vector<int> keys = block_keys(block);
      std::vector<int> triple;
      if (junction)
        for (int j = 0; j < block.V; ++j)
          if (uses_at_junction_.at({contour->node, ring[j]}) == 3) triple.push_back(j);
      keys.insert(keys.end(), triple.begin(), triple.end());
      std::sort(keys.begin(), keys.end());
      std::vector<int>& ids = blocks[i];
      ids = ring_core(block, ring, centre, keys, ring_label);
      if (junction)
        junction_block(block, ring, triple, contour->node, where, ids);
      else
        plain_block(block, ring_label, ids);
    }
    for (int i = 0; i < U; ++i) {
      for (int j = 0; j < block.V; ++j) {
        const int jn = (j + 1) % block.V;
        add_shell(
            {grid[i * block.V + j], grid[i * block.V + jn], grid[(i + 1) * block.V + jn], grid[(i + 1) * block.V + j]},
            b);
      }
      add_block_slab(block, blocks[i], blocks[i + 1], b);
    }
    for (int e = 0; e < 2; ++e)
      if (contours[e].kind == ContourKind::blind_cap) build_cap(b, e, block, blocks[e == 0 ? 0 : U]);
  }

  static std::vector<int> block_keys(const Block& block) {
    return {block.corner, (block.corner + block.P) % block.V, (block.corner + block.P + block.Q) % block.V,
            (block.corner + 2 * block.P + block.Q) % block.V};
  }

  /// A ring's block with only its boundary filled: the ring's core points (the inside is -1).
  std::vector<int> ring_core(const Block& block, const std::vector<int>& ring, const Vec3& centre,
                             const std::vector<int>& keys, int label) {
    std::vector<int> ids(static_cast<std::size_t>((block.P + 1) * (block.Q + 1)), -1);
    for (int j = 0; j < block.V; ++j) {
      const auto [x, y] = block.boundary_point(j);
      ids[block.at(x, y)] = core_point(ring, j, centre, keys, label);
    }
    return ids;
  }

  /// The shell's hexes under the outward surface quad q, down to its points' cores.
  void add_shell(const std::array<int, 4>& q, int branch) {
    const auto [a, b, c, d] = q;
    for (int layer = 0; layer < shell_layers_; ++layer) {
      const int a0 = shell_point(a, layer), b0 = shell_point(b, layer), c0 = shell_point(c, layer),
                d0 = shell_point(d, layer);
      const int a1 = shell_point(a, layer + 1), b1 = shell_point(b, layer + 1), c1 = shell_point(c, layer + 1),
                d1 = shell_point(d, layer + 1);
      volume_.cells.add_cell(hex_faces({a0, b0, b1, a1, d0, c0, c1, d1}), branch);
      ++volume_.shell_hexes;
    }
  }

  /// The block's hexes between two rings' blocks, `p` before `q` along the branch.
  void add_block_slab(const Block& block, const std::vector<int>& p, const std::vector<int>& q, int branch) {
    for (int y = 0; y < block.Q; ++y)
      for (int x = 0; x < block.P; ++x) {
        volume_.cells.add_cell(
            hex_faces({p[block.at(x, y)], p[block.at(x + 1, y)], p[block.at(x + 1, y + 1)], p[block.at(x, y + 1)],
                       q[block.at(x, y)], q[block.at(x + 1, y)], q[block.at(x + 1, y + 1)], q[block.at(x, y + 1)]}),
            branch);
        ++volume_.core_hexes;
      }
  }

  /// A blind end's cap: its rings like the branch's, each with its core and block, then under
  /// the central grid (the block's P x Q) a slab of shell layers down to the last ring's block.
  void build_cap(int b, int e, const Block& block, const std::vector<int>& contour_block) {
    const QuadResult& quad = surface_.quad;
    const auto cap = std::find_if(quad.caps.begin(), quad.caps.end(), [&](const CapGrid& c) { return c.branch == b; });
    const std::string where = "the cap of " + describe_branch(decomposition_.centerline, b);
    ensure(
        cap != quad.caps.end() && cap->n * cap->m == block.P * block.Q, kStage,
        where + ": no central grid of the O-grid block's " + std::to_string(block.P) + " x " + std::to_string(block.Q));
    const int V = block.V, rings = static_cast<int>(cap->rings.size()) - 1;
    const std::vector<int>& grid = quad.grid[b];
    const int U = static_cast<int>(grid.size()) / V - 1;
    std::map<int, int> cap_index;  // contour point -> its index k in the cap's rings
    for (int k = 0; k < V; ++k) cap_index[cap->rings[0][k]] = k;
    std::vector<int> k_of_j(V);  // branch ring index j -> cap index k
    for (int j = 0; j < V; ++j) {
      const auto found = cap_index.find(grid[(e == 0 ? 0 : U * V) + j]);
      ensure(found != cap_index.end(), kStage, where + " does not start on its branch's last ring");
      k_of_j[j] = found->second;
    }
    std::vector<std::vector<int>> blocks{contour_block};
    for (int r = 1; r <= rings; ++r) {
      std::vector<int> ring(V);
      for (int j = 0; j < V; ++j) ring[j] = cap->rings[r][k_of_j[j]];
      const Vec3 centre = builder_.centroid(ring);
      std::vector<int>& ids = blocks.emplace_back(ring_core(block, ring, centre, block_keys(block), kInteriorPoint));
      plain_block(block, kInteriorPoint, ids);
    }
    for (int r = 0; r < rings; ++r) {
      for (int k = 0; k < V; ++k) add_shell(quad.mesh.quads[cap->first_quad + r * V + k], b);
      // Toward the tip along the branch's direction at its second end, against it at its first.
      add_block_slab(block, e == 1 ? blocks[r] : blocks[r + 1], e == 1 ? blocks[r + 1] : blocks[r], b);
    }
    // The central grid's points by (a, b), from its quads, then onto the last block's (x, y).
    const int n = cap->n, m = cap->m, first = cap->first_quad + rings * V;
    const auto central = [&](int a, int c) {
      const auto& q = quad.mesh.quads[first + std::min(a, n - 1) + n * std::min(c, m - 1)];
      return q[a < n ? (c < m ? 0 : 3) : (c < m ? 1 : 2)];
    };
    std::map<int, int> j_of_point;
    for (int j = 0; j < V; ++j) j_of_point[cap->rings[rings][k_of_j[j]]] = j;
    const auto block_xy = [&](int a, int c) { return block.boundary_point(j_of_point.at(central(a, c))); };
    const auto origin = block_xy(0, 0), along_a = block_xy(n, 0), along_c = block_xy(0, m);
    const std::array<int, 2> step_a{(along_a[0] - origin[0]) / n, (along_a[1] - origin[1]) / n};
    const std::array<int, 2> step_c{(along_c[0] - origin[0]) / m, (along_c[1] - origin[1]) / m};
    ensure(std::abs(step_a[0]) + std::abs(step_a[1]) == 1 && std::abs(step_c[0]) + std::abs(step_c[1]) == 1, kStage,
           where + ": its central grid's corners are not the O-grid block's");
    const std::vector<int>& last = blocks.back();
    for (int c = 1; c < m; ++c)
      for (int a = 1; a < n; ++a)
        core_[central(a, c)] =
            last[block.at(origin[0] + a * step_a[0] + c * step_c[0], origin[1] + a * step_a[1] + c * step_c[1])];
    for (int q = first; q < first + n * m; ++q) add_shell(quad.mesh.quads[q], b);
  }

  /// A ring's own block: its inside interpolated from its boundary.
  void plain_block(const Block& block, int label, std::vector<int>& ids) {
    const auto boundary = [&](int x, int y) { return volume_.cells.points[ids[block.at(x, y)]]; };
    for (int y = 1; y < block.Q; ++y)
      for (int x = 1; x < block.P; ++x)
        ids[block.at(x, y)] = builder_.add_point(coons(boundary, block.P, block.Q, x, y), label);
  }

  /// The point of inner node `inner` of the junction at `node`: the junction's centre, moved by
  /// the core's scale of how far the triple points hanging on it lie from all of the junction's
  /// (one inner node: the centre itself).
  int inner_point(int node, int inner) {
    const auto [at, inserted] = inner_point_.emplace(inner, -1);
    if (!inserted) return at->second;
    std::set<int> around, all, own;
    for (const std::vector<int>& ring : rings_at_junction_.at(node)) {
      around.insert(ring.begin(), ring.end());
      for (int p : ring) {
        const auto hang = half_spines_.find(p);
        if (hang == half_spines_.end() || uses_at_junction_.at({node, p}) != 3) continue;
        all.insert(p);
        if (hang->second[0] == inner) own.insert(p);
      }
    }
    const Vec3 centre =
        builder_.centroid({around.begin(), around.end()}) +
        kCoreScale * (builder_.centroid({own.begin(), own.end()}) - builder_.centroid({all.begin(), all.end()}));
    at->second = builder_.add_point(centre, kInteriorPoint);
    return at->second;
  }

  /// The straight line of `length` intervals from point `from` to point `to`, its inner points
  /// made once (by the key) and shared: from's end first.
  std::vector<int> straight(std::map<std::pair<int, int>, std::vector<int>>& made, int from, int to, int length,
                            const std::string& where) {
    const bool forward = from < to;
    const auto [at, inserted] = made.emplace(std::minmax(from, to), std::vector<int>{});
    if (inserted) {
      const Vec3 a = volume_.cells.points[std::min(from, to)], b = volume_.cells.points[std::max(from, to)];
      at->second.push_back(std::min(from, to));
      for (int i = 1; i < length; ++i)
        at->second.push_back(builder_.add_point(a + (static_cast<double>(i) / length) * (b - a), kInteriorPoint));
      at->second.push_back(std::max(from, to));
    }
    if (static_cast<int>(at->second.size()) != length + 1)
      throw InternalError(kStage, where + ": a spine of " + std::to_string(length) + " intervals, of " +
                                      std::to_string(at->second.size() - 1) + " in another branch's block");
    std::vector<int> line = at->second;
    if (!forward) std::reverse(line.begin(), line.end());
    return line;
  }

  /// A junction ring's block where spines cross inside: every triple point's half-spine runs
  /// straight in from its side to the inner node it hangs on, inner nodes in the block are joined
  /// by their pieces, and every rectangle left between them is a sheet shared with the block
  /// across it, its points found by its corners.
  void inner_block(const Block& block, const std::vector<int>& ring, const std::vector<int>& triple, int node,
                   const std::string& where, std::vector<int>& ids) {
    const auto fail = [&](const std::string& problem) {
      throw InternalError(kStage, where + ": in its O-grid block of " + std::to_string(block.P) + " x " +
                                      std::to_string(block.Q) + " at the junction, " + problem);
    };
    std::map<int, std::array<int, 2>> at;  // inner node -> its (x, y) in the block
    for (int j : triple) {
      const auto hang = half_spines_.find(ring[j]);
      if (hang == half_spines_.end()) fail("triple point " + std::to_string(j) + " hangs on no inner node");
      const auto [inner, length] = hang->second;
      const auto [x, y] = block.boundary_point(j);
      const int dx = x == 0 ? 1 : x == block.P ? -1 : 0, dy = dx != 0 ? 0 : y == 0 ? 1 : y == block.Q ? -1 : 0;
      const int ex = x + length * dx, ey = y + length * dy;
      if ((dx == 0) == (dy == 0) || (dx != 0 && (y == 0 || y == block.Q)) || ex <= 0 || ex >= block.P || ey <= 0 ||
          ey >= block.Q)
        fail("the half-spine of " + std::to_string(length) + " from triple point " + std::to_string(j) +
             " does not end inside");
      const auto [known, fresh] = at.emplace(inner, std::array<int, 2>{ex, ey});
      if (!fresh && known->second != std::array<int, 2>{ex, ey}) fail("two half-spines miss their inner node");
      const std::vector<int> half =
          straight(half_spine_points_, inner_point(node, inner), core_.at(ring[j]), length, where);
      for (int i = 0; i <= length; ++i) ids[block.at(ex - i * dx, ey - i * dy)] = half[i];
    }
    for (const auto& [a, b, length] : inner_pieces_) {
      if (!at.contains(a) || !at.contains(b)) continue;
      const auto [ax, ay] = at.at(a);
      const auto [bx, by] = at.at(b);
      if ((ax != bx && ay != by) || std::abs(bx - ax) + std::abs(by - ay) != length)
        fail("the spine between two inner nodes is not a grid line of " + std::to_string(length));
      const std::vector<int> line = straight(piece_points_, inner_point(node, a), inner_point(node, b), length, where);
      const int sx = (bx > ax) - (bx < ax), sy = (by > ay) - (by < ay);
      for (int i = 0; i <= length; ++i) ids[block.at(ax + i * sx, ay + i * sy)] = line[i];
    }
    // The rectangles left: each found from one of its unset points, filled from its boundary.
    for (int y0 = 1; y0 < block.Q; ++y0)
      for (int x0 = 1; x0 < block.P; ++x0) {
        if (ids[block.at(x0, y0)] >= 0) continue;
        int x1 = x0, y1 = y0;
        while (x1 + 1 < block.P && ids[block.at(x1 + 1, y0)] < 0) ++x1;
        while (y1 + 1 < block.Q && ids[block.at(x0, y1 + 1)] < 0) ++y1;
        const int X0 = x0 - 1, Y0 = y0 - 1, X1 = x1 + 1, Y1 = y1 + 1;
        for (int y = Y0; y <= Y1; ++y)
          for (int x = X0; x <= X1; ++x)
            if ((ids[block.at(x, y)] < 0) != (x > X0 && x < X1 && y > Y0 && y < Y1))
              fail("a sheet between its spines is not a rectangle");
        // Its points by the corner with the lowest id and the lower of that corner's neighbours.
        std::array<std::array<int, 2>, 4> corner{{{X0, Y0}, {X1, Y0}, {X1, Y1}, {X0, Y1}}};
        const auto id_of = [&](const std::array<int, 2>& c) { return ids[block.at(c[0], c[1])]; };
        int o = 0;
        for (int c = 1; c < 4; ++c)
          if (id_of(corner[c]) < id_of(corner[o])) o = c;
        std::array<int, 2> first = corner[(o + 1) % 4], second = corner[(o + 3) % 4];
        if (id_of(second) < id_of(first)) std::swap(first, second);
        const std::array<int, 2> origin = corner[o];
        const auto boundary = [&](int x, int y) { return volume_.cells.points[ids[block.at(X0 + x, Y0 + y)]]; };
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) {
            const auto along = [&](const std::array<int, 2>& towards) {
              return towards[0] != origin[0] ? std::abs(x - origin[0]) : std::abs(y - origin[1]);
            };
            const auto [found, inserted] = region_points_.emplace(
                std::make_tuple(id_of(origin), id_of(first), id_of(second), along(first), along(second)), -1);
            if (inserted)
              found->second = builder_.add_point(coons(boundary, X1 - X0, Y1 - Y0, x - X0, y - Y0), kInteriorPoint);
            ids[block.at(x, y)] = found->second;
          }
      }
  }

  /// A junction ring's block: the spines across it, each between two triple points on opposite
  /// sides at one height, all along one direction; between the block's side and the first or last
  /// spine a sheet shared with the branch beyond, between two spines a band shared likewise.
  void junction_block(const Block& block, const std::vector<int>& ring, const std::vector<int>& triple, int node,
                      const std::string& where, std::vector<int>& ids) {
    const auto fail = [&](const std::string& problem) {
      std::string points;
      for (int j : triple) points += (points.empty() ? "" : ", ") + std::to_string(j);
      throw InternalError(kStage, where + ": its junction contour's triple points (ring points " + points + ") " +
                                      problem + ", in its O-grid block of " + std::to_string(block.P) + " x " +
                                      std::to_string(block.Q) + " for spines of " + std::to_string(spines_[node]));
    };
    if (std::any_of(triple.begin(), triple.end(), [&](int j) { return half_spines_.contains(ring[j]); })) {
      inner_block(block, ring, triple, node, where, ids);
      return;
    }
    if (triple.empty() || triple.size() % 2 != 0) fail("are not in pairs");
    // Along the spines: x when they join the sides x = 0 and x = P, else y.
    const auto [x0, y0] = block.boundary_point(triple[0]);
    const bool along_x = x0 == 0 || x0 == block.P;
    const int length = along_x ? block.P : block.Q, height = along_x ? block.Q : block.P;
    if (spines_[node] != length) fail("do not span the block");
    std::map<int, std::array<int, 2>> level;  // height -> the triple points at along = 0 and = length
    for (int j : triple) {
      const auto [x, y] = block.boundary_point(j);
      const int along = along_x ? x : y, across = along_x ? y : x;
      if ((along != 0 && along != length) || across <= 0 || across >= height) fail("do not sit on two opposite sides");
      auto& pair = level.try_emplace(across, std::array<int, 2>{-1, -1}).first->second;
      if (pair[along == 0 ? 0 : 1] >= 0) fail("are not one on each side at every height");
      pair[along == 0 ? 0 : 1] = ring[j];
    }
    const auto cell = [&](int along, int across) {
      return along_x ? block.at(along, across) : block.at(across, along);
    };
    // Each spine from its lower triple point: canonical(spine, along) is its index there.
    std::vector<int> heights, spine_key;
    for (const auto& [across, pair] : level) {
      if (pair[0] < 0 || pair[1] < 0) fail("are not one on each side at every height");
      const std::vector<int>& line = spine(node, std::min(pair[0], pair[1]), std::max(pair[0], pair[1]));
      for (int along = 0; along <= length; ++along)
        ids[cell(along, across)] = line[pair[0] < pair[1] ? along : length - along];
      heights.push_back(across);
      spine_key.push_back(std::min(pair[0], pair[1]));
    }
    const auto canonical = [&](std::size_t s, int along) {
      return level.at(heights[s])[0] == spine_key[s] ? along : length - along;
    };
    // Region r lies between heights r - 1 and r (the block's sides are -1 and the last).
    for (std::size_t r = 0; r <= heights.size(); ++r) {
      const int first = r == 0 ? 0 : heights[r - 1], last = r == heights.size() ? height : heights[r];
      std::tuple<int, int, int> sheet;  // a hinged sheet by its corners on the block's side, a band by its spines
      std::size_t reference = 0;        // the spine its points are counted along and from
      if (r == 0 || r == heights.size()) {
        const int side = r == 0 ? 0 : height;
        const auto corners = std::minmax(ring[block.ring_index(along_x ? 0 : side, along_x ? side : 0)],
                                         ring[block.ring_index(along_x ? length : side, along_x ? side : length)]);
        sheet = {corners.first, corners.second, 0};
        reference = r == 0 ? 0 : heights.size() - 1;
      } else {
        sheet = {std::min(spine_key[r - 1], spine_key[r]), std::max(spine_key[r - 1], spine_key[r]), 1};
        reference = spine_key[r - 1] < spine_key[r] ? r - 1 : r;
      }
      const auto boundary = [&](int along, int across) {
        return volume_.cells.points[ids[cell(along, first + across)]];
      };
      for (int across = first + 1; across < last; ++across)
        for (int along = 1; along < length; ++along) {
          // Hinged sheets count their rows from the block's side, bands from their reference spine.
          const int from = r == 0                ? across
                           : r == heights.size() ? height - across
                                                 : std::abs(across - heights[reference]);
          const auto [at, inserted] =
              sheet_points_.emplace(std::make_tuple(std::get<0>(sheet), std::get<1>(sheet), std::get<2>(sheet),
                                                    canonical(reference, along), from),
                                    -1);
          if (inserted)
            at->second =
                builder_.add_point(coons(boundary, length, last - first, along, across - first), kInteriorPoint);
          ids[cell(along, across)] = at->second;
        }
    }
  }

  int shell_layers_;
  InitialVolume& volume_;
  const RefinedSurface& surface_;
  const DecompositionResult& decomposition_;
  VolumeBuilder builder_;
  std::map<std::pair<int, int>, int> shell_;  // (surface point, layer) -> point between it and its core
  const std::vector<int>& spines_;
  std::map<int, int> core_;                                            // surface point -> its core point
  std::map<std::pair<int, int>, int> uses_at_junction_;                // (node, contour point) -> rings through it
  std::map<int, std::vector<std::vector<int>>> rings_at_junction_;     // node -> its contours' surface points
  std::map<std::pair<int, int>, std::vector<int>> spine_points_;       // its triple points -> spine, from the first
  const std::map<int, std::array<int, 2>>& half_spines_;               // triple point -> (inner node, intervals)
  const std::vector<std::array<int, 3>>& inner_pieces_;                // (inner node, inner node, intervals)
  std::map<int, int> inner_point_;                                     // inner node -> its point
  std::map<std::pair<int, int>, std::vector<int>> half_spine_points_;  // (its two ends) -> points
  std::map<std::pair<int, int>, std::vector<int>> piece_points_;       // (its two ends) -> points
  std::map<std::tuple<int, int, int, int, int>, int> region_points_;   // (corners, along each) -> point
  std::map<std::tuple<int, int, int, int, int>, int> sheet_points_;    // (sheet, along, from side) -> point
};

}  // namespace

InitialVolume initial_volume(const RefinedSurface& surface, const DecompositionResult& decomposition,
                             int shell_layers) {
  ensure(shell_layers >= 1, kStage, "an O-grid shell of " + std::to_string(shell_layers) + " layers");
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
  volume.end_patches = static_cast<int>(decomposition.centerline.end_node_of_vessel_end.size());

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
  const std::vector<std::array<int, 2>> end_label = end_labels(decomposition);
  const auto& branches = parameterization.branches;
  if (std::all_of(branches.begin(), branches.end(), [](const auto& branch) { return branch.block_side > 0; })) {
    std::map<int, Vec3> junction_centre;
    for (const auto& [node, points] : junction_points)
      junction_centre[node] = builder.centroid({points.begin(), points.end()});
    BlockVolume(volume, surface, decomposition, shell_layers).build(end_label, junction_centre);
    return volume;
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
      const int label = contour != nullptr ? end_label[b][i == 0 ? 0 : 1] : kInteriorPoint;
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
