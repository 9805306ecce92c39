// SPDX-License-Identifier: GPL-3.0-or-later
// Measurement program, not part of the library: the skeleton by mesh contraction of
// Au, Tai, Chu, Cohen-Or, Lee, "Skeleton extraction by mesh contraction", SIGGRAPH 2008, next to
// CGAL 5.5's mean-curvature-flow skeleton (Tagliasacchi et al. 2012) on the same closed surface.
// Prints per file the raw graph's counts (nodes, degree-1 ends, junctions, loops) and the times.
//
// Run: build/bench/tubemesh_au2008 [--sl X] [--units face|file] [--max-iterations N]
//        [--solver ldlt|cholmod] [--no-mcf] [--no-au] [--repeat N] [--dump DIR]
//        [--area-guard] [--degenerate EPS] FILE...
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/extract_mean_curvature_flow_skeleton.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <queue>
#include <sstream>
#include <string>
#include <vector>

#include "tubemesh/core/error.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/repair/repair.h"
#include "tubemesh/synth/examples.h"

namespace {

using tubemesh::Vec3;
using Triangle = std::array<int, 3>;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Options {
  double sl = 3.0;           // Au et al. 2008 give s_L = 2.0; 3.0 converges within 20 iterations here
  double wl0_factor = 1e-3;  // W_L0 = 1e-3 sqrt(mean face area)
  double wh0 = 1.0;
  double volume_ratio_stop = 1e-6;
  int max_iterations = 20;
  bool face_units = true;  // lengths in units of sqrt(mean face area): scale-free W_L0
  bool cholmod = false;
  bool mcf = true;
  bool au = true;
  int repeat = 1;
  bool area_guard = false;     // stop, keeping the last iterate, when the total area grows (blow-up)
  double degenerate = 1e-4;    // zero a face's cotangents when |e1 x e2| < this x sum of squared edges
  std::filesystem::path dump;  // when set: <stem>.au.obj (skeleton lines, vessel ends as comments)
};

struct ClosedMesh {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};

/// The repaired surface with every open end closed by a fan to its centre, as centerline.cpp does.
ClosedMesh closed_surface(const tubemesh::RepairResult& surface) {
  ClosedMesh mesh{surface.mesh.points, surface.mesh.triangles};
  for (const tubemesh::VesselEnd& end : surface.ends) {
    if (end.kind != tubemesh::VesselEnd::Kind::open) continue;
    const int centre = static_cast<int>(mesh.points.size());
    mesh.points.push_back(end.centre);
    for (std::size_t i = 0; i < end.rim.size(); ++i)
      mesh.triangles.push_back({end.rim[(i + 1) % end.rim.size()], end.rim[i], centre});
  }
  return mesh;
}

double face_area(const std::vector<Vec3>& p, const Triangle& t) {
  return 0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm();
}

double signed_volume(const std::vector<Vec3>& p, const std::vector<Triangle>& triangles) {
  double v = 0.0;
  for (const Triangle& t : triangles) v += p[t[0]].dot(p[t[1]].cross(p[t[2]]));
  return v / 6.0;
}

std::vector<double> one_ring_areas(const std::vector<Vec3>& p, const std::vector<Triangle>& triangles) {
  std::vector<double> area(p.size(), 0.0);
  for (const Triangle& t : triangles) {
    const double a = face_area(p, t);
    for (int v : t) area[v] += a;
  }
  return area;
}

// ---------------------------------------------------------------------------------------------
// Geometry contraction, Au et al. 2008 §3.

struct ContractionResult {
  std::vector<Vec3> points;
  int iterations = 0;
  bool converged = false;
  bool blew_up = false;  // the area grew: stopped and kept the previous iterate
  double volume_ratio = 1.0;
  double area_ratio = 1.0;
  int max_degenerate_faces = 0;  // faces whose cotangents were zeroed, worst iteration
  int max_clamped_cotangents = 0;
  int clamped_attraction = 0;  // vertices whose W_H hit its cap, last iteration
  double seconds = 0.0;
};

constexpr double kMaxCotangent = 1e5;   // |cot| clamp (an angle of about 0.0006 degrees)
constexpr double kMaxAreaRatio = 1e12;  // A0_i / At_i clamp: W_H <= 1e6 W_H0

/// Cotangent Laplacian of Au et al. eq. 1: L_ij = cot a_ij + cot b_ij, L_ii = -sum_j L_ij.
Eigen::SparseMatrix<double> cotangent_laplacian(const std::vector<Vec3>& p, const std::vector<Triangle>& triangles,
                                                double degenerate_below, int& degenerate, int& clamped) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(triangles.size() * 12);
  degenerate = 0;
  clamped = 0;
  for (const Triangle& t : triangles) {
    const double cross = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm();
    double squared = 0.0;
    for (int k = 0; k < 3; ++k) squared += (p[t[(k + 1) % 3]] - p[t[k]]).squaredNorm();
    if (!(cross > degenerate_below * squared)) {
      ++degenerate;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      double cot = (p[b] - p[a]).dot(p[c] - p[a]) / cross;  // angle at a, opposite edge (b, c)
      if (std::abs(cot) > kMaxCotangent) {
        cot = std::copysign(kMaxCotangent, cot);
        ++clamped;
      }
      entries.emplace_back(b, c, cot);
      entries.emplace_back(c, b, cot);
      entries.emplace_back(b, b, -cot);
      entries.emplace_back(c, c, -cot);
    }
  }
  const int n = static_cast<int>(p.size());
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  return laplacian;
}

