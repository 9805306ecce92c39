// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "tubemesh/core/centerline_graph.h"
#include "tubemesh/core/triangle_mesh.h"

/// Synthetic tubular surfaces with known centerlines: the fixtures of every stage and the demo input.
///
/// Each surface is the zero set of a smooth-min blend of tapered tubes (and spheres), meshed by
/// CGAL Mesh_3 into irregular triangles like a segmentation mesh, then cut at every vessel end by
/// the plane through the end node normal to the centerline, optionally closed by flat caps.
namespace tubemesh::synth {

/// \brief What to generate; scale-free, all defaults usable.
struct ExampleOptions {
  bool capped = false;      ///< flat caps instead of open ends (every example)
  unsigned seed = 1;        ///< random tree shape, cap interior points
  int branches = 12;        ///< `random` only: exact number of centerline branches (1 or >= 3)
  double tortuosity = 0.3;  ///< `random` only: wiggle amplitude, 0 (straight) to 1
  /// `random` only: most children at one junction, 3 to 5.  3: binary splits and at most one
  /// trifurcation (where the count's parity needs it); 4 or 5: some splits into 4 or 5 children,
  /// at least one into `max_furcation` when the branch count allows.
  int max_furcation = 3;
  /// `random` only, 0 to 4: anastomoses, each a branch joining two tips of different junctions
  /// (one cycle of the centerline, one handle of the surface).
  int loops = 0;
  /// `random` only, 0 to 4: saccular aneurysms, a sphere over a bifurcation or on the side of a
  /// branch, whose true centerline is a stub from the axis to the sphere's centre (a blind end), as
  /// in the `aneurysm` example.  Loops and aneurysms need 4 branches each, plus 1.
  int aneurysms = 0;
  double density = 1.0;  ///< triangle edge length ~ 0.3 r / density
};

/// \brief A synthetic surface and its true centerline.
struct Example {
  TriangleMesh surface;        ///< one component, manifold, outward normals
  CenterlineGraph centerline;  ///< nodes every ~r/2, branch ids 0..B-1, vertex_to_node empty
  int vessel_ends = 0;         ///< open boundary loops (or flat caps when capped)
  int blind_ends = 0;          ///< centerline ends inside a closed dome
};

/// \brief Names accepted by make_example, in a stable order.
[[nodiscard]] std::vector<std::string> example_names();

/// \brief One line describing the example.
/// \throw InvalidInputError for an unknown name
[[nodiscard]] std::string example_description(const std::string& name);

/// \brief `options` with `max_furcation`, `loops` and `aneurysms` chosen from its seed, as many as its
/// branch count allows (the command line's `random`): a third each of 3, 4 and 5; loops and
/// aneurysms each 0 (60 %), 1 (30 %) or 2 (10 %).  The same seed gives the same choice everywhere.
[[nodiscard]] ExampleOptions with_seeded_features(ExampleOptions options);

/// \brief The robustness sweep's tree for `seed` (bench/sweep.cpp, and the tests that keep its
/// failures mended): 5 + 23 (seed - 1) mod 56 branches, spread over 5..60 (23 is prime to 56, so
/// every 56 consecutive seeds take each count once), and the features of with_seeded_features.
[[nodiscard]] ExampleOptions sweep_tree(unsigned seed);

/// \brief Generates the named example.
/// \throw InvalidInputError ("example") for an unknown name or invalid options
/// \throw NotMeshableError ("example") when a random tree cannot be grown without collisions
[[nodiscard]] Example make_example(const std::string& name, const ExampleOptions& options = {});

/// \brief The true centerline of the named example, without meshing its surface (milliseconds).
/// \throw InvalidInputError ("example") for an unknown name or invalid options
/// \throw NotMeshableError ("example") when a random tree cannot be grown without collisions
[[nodiscard]] CenterlineGraph example_centerline(const std::string& name, const ExampleOptions& options = {});

}  // namespace tubemesh::synth
