// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/synth/implicit_surface.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/facets_in_complex_3_to_triangle_mesh.h>
#include <CGAL/make_mesh_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "tubemesh/core/error.h"

namespace tubemesh::synth::detail {

namespace {

constexpr double kBlend = 0.3;      // smooth-min k as a fraction of the smaller radius
constexpr double kExtension = 1.5;  // end branches continue this many radii past the cut

// Polynomial smooth min (Quilez): C1, equals min(a, b) once |a - b| >= k.
double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - 0.25 * h * h * k;
}

Vec3 any_perpendicular(const Vec3& t) {
  const Vec3 helper = std::abs(t.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return t.cross(helper).normalized();
}

}  // namespace

TubeField::TubeField(const TubeTree& tree) {
  min_radius_ = std::numeric_limits<double>::infinity();
  std::map<int, std::vector<Segment>> groups;
  for (const TubeBranch& branch : tree.branches) {
    if (!branch.in_surface) continue;
    std::vector<Segment> own;
    std::vector<Segment>& segments = branch.surface_group >= 0 ? groups[branch.surface_group] : own;
    const std::size_t n = branch.points.size();
    for (std::size_t i = 0; i + 1 < n; ++i)
      segments.push_back({branch.points[i], branch.points[i + 1], branch.radii[i], branch.radii[i + 1]});
    // The extension keeps the rounded tip beyond the cut, so the wall at the cut is cylindrical.
    for (int key : {branch.to, branch.from}) {
      if (tree.key_nodes[static_cast<std::size_t>(key)].type != NodeType::vessel_end) continue;
      const Vec3 end = key == branch.to ? branch.points.back() : branch.points.front();
      const double r = key == branch.to ? branch.radii.back() : branch.radii.front();
      segments.push_back({end, end + kExtension * r * end_tangent(branch, key), r, r});
    }
    for (double r : branch.radii) min_radius_ = std::min(min_radius_, r);
    if (branch.surface_group < 0) add_shape(std::move(own));
  }
  for (auto& [group, segments] : groups) add_shape(std::move(segments));
  for (const Sphere& sphere : tree.spheres) {
    add_shape({{sphere.centre, sphere.centre, sphere.radius, sphere.radius}});
    min_radius_ = std::min(min_radius_, sphere.radius);
  }
  ensure(!shapes_.empty(), "example", "tube tree without surface shapes");
  build_grid();
  for (const TubeBranch& branch : tree.branches)
    if (branch.in_surface) add_seeds(branch);
}

void TubeField::add_shape(std::vector<Segment> segments) {
  Shape shape;
  shape.segments = std::move(segments);
  constexpr std::size_t kChunk = 6;
  for (std::size_t begin = 0; begin < shape.segments.size(); begin += kChunk) {
    Chunk chunk{Vec3::Zero(), 0.0, begin, std::min(begin + kChunk, shape.segments.size())};
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) chunk.centre += shape.segments[i].a + shape.segments[i].b;
    chunk.centre /= 2.0 * static_cast<double>(chunk.end - chunk.begin);
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) {
      const Segment& g = shape.segments[i];
      chunk.reach = std::max({chunk.reach, (g.a - chunk.centre).norm() + g.ra, (g.b - chunk.centre).norm() + g.rb});
    }
    const Vec3 reach = Vec3::Constant(chunk.reach);
    if (shapes_.empty() && shape.chunks.empty()) bounds_ = {chunk.centre - reach, chunk.centre + reach};
    bounds_.min = bounds_.min.cwiseMin(chunk.centre - reach);
    bounds_.max = bounds_.max.cwiseMax(chunk.centre + reach);
    shape.chunks.push_back(chunk);
  }
  shapes_.push_back(std::move(shape));
}

