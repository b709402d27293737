// camhead::service::Notifier speaks the sd_notify protocol to a listening NOTIFY_SOCKET.
#include "camhead/service/notify.hpp"
#include "notify_socket.hpp"

#include <catch2/catch.hpp>
#include <cstdlib>

using camhead::service::Notifier;
using camhead::test::NotifySocket;

namespace {

struct Environment {
    explicit Environment(const std::string& socket)
    {
        ::setenv("NOTIFY_SOCKET", socket.c_str(), 1);
        ::unsetenv("WATCHDOG_USEC");
        ::unsetenv("WATCHDOG_PID");
    }
    ~Environment()
    {
        ::unsetenv("NOTIFY_SOCKET");
        ::unsetenv("WATCHDOG_USEC");
        ::unsetenv("WATCHDOG_PID");
    }
};

} // namespace

TEST_CASE("Notifier without NOTIFY_SOCKET sends nothing")
{
    NotifySocket socket;
    ::unsetenv("NOTIFY_SOCKET");
    Notifier n = Notifier::fromEnvironment();
    CHECK_FALSE(n.enabled());
    n.ready();
    n.watchdog();
    n.status("streaming");
    n.stopping();
    CHECK(socket.receive() == "");
}

TEST_CASE("Notifier with an empty NOTIFY_SOCKET is disabled")
{
    Environment env("");
    CHECK_FALSE(Notifier::fromEnvironment().enabled());
}

TEST_CASE("Notifier sends READY, STATUS, WATCHDOG and STOPPING")
{
    NotifySocket socket;
    Environment env(socket.path());
    Notifier n = Notifier::fromEnvironment();
    REQUIRE(n.enabled());

    n.status("bring-up");
    CHECK(socket.receive(5000) == "STATUS=bring-up");
    n.ready();
    CHECK(socket.receive(5000) == "READY=1");
    n.watchdog();
    CHECK(socket.receive(5000) == "WATCHDOG=1");
    n.stopping();
    CHECK(socket.receive(5000) == "STOPPING=1");
    CHECK(socket.receive() == "");
}

TEST_CASE("Notifier status text cannot add assignments")
{
    NotifySocket socket;
    Environment env(socket.path());
    Notifier n = Notifier::fromEnvironment();
    n.status("frame 3\nREADY=1\r\nERRNO=5");
    CHECK(socket.receive(5000) == "STATUS=frame 3 READY=1  ERRNO=5");
}

TEST_CASE("Notifier watchdog sends every call when systemd set no interval")
{
    NotifySocket socket;
    Environment env(socket.path());
    Notifier n = Notifier::fromEnvironment();
    for (int i = 0; i < 3; ++i) {
        n.watchdog();
        CHECK(socket.receive(5000) == "WATCHDOG=1");
    }
}

TEST_CASE("Notifier watchdog is sent at most once per half interval")
{
    NotifySocket socket;
    Environment env(socket.path());
    // One hour: the calls below all fall in the first half hour.
    ::setenv("WATCHDOG_USEC", "3600000000", 1);
    Notifier n = Notifier::fromEnvironment();
    n.watchdog();
    CHECK(socket.receive(5000) == "WATCHDOG=1");
    n.watchdog();
    n.watchdog();
    n.ready();
    // The next datagram is READY=1: the two watchdog calls in between sent nothing.
    CHECK(socket.receive(5000) == "READY=1");
}

TEST_CASE("Notifier ignores a watchdog meant for another process")
{
    NotifySocket socket;
    Environment env(socket.path());
    ::setenv("WATCHDOG_USEC", "3600000000", 1);
    ::setenv("WATCHDOG_PID", "1", 1); // not this process: no interval, every call sends
    Notifier n = Notifier::fromEnvironment();
    n.watchdog();
    CHECK(socket.receive(5000) == "WATCHDOG=1");
    n.watchdog();
    CHECK(socket.receive(5000) == "WATCHDOG=1");
}
