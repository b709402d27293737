#pragma once
// The systemd service-manager notifications of a Type=notify unit (sd_notify(3)): READY=1 once
// the service does its job, WATCHDOG=1 while it keeps doing it, STATUS= for `systemctl status`,
// STOPPING=1 when it shuts down. Every call is a no-op outside systemd (NOTIFY_SOCKET unset).

#include <chrono>
#include <string>

namespace camhead::service {

class Notifier {
public:
    /// Reads NOTIFY_SOCKET (enabled when set and not empty) and the watchdog interval
    /// (WATCHDOG_USEC, for this process when WATCHDOG_PID is set: sd_watchdog_enabled(3)).
    static Notifier fromEnvironment();

    bool enabled() const;

    /// READY=1: the service does its job (camheadd: after its first panorama).
    void ready();
    /// WATCHDOG=1, at most once per half of the watchdog interval (the first call always
    /// sends); every call sends when systemd set no interval.
    void watchdog();
    /// STATUS=text, one line (line breaks become spaces so the text cannot add assignments).
    void status(const std::string& text);
    /// STOPPING=1: the service is shutting down.
    void stopping();

private:
    bool enabled_ = false;
    std::chrono::microseconds watchdogMinGap_{0};
    bool watchdogSent_ = false;
    std::chrono::steady_clock::time_point lastWatchdog_{};
};

} // namespace camhead::service
