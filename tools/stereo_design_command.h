// SPDX-License-Identifier: LGPL-2.1-or-later
/* `laser3d-cone-design stereo`: the stereo rig design calculator (001 eq. 1-16). */
#pragma once

namespace laser3d::tools {
/* argv[0] is "stereo"; returns the exit status. */
int stereo_design_command(int argc, char **argv);
}  // namespace laser3d::tools