template <typename Solver>
bool solve_normal_equations(const Eigen::SparseMatrix<double>& system, const Eigen::MatrixXd& rhs,
                            Eigen::MatrixXd& solution) {
  Solver solver;
  solver.compute(system);
  if (solver.info() != Eigen::Success) return false;
  solution = solver.solve(rhs);
  return solver.info() == Eigen::Success && solution.allFinite();
}

/// Iterates [W_L L; W_H] V' = [0; W_H V] in least squares, i.e. (W_L^2 L^T L + W_H^2) V' = W_H^2 V.
ContractionResult contract(const ClosedMesh& mesh, const Options& options) {
  const auto start = Clock::now();
  ContractionResult result;
  const int n = static_cast<int>(mesh.points.size());
  const auto& triangles = mesh.triangles;
  double total_area = 0.0;
  for (const Triangle& t : triangles) total_area += face_area(mesh.points, t);
  const double mean_area = total_area / static_cast<double>(triangles.size());
  // In face units every length is divided by sqrt(mean face area); the paper's W_L0 is then 1e-3.
  const double unit = options.face_units ? std::sqrt(mean_area) : 1.0;
  std::vector<Vec3> p(mesh.points);
  for (Vec3& x : p) x /= unit;
  const double area0 = total_area / (unit * unit);
  const double volume0 = std::abs(signed_volume(p, triangles));
  const std::vector<double> ring0 = one_ring_areas(p, triangles);
  double wl = options.wl0_factor * std::sqrt(area0 / static_cast<double>(triangles.size()));
  Eigen::VectorXd wh = Eigen::VectorXd::Constant(n, options.wh0);
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    int degenerate = 0, clamped = 0;
    const Eigen::SparseMatrix<double> laplacian =
        cotangent_laplacian(p, triangles, options.degenerate, degenerate, clamped);
    result.max_degenerate_faces = std::max(result.max_degenerate_faces, degenerate);
    result.max_clamped_cotangents = std::max(result.max_clamped_cotangents, clamped);
    Eigen::SparseMatrix<double> system = (wl * wl) * (Eigen::SparseMatrix<double>(laplacian.transpose()) * laplacian);
    Eigen::MatrixXd rhs(n, 3);
    for (int i = 0; i < n; ++i) {
      system.coeffRef(i, i) += wh[i] * wh[i];
      rhs.row(i) = wh[i] * wh[i] * p[i].transpose();
    }
    Eigen::MatrixXd solution;
    const bool solved =
        options.cholmod
            ? solve_normal_equations<Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>>>(system, rhs, solution)
            : solve_normal_equations<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>>(system, rhs, solution);
    if (!solved) {
      std::cerr << "au2008: contraction: factorization failed at iteration " << iteration << "; keeping iteration "
                << iteration - 1 << "\n";
      break;
    }
    std::vector<Vec3> next(n);
    for (int i = 0; i < n; ++i) next[i] = solution.row(i).transpose();
    double area = 0.0;
    for (const Triangle& t : triangles) area += face_area(next, t);
    if (options.area_guard && area / area0 > result.area_ratio) {
      result.blew_up = true;
      if (std::getenv("AU2008_VERBOSE"))
        std::fprintf(stderr, "  it %2d  area grew to %.3g: stop, keep iteration %d\n", iteration, area / area0,
                     iteration - 1);
      break;
    }
    p = std::move(next);
    result.iterations = iteration;
    result.volume_ratio = std::abs(signed_volume(p, triangles)) / volume0;
    result.area_ratio = area / area0;
    if (std::getenv("AU2008_VERBOSE"))
      std::fprintf(stderr, "  it %2d  W_L=%.3g  max W_H=%.3g  degenerate=%d clamped=%d  volume=%.3g area=%.3g\n",
                   iteration, wl, wh.maxCoeff(), degenerate, clamped, result.volume_ratio, result.area_ratio);
    if (result.volume_ratio < options.volume_ratio_stop) {
      result.converged = true;
      break;
    }
    wl *= options.sl;
    const std::vector<double> ring = one_ring_areas(p, triangles);
    result.clamped_attraction = 0;
    for (int i = 0; i < n; ++i) {
      double ratio = ring[i] > 0.0 ? ring0[i] / ring[i] : kMaxAreaRatio;
      if (ratio > kMaxAreaRatio) {
        ratio = kMaxAreaRatio;
        ++result.clamped_attraction;
      }
      wh[i] = options.wh0 * std::sqrt(ratio);
    }
  }
  for (Vec3& x : p) x *= unit;
  result.points = std::move(p);
  result.seconds = seconds_since(start);
  return result;
}

