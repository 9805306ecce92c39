// SPDX-License-Identifier: GPL-3.0-or-later
// Time per stage on real models (skipped when ../shared/data/real is absent) and on synthetic
// trees.  Run: build/bench/tubemesh_bench [--benchmark_filter=centerline|decomposition|quad|surface]
#include <benchmark/benchmark.h>

#include <filesystem>

#include "tubemesh/centerline/centerline.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/quad/quad.h"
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
BENCHMARK(centerline_random_tree)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
