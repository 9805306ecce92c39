// SPDX-License-Identifier: GPL-3.0-or-later
// Time per stage on real models (skipped when ../shared/data/real is absent) and on synthetic
// trees.  Run: build/bench/tubemesh_bench [--benchmark_filter=centerline|decomposition|quad|surface|hex]
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include <sys/resource.h>
#include "tubemesh/centerline/centerline.h"

#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/hex.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/quad/quad.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/surface/refine_rows.h"
#include "tubemesh/surface/surface.h"
#include "tubemesh/synth/examples.h"

namespace {

using namespace tubemesh;

std::filesystem::path real(const char* file) {
  return std::filesystem::path(TUBEMESH_SHARED_DATA) / file;
}

void repair_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const PolygonSoup soup = read_polygon_soup(real(file));
  for (auto _ : state) benchmark::DoNotOptimize(repair_surface(soup));
  state.counters["triangles"] = static_cast<double>(soup.polygons.size());
}

void centerline_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  for (auto _ : state) benchmark::DoNotOptimize(extract_centerline(surface));
  state.counters["triangles"] = static_cast<double>(surface.mesh.triangles.size());
}

void decomposition_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  const CenterlineResult centerline = extract_centerline(surface);
  for (auto _ : state) benchmark::DoNotOptimize(decompose(surface, centerline));
  state.counters["triangles"] = static_cast<double>(surface.mesh.triangles.size());
}

/// Parameterization and quad mesh together (issue aim: under 1 s on the cerebral tree).
void parameterization_and_quad_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  const DecompositionResult decomposition = decompose(surface, extract_centerline(surface));
  std::size_t quads = 0;
  for (auto _ : state) {
    const QuadResult quad = build_quad_mesh(decomposition, parameterize(decomposition));
    quads = quad.mesh.quads.size();
  }
  state.counters["triangles"] = static_cast<double>(decomposition.mesh.triangles.size());
  state.counters["quads"] = static_cast<double>(quads);
}

/// The Catmull-Clark fit; the counter `fit_s` leaves out the Hausdorff measurement (issue aim
/// for the fit: under 0.5 s on the cerebral tree).
void surface_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  const DecompositionResult decomposition = decompose(surface, extract_centerline(surface));
  const QuadResult quad = build_quad_mesh(decomposition, parameterize(decomposition));
  double fit = 0.0;
  for (auto _ : state) fit = fit_surface(quad, decomposition.mesh).fit_seconds;
  state.counters["fit_s"] = fit;
  state.counters["control_points"] = static_cast<double>(quad.mesh.points.size());
}

/// The hex stage at two levels, at a density that gives 477k hexes on the cerebral tree, the
/// paper's 474k (issue aim: about 400k under 2 s and 2 GiB).  The thin branches stay at their
/// least intervals, so the count falls slowly with the density (0.6: 603k).  `subdivision_s` leaves out the
/// measurements (quality, distance, volume); `peak_rss_mb` is the whole process's.
void hex_real(benchmark::State& state, const char* file, double density) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  const DecompositionResult decomposition = decompose(surface, extract_centerline(surface));
  ParameterizationOptions options;
  options.density = density;
  const ParameterizationResult parameterization = parameterize(decomposition, options);
  SurfaceOptions surface_options;
  surface_options.max_densifications = 0;  // the density is the benchmark's
  const RefinedSurface fitted = fit_refined_surface(
      decomposition, parameterization, build_quad_mesh(decomposition, parameterization), options, surface_options);
  HexOptions hex_options;
  hex_options.levels = 2;
  double subdivision = 0.0;
  std::size_t hexes = 0;
  for (auto _ : state) {
    const HexResult hex = build_hex_mesh(fitted, decomposition, hex_options);
    subdivision = hex.subdivision_seconds;
    hexes = hex.mesh.hexes.size();
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["hexes"] = static_cast<double>(hexes);
  state.counters["subdivision_s"] = subdivision;
  state.counters["peak_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
}

/// Closest-point queries against the repaired cerebral tree (most of the surface and hex stages'
/// time): its own samples at the Hausdorff spacing, each moved off the wall by up to 0.2 % of the
/// diagonal, as a fitted surface's samples are.
void distance_queries_real(benchmark::State& state, const char* file) {
  if (!std::filesystem::exists(real(file))) return state.SkipWithError("real data absent");
  const RepairResult surface = repair_surface(read_polygon_soup(real(file)));
  const double diagonal = bounding_box(surface.mesh.points).diagonal();
  std::vector<Vec3> points = sample_surface(surface.mesh, DistanceOptions{}.relative_spacing * diagonal).points;
  for (std::size_t i = 0; i < points.size(); ++i)
    points[i] += 0.002 * diagonal * std::sin(20.0 * points[i].x() / diagonal) * Vec3(0.6, 0.48, 0.64);
  const SurfaceLocator locator(surface.mesh);
  for (auto _ : state) benchmark::DoNotOptimize(locator.distances(points));
  state.counters["queries"] = static_cast<double>(points.size());
}

void centerline_random_tree(benchmark::State& state) {
  synth::ExampleOptions options;
  options.branches = static_cast<int>(state.range(0));
  const RepairResult surface = repair_surface([&] {
    PolygonSoup soup;
    const synth::Example example = synth::make_example("random", options);
    soup.points = example.surface.points;
    for (const auto& t : example.surface.triangles) soup.polygons.push_back({t[0], t[1], t[2]});
    return soup;
  }());
  for (auto _ : state) benchmark::DoNotOptimize(extract_centerline(surface));
  state.counters["triangles"] = static_cast<double>(surface.mesh.triangles.size());
}

BENCHMARK_CAPTURE(repair_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(centerline_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(centerline_real, Aorta2, "gmsh_aorta2.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(decomposition_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(parameterization_and_quad_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(surface_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(hex_real, CerebralAtPaperSize, "gmsh_cerebral.stl", 0.3)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(distance_queries_real, Cerebral, "gmsh_cerebral.stl")->Unit(benchmark::kMillisecond);
BENCHMARK(centerline_random_tree)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
