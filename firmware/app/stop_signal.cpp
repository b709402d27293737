// The stop signal camheadd's frame loop polls.
#include "stop_signal.hpp"

#include <csignal>

namespace camhead::app {

namespace {

volatile std::sig_atomic_t caught = 0;

void onStopSignal(int signo) { caught = signo; }

} // namespace

void catchStopSignals()
{
    struct sigaction action{};
    action.sa_handler = onStopSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    // The terminal that started camheadd went away (ssh dropped): a clean stop with standby
    // and the stats written, not the default death without either. The shipped unit has no
    // reload: SIGHUP means nothing else to camheadd.
    sigaction(SIGHUP, &action, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
}

int stopSignal() { return caught; }

const char* stopSignalName(int signo)
{
    return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : signo == SIGHUP ? "SIGHUP" : "a signal";
}

} // namespace camhead::app