// ---------------------------------------------------------------------------------------------
// Connectivity surgery, Au et al. 2008 §4.1: half-edge collapses i -> j (i merges into j, which
// keeps its position) by the lowest F = w_a F_a + w_b F_b until no triangle remains.
//   F_a(i, j) = p_j^T (Q_i + Q_j) p_j,  Q_i = sum over edges (i, k) of K_ik^T K_ik (distance to
//   the edge's line), accumulated on collapse;  F_b(i, j) = |p_i - p_j| sum_k |p_i - p_k|.
// Only edges of at least one triangle are collapsed; an edge without one is a skeleton edge.

using Quadric = Eigen::Matrix4d;

struct Skeleton {
  std::vector<Vec3> nodes;
  std::vector<std::array<int, 2>> edges;
  std::vector<std::vector<int>> vertices;  // input vertices collapsed into each node
  double seconds = 0.0;
  long collapses = 0;
};

class Surgery {
 public:
  Surgery(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, double wa, double wb)
      : p_(points), wa_(wa), wb_(wb) {
    const std::size_t n = points.size();
    neighbours_.resize(n);
    faces_of_.resize(n);
    quadric_.assign(n, Quadric::Zero());
    stamp_.assign(n, 0);
    alive_.assign(n, true);
    members_.resize(n);
    for (std::size_t v = 0; v < n; ++v) members_[v] = {static_cast<int>(v)};
    faces_ = triangles;
    face_alive_.assign(triangles.size(), true);
    for (int f = 0; f < static_cast<int>(triangles.size()); ++f)
      for (int k = 0; k < 3; ++k) {
        faces_of_[triangles[f][k]].push_back(f);
        link(triangles[f][k], triangles[f][(k + 1) % 3]);
      }
    for (std::size_t i = 0; i < n; ++i)
      for (int k : neighbours_[i]) quadric_[i] += edge_quadric(static_cast<int>(i), k);
  }