void TubeField::build_grid() {
  // A chunk whose value exceeds the margin cannot change the sign of the blend nor the blend
  // itself near the surface, so a cell lists only chunks within reach + margin of it.
  double max_radius = 0.0;
  for (const Shape& shape : shapes_)
    for (const Segment& g : shape.segments) max_radius = std::max({max_radius, g.ra, g.rb});
  const double margin = (1.0 + kBlend) * max_radius;
  bounds_.min -= Vec3::Constant(margin);
  bounds_.max += Vec3::Constant(margin);
  const Vec3 extent = bounds_.max - bounds_.min;
  // About 2^18 cells whatever the tree's size.
  cell_size_ = std::max(std::cbrt(extent.prod() / 262144.0), 1e-3 * extent.maxCoeff());
  grid_origin_ = bounds_.min;
  for (int a = 0; a < 3; ++a)
    grid_dims_[static_cast<std::size_t>(a)] = std::max(1, static_cast<int>(std::ceil(extent[a] / cell_size_)));
  const std::size_t cells = static_cast<std::size_t>(grid_dims_[0]) * grid_dims_[1] * grid_dims_[2];
  std::vector<std::vector<ChunkRef>> lists(cells);
  for (int s = 0; s < static_cast<int>(shapes_.size()); ++s) {
    for (int c = 0; c < static_cast<int>(shapes_[static_cast<std::size_t>(s)].chunks.size()); ++c) {
      const Chunk& chunk = shapes_[static_cast<std::size_t>(s)].chunks[static_cast<std::size_t>(c)];
      const double r = chunk.reach + margin;
      std::array<int, 3> lo{}, hi{};
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::clamp(static_cast<int>(std::floor((chunk.centre[a] - r - grid_origin_[a]) / cell_size_)), 0,
                           grid_dims_[a] - 1);
        hi[a] = std::clamp(static_cast<int>(std::floor((chunk.centre[a] + r - grid_origin_[a]) / cell_size_)), 0,
                           grid_dims_[a] - 1);
      }
      for (int i = lo[0]; i <= hi[0]; ++i)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int k = lo[2]; k <= hi[2]; ++k) {
            const Vec3 cell_min = grid_origin_ + cell_size_ * Vec3(i, j, k);
            const Vec3 nearest = chunk.centre.cwiseMax(cell_min).cwiseMin(cell_min + Vec3::Constant(cell_size_));
            if ((nearest - chunk.centre).norm() > r) continue;
            lists[(static_cast<std::size_t>(i) * grid_dims_[1] + j) * grid_dims_[2] + k].push_back({s, c});
          }
    }
  }
  cell_start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < cells; ++i) {
    cell_start_[i + 1] = cell_start_[i] + static_cast<int>(lists[i].size());
    cell_chunks_.insert(cell_chunks_.end(), lists[i].begin(), lists[i].end());
  }
}

void TubeField::add_seeds(const TubeBranch& branch) {
  // Mesh_3's default seeds are random rays from the bounding-sphere centre, which miss thin
  // branches of a large tree.  One ray every ~r/2 along each branch, turned by the golden angle
  // from ray to ray: never four seeds on one circle, which would be degenerate (coplanar)
  // tetrahedra and send Mesh_3 into exact arithmetic.
  constexpr double kGoldenAngle = 2.399963229728653;
  const std::size_t n = branch.points.size();
  double walked = 0.0;
  int count = 0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    walked += (branch.points[i] - branch.points[i - 1]).norm();
    if (walked < 0.5 * branch.radii[i]) continue;
    walked = 0.0;
    const Vec3 t = (branch.points[i + 1] - branch.points[i - 1]).normalized();
    const Vec3 u = any_perpendicular(t);
    const double angle = kGoldenAngle * count++;
    const Vec3 direction = std::cos(angle) * u + std::sin(angle) * t.cross(u);
    const Vec3 outside = branch.points[i] + 3.0 * branch.radii[i] * direction;
    if (sample(outside).value > 0.0) seeds_.emplace_back(branch.points[i], outside);
  }
}

