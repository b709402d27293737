// camhead-calib rig: geometric rig calibration from captures of a natural scene.
#pragma once

namespace camhead::calibcli {

// The usage lines of the command, for camhead-calib's usage text.
extern const char* const kRigUsage;

// camhead-calib rig ...; argv[1] is "rig". Returns the exit status; usage errors are thrown.
int rigCommand(int argc, char** argv);

} // namespace camhead::calibcli