  Skeleton run() {
    const auto start = Clock::now();
    for (int v = 0; v < static_cast<int>(p_.size()); ++v) push_outgoing(v);
    Skeleton skeleton;
    while (!queue_.empty()) {
      const Entry e = queue_.top();
      queue_.pop();
      if (!alive_[e.from] || !alive_[e.to] || stamp_[e.from] != e.stamp || !has_face(e.from, e.to)) continue;
      collapse(e.from, e.to);
      ++skeleton.collapses;
    }
    std::vector<int> index(p_.size(), -1);
    for (int v = 0; v < static_cast<int>(p_.size()); ++v) {
      if (!alive_[v]) continue;
      index[v] = static_cast<int>(skeleton.nodes.size());
      skeleton.nodes.push_back(p_[v]);
      skeleton.vertices.push_back(members_[v]);
    }
    for (int v = 0; v < static_cast<int>(p_.size()); ++v)
      for (int k : neighbours_[v])
        if (alive_[v] && v < k) skeleton.edges.push_back({index[v], index[k]});
    skeleton.seconds = seconds_since(start);
    return skeleton;
  }

 private:
  struct Entry {
    double cost;
    int from, to;
    unsigned stamp;
    bool operator<(const Entry& o) const { return cost > o.cost; }  // min-heap
  };

  void link(int a, int b) {
    if (std::find(neighbours_[a].begin(), neighbours_[a].end(), b) == neighbours_[a].end()) neighbours_[a].push_back(b);
    if (std::find(neighbours_[b].begin(), neighbours_[b].end(), a) == neighbours_[b].end()) neighbours_[b].push_back(a);
  }
  static void unlink_one(std::vector<int>& list, int x) {
    const auto it = std::find(list.begin(), list.end(), x);
    if (it != list.end()) {
      *it = list.back();
      list.pop_back();
    }
  }

  /// K^T K for the edge (i, k): p^T (K^T K) p is the squared distance from p to the edge's line.
  [[nodiscard]] Quadric edge_quadric(int i, int k) const {
    const Vec3 d = p_[k] - p_[i];
    const double length = d.norm();
    if (!(length > 0.0)) return Quadric::Zero();
    const Vec3 a = d / length;
    const Vec3 b = a.cross(p_[i]);
    Eigen::Matrix<double, 3, 4> K;
    K << 0.0, -a.z(), a.y(), -b.x(), a.z(), 0.0, -a.x(), -b.y(), -a.y(), a.x(), 0.0, -b.z();
    return K.transpose() * K;
  }

  [[nodiscard]] double cost(int i, int j) const {
    const Eigen::Vector4d x(p_[j].x(), p_[j].y(), p_[j].z(), 1.0);
    const double shape = x.dot((quadric_[i] + quadric_[j]) * x);
    double around = 0.0;
    for (int k : neighbours_[i]) around += (p_[i] - p_[k]).norm();
    return wa_ * shape + wb_ * (p_[i] - p_[j]).norm() * around;
  }

  /// Whether the edge (a, b) lies on a live triangle; drops dead faces from a's list on the way.
  bool has_face(int a, int b) {
    auto& list = faces_of_[a];
    list.erase(std::remove_if(list.begin(), list.end(), [&](int f) { return !face_alive_[f]; }), list.end());
    for (int f : list)
      if (faces_[f][0] == b || faces_[f][1] == b || faces_[f][2] == b) return true;
    return false;
  }

  void push_outgoing(int v) {
    for (int k : neighbours_[v])
      if (has_face(v, k)) queue_.push({cost(v, k), v, k, stamp_[v]});
  }

  [[nodiscard]] bool same_face(const Triangle& a, const Triangle& b) const {
    std::array<int, 3> x = a, y = b;
    std::sort(x.begin(), x.end());
    std::sort(y.begin(), y.end());
    return x == y;
  }

