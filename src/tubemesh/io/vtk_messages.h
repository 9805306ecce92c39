// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace tubemesh {

/// \brief Routes VTK's console messages into a buffer (installed on first call) and returns the
/// first message since the previous call, tidied to one line; empty when VTK said nothing.
/// Our readers turn it into the text of an IoError instead of letting VTK print to the console.
std::string take_vtk_message();

}  // namespace tubemesh
