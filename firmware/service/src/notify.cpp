#include "camhead/service/notify.hpp"

#include <cstdint>
#include <cstdlib>
#include <systemd/sd-daemon.h>

namespace camhead::service {

namespace {

void send(bool enabled, const std::string& message)
{
    if (!enabled) {
        return;
    }
    // A lost notification is not an error of the service: systemd times it out (start) or
    // the watchdog fires, which is what should happen if the manager cannot be told.
    (void)sd_notify(0, message.c_str());
}

} // namespace

Notifier Notifier::fromEnvironment()
{
    Notifier n;
    const char* socket = std::getenv("NOTIFY_SOCKET");
    n.enabled_ = socket != nullptr && socket[0] != '\0';
    std::uint64_t usec = 0;
    if (n.enabled_ && sd_watchdog_enabled(0, &usec) > 0) {
        n.watchdogMinGap_ = std::chrono::microseconds(static_cast<std::int64_t>(usec / 2));
    }
    return n;
}

bool Notifier::enabled() const
{
    return enabled_;
}

void Notifier::ready()
{
    send(enabled_, "READY=1");
}

void Notifier::watchdog()
{
    if (!enabled_) {
        return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (watchdogSent_ && now - lastWatchdog_ < watchdogMinGap_) {
        return;
    }
    watchdogSent_ = true;
    lastWatchdog_ = now;
    send(enabled_, "WATCHDOG=1");
}

void Notifier::status(const std::string& text)
{
    std::string line = "STATUS=";
    line.reserve(line.size() + text.size());
    for (const char c : text) {
        line.push_back(c == '\n' || c == '\r' || c == '\0' ? ' ' : c);
    }
    send(enabled_, line);
}

void Notifier::stopping()
{
    send(enabled_, "STOPPING=1");
}

} // namespace camhead::service