  void collapse(int i, int j) {
    for (int f : faces_of_[i]) {
      if (!face_alive_[f]) continue;
      Triangle& t = faces_[f];
      if (t[0] == j || t[1] == j || t[2] == j) {
        face_alive_[f] = false;
        continue;
      }
      for (int& v : t)
        if (v == i) v = j;
      bool duplicate = false;
      for (int g : faces_of_[j])
        if (g != f && face_alive_[g] && same_face(faces_[g], t)) duplicate = true;
      if (duplicate)
        face_alive_[f] = false;
      else
        faces_of_[j].push_back(f);
    }
    faces_of_[i].clear();
    for (int k : neighbours_[i]) {
      unlink_one(neighbours_[k], i);
      if (k != j) link(k, j);
    }
    neighbours_[i].clear();
    quadric_[j] += quadric_[i];
    members_[j].insert(members_[j].end(), members_[i].begin(), members_[i].end());
    members_[i].clear();
    alive_[i] = false;
    ++stamp_[j];
    push_outgoing(j);
    for (int k : neighbours_[j]) {
      ++stamp_[k];
      push_outgoing(k);
    }
  }

  std::vector<Vec3> p_;
  double wa_, wb_;
  std::vector<std::vector<int>> neighbours_;
  std::vector<std::vector<int>> faces_of_;
  std::vector<Triangle> faces_;
  std::vector<bool> face_alive_;
  std::vector<Quadric> quadric_;
  std::vector<unsigned> stamp_;
  std::vector<bool> alive_;
  std::vector<std::vector<int>> members_;
  std::priority_queue<Entry> queue_;
};

// ---------------------------------------------------------------------------------------------

struct GraphCounts {
  int nodes = 0, ends = 0, junctions = 0, loops = 0, components = 0;
  int matched_ends = 0;     // vessel ends with a degree-1 node within kNearEnd radii of their centre
  int spurious_leaves = 0;  // degree-1 nodes near no vessel end
};

constexpr double kNearEnd = 3.0;

/// Matches the degree-1 nodes to the vessel ends by distance to the end's centre.
void match_ends(const std::vector<Vec3>& positions, const std::vector<std::array<int, 2>>& edges,
                const std::vector<tubemesh::VesselEnd>& ends, GraphCounts& counts) {
  std::vector<int> degree(positions.size(), 0);
  for (const auto& [a, b] : edges) {
    ++degree[a];
    ++degree[b];
  }
  std::vector<bool> matched(ends.size(), false);
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (degree[v] != 1) continue;
    bool near = false;
    for (std::size_t k = 0; k < ends.size(); ++k)
      if ((positions[v] - ends[k].centre).norm() < kNearEnd * ends[k].radius) near = matched[k] = true;
    counts.spurious_leaves += !near;
  }
  counts.matched_ends = static_cast<int>(std::count(matched.begin(), matched.end(), true));
}

GraphCounts count_graph(int nodes, const std::vector<std::array<int, 2>>& edges) {
  GraphCounts counts;
  counts.nodes = nodes;
  std::vector<int> degree(nodes, 0), parent(nodes);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  int merged = 0;
  for (const auto& [a, b] : edges) {
    ++degree[a];
    ++degree[b];
    const int ra = find(a), rb = find(b);
    if (ra != rb) {
      parent[ra] = rb;
      ++merged;
    }
  }
  for (int d : degree) {
    counts.ends += d == 1;
    counts.junctions += d >= 3;
  }
  counts.components = nodes - merged;
  counts.loops = static_cast<int>(edges.size()) - nodes + counts.components;
  return counts;
}

using CgalKernel = CGAL::Simple_cartesian<double>;
using CgalMesh = CGAL::Surface_mesh<CgalKernel::Point_3>;
using Skeletonization = CGAL::Mean_curvature_flow_skeletonization<CgalMesh>;

