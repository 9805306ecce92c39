// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer harness: .vtp bytes through both readers that take it (surface and cell mesh).
#include "fuzz_support.h"

TUBEMESH_FUZZ_HARNESS(".vtp", true, true)
