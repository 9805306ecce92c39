// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer harness: read_polygon_soup + repair_surface on .ply bytes.
#include "fuzz_support.h"

TUBEMESH_FUZZ_HARNESS(".ply", true, false)