TubeField::Sample TubeField::shape_sample(const Shape& shape, const ChunkRef* begin, const ChunkRef* end,
                                          const Vec3& p) const {
  Sample best{std::numeric_limits<double>::infinity(), 0.0};
  auto visit = [&](int c) {
    const Chunk& chunk = shape.chunks[static_cast<std::size_t>(c)];
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) {
      const Segment& g = shape.segments[i];
      const Vec3 ab = g.b - g.a;
      const double length2 = ab.squaredNorm();
      const double t = length2 > 0.0 ? std::clamp((p - g.a).dot(ab) / length2, 0.0, 1.0) : 0.0;
      const double radius = g.ra + t * (g.rb - g.ra);
      const double value = (p - (g.a + t * ab)).norm() - radius;
      if (value < best.value) best = {value, radius};
    }
  };
  // Chunks in increasing lower bound until the bound passes the best value; a cell listing more
  // chunks of one shape than fit the buffer (never seen) has the rest visited unconditionally.
  std::array<std::pair<double, int>, 32> order{};
  std::size_t count = 0;
  const ChunkRef* ref = begin;
  for (; ref != end && count < order.size(); ++ref) {
    const Chunk& chunk = shape.chunks[static_cast<std::size_t>(ref->chunk)];
    order[count++] = {(p - chunk.centre).norm() - chunk.reach, ref->chunk};
  }
  for (; ref != end; ++ref) visit(ref->chunk);
  std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count));
  for (std::size_t c = 0; c < count && order[c].first < best.value; ++c) visit(order[c].second);
  return best;
}

TubeField::Sample TubeField::sample(const Vec3& p) const {
  std::array<int, 3> cell{};
  for (int a = 0; a < 3; ++a) {
    const double x = std::floor((p[a] - grid_origin_[a]) / cell_size_);
    if (!(x >= 0.0 && x < grid_dims_[a])) return {1.0, min_radius_};  // outside the grid: outside
    cell[static_cast<std::size_t>(a)] = static_cast<int>(x);
  }
  const std::size_t index = (static_cast<std::size_t>(cell[0]) * grid_dims_[1] + cell[1]) * grid_dims_[2] + cell[2];
  const ChunkRef* refs = cell_chunks_.data();
  const int end = cell_start_[index + 1];
  Sample blended{1.0, min_radius_};  // no chunk near: far outside, only the sign matters
  bool first = true;
  for (int i = cell_start_[index]; i < end;) {
    int j = i;
    while (j < end && refs[j].shape == refs[i].shape) ++j;
    const Sample s = shape_sample(shapes_[static_cast<std::size_t>(refs[i].shape)], refs + i, refs + j, p);
    i = j;
    if (first) {
      blended = s;
      first = false;
      continue;
    }
    const double k = kBlend * std::min(blended.radius, s.radius);
    const double nearest_radius = s.value < blended.value ? s.radius : blended.radius;
    blended = {smooth_min(blended.value, s.value, k), nearest_radius};
  }
  return blended;
}

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using BaseDomain = CGAL::Labeled_mesh_domain_3<Kernel>;

Vec3 to_vec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}
Point to_point(const Vec3& p) {
  return {p.x(), p.y(), p.z()};
}

// A labeled implicit domain with two of its functors replaced; Mesh_3 calls the *_object()
// functions on the static domain type, so shadowing them in a derived class suffices.
//  - initial points from the field's per-branch seeds (the default random rays miss thin branches);
//  - surface intersections by Illinois regula falsi on the field value, ~6 evaluations where the
//    default bisection on labels needs ~25, and more accurate.
class TubeDomain : public BaseDomain {
 public:
  TubeDomain(const TubeField& field, const Kernel::Sphere_3& sphere)
      : BaseDomain([&field](const Point& p) { return field.sample(to_vec(p)).value < 0.0 ? 1 : 0; }, sphere),
        field_(&field),
        tolerance_(1e-6 * field.min_radius()) {}

  struct Construct_initial_points {
    const TubeDomain* domain;
    template <class OutputIterator>
    OutputIterator operator()(OutputIterator out, int /*count*/ = 0) const {
      const auto intersection = domain->construct_intersection_object();
      for (const auto& [inside, outside] : domain->field_->seeds()) {
        const auto hit = intersection(Kernel::Segment_3(to_point(inside), to_point(outside)));
        if (std::get<2>(hit) == 2) *out++ = std::make_pair(std::get<0>(hit), std::get<1>(hit));
      }
      return out;
    }
  };
  [[nodiscard]] Construct_initial_points construct_initial_points_object() const { return {this}; }