/// CGAL's raw skeleton.  Its graph differs from run to run on the same input, even with
/// CGAL::get_default_random() reseeded (measured), so run it several times when comparing.
GraphCounts mcf_skeleton(const ClosedMesh& mesh, const std::vector<tubemesh::VesselEnd>& ends, double& seconds) {
  CgalMesh cgal;
  std::vector<CgalMesh::Vertex_index> v;
  for (const Vec3& p : mesh.points) v.push_back(cgal.add_vertex({p.x(), p.y(), p.z()}));
  for (const Triangle& t : mesh.triangles) cgal.add_face(v[t[0]], v[t[1]], v[t[2]]);
  if (!CGAL::is_closed(cgal)) throw std::runtime_error("fanned surface is not closed");
  const auto start = Clock::now();
  Skeletonization::Skeleton skeleton;
  CGAL::extract_mean_curvature_flow_skeleton(cgal, skeleton);
  seconds = seconds_since(start);
  std::vector<std::array<int, 2>> edges;
  for (const auto e : CGAL::make_range(boost::edges(skeleton)))
    edges.push_back({static_cast<int>(boost::source(e, skeleton)), static_cast<int>(boost::target(e, skeleton))});
  GraphCounts counts = count_graph(static_cast<int>(boost::num_vertices(skeleton)), edges);
  std::vector<Vec3> positions;
  for (const auto v : CGAL::make_range(boost::vertices(skeleton)))
    positions.emplace_back(skeleton[v].point.x(), skeleton[v].point.y(), skeleton[v].point.z());
  match_ends(positions, edges, ends, counts);
  return counts;
}

/// vessel_ends and genus of `file` from MANIFEST.tsv beside it; "?" when absent.
std::pair<std::string, std::string> expected(const std::filesystem::path& file) {
  std::ifstream manifest(file.parent_path() / "MANIFEST.tsv");
  std::string line;
  std::vector<std::string> header;
  while (std::getline(manifest, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, '\t');) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      continue;
    }
    if (cells.empty() || cells[0] != file.filename().string()) continue;
    auto column = [&](const std::string& name) -> std::string {
      const auto it = std::find(header.begin(), header.end(), name);
      const auto c = static_cast<std::size_t>(it - header.begin());
      return it == header.end() || c >= cells.size() ? "?" : cells[c];
    };
    std::string genus = column("genus");
    if (const auto dot = genus.find('.'); dot != std::string::npos) genus = genus.substr(0, dot);
    return {column("vessel_ends"), genus};
  }
  return {"?", "?"};
}

/// A built-in synthetic tube ("example:y", ...) with its vessel ends (+ blind ends) and loops.
tubemesh::PolygonSoup synthetic(const std::string& name, std::pair<std::string, std::string>& want) {
  const tubemesh::synth::Example example = tubemesh::synth::make_example(name);
  tubemesh::PolygonSoup soup;
  soup.points = example.surface.points;
  for (const auto& t : example.surface.triangles) soup.polygons.push_back({t[0], t[1], t[2]});
  std::vector<std::array<int, 2>> edges(example.centerline.edges.begin(), example.centerline.edges.end());
  const int loops = count_graph(static_cast<int>(example.centerline.nodes.size()), edges).loops;
  want = {std::to_string(example.vessel_ends) + "+" + std::to_string(example.blind_ends), std::to_string(loops)};
  return soup;
}

