// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tubemesh/core/quad_mesh.h"
#include "tubemesh/decomposition/decomposition.h"
#include "tubemesh/hex/end_patches.h"
#include "tubemesh/hex/flow_extensions.h"
#include "tubemesh/hex/mend_faces.h"
#include "tubemesh/hex/wall_layers.h"
#include "tubemesh/quality/distance.h"
#include "tubemesh/quality/face_checks.h"
#include "tubemesh/quality/scaled_jacobian.h"
#include "tubemesh/surface/refine_rows.h"

namespace tubemesh {

/// \brief User intent for the hex stage; the tolerance is relative, never in the input's units.
struct HexOptions {
  /// Solid subdivision steps; 0: until the wall is within `max_distance` of the input (the
  /// paper's rule) and the enclosed volume within 1 % of the input's, or a step brought the wall
  /// less than a twentieth closer (the fitted surface's own distance is as close as it gets), at
  /// least min_levels, at most max_levels.  The level before is kept, for 8 x fewer hexes, when
  /// the last step brought the wall less than a twentieth closer (even when only it met the
  /// aim) or when the last allowed step misses the aim too, unless the level before misses
  /// `max_wall_distance` or the volume's 1 % and this one does not.
  int levels = 0;
  /// The automatic levels' fewest: with one, a denser surface (--density 2) met the wall's aim a
  /// level sooner and the volume came out no finer; with two, --density refines it throughout.
  int min_levels = 2;
  int max_levels = 3;
  double max_distance = 0.004;  ///< the levels' aim, x the bounding-box diagonal of the trimmed input
  /// A wall farther than this from the input (x the diagonal) is a defect of the mesh; above
  /// `max_distance`, since the subdivided wall lies a little off the fitted surface.
  double max_wall_distance = 0.005;
  /// A level that would make more is not taken when the levels are automatic, and refused
  /// when asked for; at most 50M.  The default keeps an ordinary model at a few hundred thousand
  /// to 2 million hexes (a third level of a coronary tree made 9.8 million).
  std::size_t max_hexes = 2'000'000;
  /// Hex layers of the O-grid's ring from the wall to the core's block before subdivision, at most
  /// 64; 0: half as thick as the median branch's wall quads are wide (round(V (1 - core scale) /
  /// pi) for the count around it aims at, circumferential x density: 2 at 12).  Unused by a fan
  /// core.
  int radial = 0;
  WallLayerOptions layers;          ///< graded cells against the wall, after the last level
  FlowExtensionOptions extensions;  ///< straight tubes on the vessel ends, after the layers
};

struct HexResult {
  HexMesh mesh;       ///< cell data BranchId, ScaledJacobian
  QuadMesh boundary;  ///< cell data PatchId (0 wall, k a vessel end); its points are the mesh's
  std::vector<int> hex_branch;
  std::vector<int> boundary_patch;
  std::vector<double> scaled_jacobian;
  QualitySummary quality;
  int levels = 0;
  std::string levels_stopped;  ///< why there are no more levels
  std::string core;            ///< "ogrid" or "fan"
  std::string fan_reason;      ///< why the core is a fan
  int radial_layers = 0;       ///< the O-grid ring's layers before subdivision
  int initial_hexes = 0;
  int initial_prisms = 0;
  int initial_tetrahedra = 0;
  int relaxed_points = 0;        ///< inner corners of poor hexes moved, over all levels
  double diagonal = 0.0;         ///< of the trimmed input's bounding box
  double limit_deviation = 0.0;  ///< largest distance of a boundary point from its limit position, absolute
  /// The automatic levels' measures, relative, of every level made (one more than `levels` where
  /// the last gained too little to keep): the wall's distance to the input before it goes onto
  /// the limit surface, and |enclosed volume / the input's - 1|.
  std::vector<double> level_distance;
  std::vector<double> level_volume_error;
  DistanceResult distance;    ///< symmetric Hausdorff, the wall to the trimmed input
  double volume = 0.0;        ///< enclosed by the boundary
  double input_volume = 0.0;  ///< of the trimmed input, its open ends closed by fans
  std::vector<EndPatch> ends;
  MendedFaces mended;  ///< the last level's faces that failed a solver's face-tets check, mended
  WallLayersResult layers;
  /// The boundary's quads from extensions.first_quad on are the flow extensions'; the wall's
  /// distance to the input and `volume` are the fitted part's, without them.
  FlowExtensionsResult extensions;
  FaceChecks faces;  ///< as a finite-volume solver checks them
  /// What makes the mesh unfit for a solver, one sentence each with counts and the worst place:
  /// inverted hexes, a wall farther than max_wall_distance, faces a solver refuses.  Empty: none.
  std::vector<std::string> defects;
  /// What checkMesh -allGeometry also fails but solvers run with (concave cells, cell
  /// determinants under 0.001, as thin wall layers have by the rims; faces with a skewness over
  /// 4; faces over 70 degrees of non-orthogonality), one sentence each.
  std::vector<std::string> warnings;
  double subdivision_seconds =
      0.0;  ///< building, subdividing, relaxing, mending and layering, without the measurements
};

/// \brief The boundary quads with only their own points (for boundary.vtp).
[[nodiscard]] QuadMesh compact_boundary(const HexResult& hex);

/// \brief Called with the finished mesh (everything but `distance` and `defects`, still to come) while
/// the wall's distance to the input is measured: a caller's writing of the mesh overlaps with
/// the measurement instead of following it (TBB may run it on either thread).
using WhileMeasuring = std::function<void(const HexResult&)>;

/// \brief Paper section 4.6: the prism volume of the fitted control mesh (initial_volume.h),
/// refined by Catmull-Clark solid subdivision (solid_subdivision.h) into an all-hex mesh whose
/// wall converges to the fitted limit surface (except on a blind end's central grid, split into
/// triangles, and at the vessel ends' rims, put on the ends' planes); then its quality, its
/// distance to the input, its volume and its vessel-end patches.
/// \throw InvalidInputError for options out of range or levels that would make more than
/// max_hexes; NotMeshableError, InternalError as initial_volume and subdivide; whatever
/// `while_measuring` throws. `trimmed_input`, when given, indexes decomposition.mesh (for the
/// sliding wall and the distance; else the stage builds its own; InvalidInputError when its
/// triangle count is another).
[[nodiscard]] HexResult build_hex_mesh(const RefinedSurface& surface, const DecompositionResult& decomposition,
                                       const HexOptions& options = {}, const SurfaceLocator* trimmed_input = nullptr,
                                       const WhileMeasuring& while_measuring = {});

}  // namespace tubemesh