  struct Construct_intersection {
    const TubeDomain* domain;
    Intersection operator()(const Kernel::Segment_3& s) const {
      return domain->crossing(to_vec(s.source()), to_vec(s.target()));
    }
    template <class Query>  // rays and lines: clipped to the domain's box first
    Intersection operator()(const Query& query) const {
      const auto clipped = CGAL::intersection(query, Kernel::Iso_cuboid_3(domain->bbox()));
      if (!clipped) return Intersection();
      if (const auto* segment = boost::get<Kernel::Segment_3>(&*clipped)) return (*this)(*segment);
      return Intersection();
    }
  };
  [[nodiscard]] Construct_intersection construct_intersection_object() const { return {this}; }

 private:
  [[nodiscard]] Intersection crossing(const Vec3& a, const Vec3& b) const {
    double t0 = 0.0, t1 = 1.0;
    double f0 = field_->sample(a).value, f1 = field_->sample(b).value;
    if ((f0 < 0.0) == (f1 < 0.0)) return Intersection();
    const double length = (b - a).norm();
    double t = 0.5;
    int last_side = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      t = (t0 * f1 - t1 * f0) / (f1 - f0);
      const double f = field_->sample(a + t * (b - a)).value;
      if (std::abs(f) < tolerance_ || (t1 - t0) * length < tolerance_) break;
      // Illinois: halve the stale end's value so the bracket shrinks from both sides.
      if ((f < 0.0) == (f1 < 0.0)) {
        t1 = t;
        f1 = f;
        if (last_side == 1) f0 *= 0.5;
        last_side = 1;
      } else {
        t0 = t;
        f0 = f;
        if (last_side == -1) f1 *= 0.5;
        last_side = -1;
      }
    }
    return Intersection(to_point(a + t * (b - a)), index_from_surface_patch_index(make_surface_index(0, 1)), 2);
  }

  const TubeField* field_;
  double tolerance_;
};

using Triangulation = CGAL::Mesh_triangulation_3<TubeDomain, CGAL::Default, CGAL::Sequential_tag>::type;
using Complex = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;

// Mesh_3 sizing field: a multiple of the radius of the nearest tube.
struct RadiusField {
  const TubeField* field;
  double factor;
  double operator()(const Point& p, int /*dimension*/, const TubeDomain::Index& /*index*/) const {
    return factor * field->sample(to_vec(p)).radius;
  }
};

TriangleMesh to_triangle_mesh(const CGAL::Surface_mesh<Point>& surface) {
  TriangleMesh mesh;
  mesh.points.reserve(surface.number_of_vertices());
  for (auto v : surface.vertices()) mesh.points.push_back(to_vec(surface.point(v)));
  for (auto f : surface.faces()) {
    std::array<int, 3> triangle{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) triangle[k++] = static_cast<int>(v);
    mesh.triangles.push_back(triangle);
  }
  return mesh;
}

}  // namespace

TriangleMesh mesh_implicit_surface(const TubeField& field, double density) {
  const BoundingBox& box = field.bounds();
  const Vec3 centre = 0.5 * (box.min + box.max);
  const double radius = 0.5 * box.diagonal() * 1.05;
  const TubeDomain domain(field, Kernel::Sphere_3(to_point(centre), radius * radius));

  // Measured on the cylinder: a Delaunay-ball radius bound of 0.23 r gives a mean edge of ~0.3 r.
  const double size_factor = 0.23 / density;
  Criteria::Facet_criteria facets(25.0, RadiusField{&field, size_factor}, RadiusField{&field, 0.02},
                                  CGAL::FACET_VERTICES_ON_SURFACE);
  Criteria::Cell_criteria cells(0.0, 0.0);  // only the surface is wanted: no volume refinement
  const Criteria criteria(facets, cells);
  const auto complex = CGAL::make_mesh_3<Complex>(domain, criteria, CGAL::parameters::no_perturb(),
                                                  CGAL::parameters::no_exude(), CGAL::parameters::manifold());
  CGAL::Surface_mesh<Point> surface;
  CGAL::facets_in_complex_3_to_triangle_mesh(complex, surface);
  ensure(surface.number_of_faces() > 0, "example", "Mesh_3 produced no surface facets");
  return to_triangle_mesh(surface);
}

}  // namespace tubemesh::synth::detail
