// errno to camhead::Error conversion shared by the Linux backends.
#include "os_error.hpp"

#include <cerrno>
#include <cstring>

namespace camhead::hal::linux {

std::string errnoText(int err) { return std::strerror(err); }

Errc errcFromErrno(int err)
{
    switch (err) {
    case ENOENT: return Errc::not_found;
    case EBUSY: return Errc::busy;
    case ETIMEDOUT: return Errc::timeout;
    case ENODEV: return Errc::device_gone;
    case ENOMEM: return Errc::no_memory;
    default: return Errc::io;
    }
}

Error osError(std::string_view what, int err) { return osError(errcFromErrno(err), what, err); }

Error osError(Errc code, std::string_view what, int err)
{
    std::string message(what);
    message += ": ";
    message += errnoText(err);
    return Error(code, std::move(message));
}

} // namespace camhead::hal::linux
