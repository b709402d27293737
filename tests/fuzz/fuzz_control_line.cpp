// Control socket: one request line to one reply line (camhead::control::answerLine), with a
// handler that echoes the request back (so odd values get serialized into the reply too).
#include "fuzz_common.hpp"

#include "camhead/control/server.hpp"

#include <cstdlib>

using namespace camhead;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const control::Handler handler = [](const std::string& cmd, const control::Json& request) -> Result<control::Json> {
        if (cmd == "echo")
            return control::Json{{"request", request}};
        if (cmd == "status")
            return control::Json{{"cmd", cmd}, {"frames", 1}};
        return fail(Errc::invalid_argument, "unknown command \"" + cmd + "\"");
    };
    const std::string reply = control::answerLine(fuzz::text(data, size), handler);
    // A reply is one line of valid JSON.
    if (reply.find('\n') != std::string::npos || !control::Json::accept(reply))
        std::abort();
    return 0;
}
