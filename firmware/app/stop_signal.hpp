// SIGINT, SIGTERM and SIGHUP end camheadd's stream after the frame in flight.
#pragma once

namespace camhead::app {

// Catches SIGINT, SIGTERM and SIGHUP (the stop signal) and ignores SIGPIPE.
void catchStopSignals();

// The stop signal caught (SIGINT, SIGTERM or SIGHUP); 0 while none has come.
int stopSignal();
// "SIGTERM" for the signal stopSignal() returned.
const char* stopSignalName(int signo);

} // namespace camhead::app
