// camhead-calib photometric: per-camera gain and white balance from the overlaps of one capture.
#pragma once

namespace camhead::calibcli {

extern const char* const kPhotometricUsage;

// argv[1] is "photometric". Returns the exit status (0, 1 failure, 2 usage or configuration);
// throws UsageError for a bad command line (main prints it with the usage and exits 2).
int photometricCommand(int argc, char** argv);

} // namespace camhead::calibcli
