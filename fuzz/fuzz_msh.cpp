// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer harness: read_cell_mesh on Gmsh .msh bytes, then repair of its boundary quads.
#include "fuzz_support.h"

TUBEMESH_FUZZ_HARNESS(".msh", false, true)