void run_file(const std::filesystem::path& file, const Options& options) {
  const auto total_start = Clock::now();
  const std::string prefix = "example:";
  std::pair<std::string, std::string> want;
  const bool is_example = file.string().rfind(prefix, 0) == 0;
  const tubemesh::RepairResult surface = tubemesh::repair_surface(
      is_example ? synthetic(file.string().substr(prefix.size()), want) : tubemesh::read_polygon_soup(file));
  const ClosedMesh mesh = closed_surface(surface);
  const double load_seconds = seconds_since(total_start);
  ContractionResult contraction;
  Skeleton skeleton;
  if (options.au) {
    contraction = contract(mesh, options);
    Surgery surgery(contraction.points, mesh.triangles, 1.0, 0.1);  // w_a = 1.0, w_b = 0.1 (paper)
    skeleton = surgery.run();
  }
  GraphCounts au = count_graph(static_cast<int>(skeleton.nodes.size()), skeleton.edges);
  match_ends(skeleton.nodes, skeleton.edges, surface.ends, au);
  GraphCounts mcf;
  double mcf_seconds = 0.0;
  if (options.mcf) mcf = mcf_skeleton(mesh, surface.ends, mcf_seconds);
  if (!options.dump.empty() && options.au) {
    std::string stem = file.stem().string();
    std::replace(stem.begin(), stem.end(), ':', '_');
    std::ofstream obj(options.dump / (stem + ".au.obj"));
    obj.precision(17);
    for (const tubemesh::VesselEnd& end : surface.ends)
      obj << "# end " << end.centre.x() << " " << end.centre.y() << " " << end.centre.z() << " " << end.radius << "\n";
    for (const Vec3& x : skeleton.nodes) obj << "v " << x.x() << " " << x.y() << " " << x.z() << "\n";
    for (const auto& [a, b] : skeleton.edges) obj << "l " << a + 1 << " " << b + 1 << "\n";
  }
  if (!is_example) want = expected(file);
  const auto& [want_ends, want_loops] = want;
  std::printf(
      "%s\ttris=%zu\tclosed_tris=%zu\tload=%.2fs\t| au: contraction=%.2fs (%d it, %s, vol=%.1e, area=%.1e, "
      "degenerate<=%d, clamped_cot<=%d, capped_WH=%d) surgery=%.2fs total=%.2fs nodes=%d ends=%d junctions=%d "
      "loops=%d comps=%d matched_ends=%d spurious_leaves=%d\t| mcf: time=%.2fs nodes=%d ends=%d junctions=%d "
      "loops=%d comps=%d matched_ends=%d spurious_leaves=%d\t| expected ends=%s loops=%s\n",
      is_example ? file.c_str() : file.filename().c_str(), surface.mesh.triangles.size(), mesh.triangles.size(),
      load_seconds, contraction.seconds, contraction.iterations,
      contraction.converged ? "converged"
      : contraction.blew_up ? "NOT converged, area grew"
                            : "NOT converged",
      contraction.volume_ratio, contraction.area_ratio, contraction.max_degenerate_faces,
      contraction.max_clamped_cotangents, contraction.clamped_attraction, skeleton.seconds,
      contraction.seconds + skeleton.seconds, au.nodes, au.ends, au.junctions, au.loops, au.components, au.matched_ends,
      au.spurious_leaves, mcf_seconds, mcf.nodes, mcf.ends, mcf.junctions, mcf.loops, mcf.components, mcf.matched_ends,
      mcf.spurious_leaves, want_ends.c_str(), want_loops.c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  std::vector<std::filesystem::path> files;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--sl")
      options.sl = std::stod(value());
    else if (arg == "--max-iterations")
      options.max_iterations = std::stoi(value());
    else if (arg == "--units")
      options.face_units = value() == "face";
    else if (arg == "--solver")
      options.cholmod = value() == "cholmod";
    else if (arg == "--no-mcf")
      options.mcf = false;
    else if (arg == "--no-au")
      options.au = false;
    else if (arg == "--repeat")
      options.repeat = std::stoi(value());
    else if (arg == "--dump")
      options.dump = value();
    else if (arg == "--area-guard")
      options.area_guard = true;
    else if (arg == "--degenerate")
      options.degenerate = std::stod(value());
    else
      files.emplace_back(arg);
  }
  if (files.empty()) {
    std::cerr << "usage: tubemesh_au2008 [--sl X] [--units face|file] [--max-iterations N] "
                 "[--solver ldlt|cholmod] [--no-mcf] [--no-au] [--repeat N] [--dump DIR] "
                 "[--area-guard] [--degenerate EPS] FILE...\n";
    return 2;
  }
  int failures = 0;
  for (const auto& file : files) {
    try {
      for (int r = 0; r < options.repeat; ++r) run_file(file, options);
    } catch (const std::exception& e) {
      std::printf("%s\tERROR %s\n", file.filename().c_str(), e.what());
      ++failures;
    }
  }
  return failures == 0 ? 0 : 1;
}
