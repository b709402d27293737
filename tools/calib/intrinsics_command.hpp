// camhead-calib intrinsics: each camera's lens from views of a chessboard target.
#pragma once

namespace camhead::calibcli {

// The usage lines of the command, for camhead-calib's usage text.
extern const char* const kIntrinsicsUsage;

// camhead-calib intrinsics ...; argv[1] is "intrinsics". Returns the exit status; usage errors
// are thrown.
int intrinsicsCommand(int argc, char** argv);

} // namespace camhead::calibcli
