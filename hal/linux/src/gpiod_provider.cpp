// Line lookup and request through libgpiod 1.6.
#include "camhead/hal/linux/gpiod_provider.hpp"

#include "camhead/hal/linux/gpiod_line.hpp"
#include "os_error.hpp"

#include <cerrno>
#include <gpiod.h>

namespace camhead::hal::linux {

namespace {

std::string describe(const GpioRequest& request)
{
    return "gpio: line '" + request.line + "'" +
           (request.chip.empty() ? std::string() : " on chip '" + request.chip + "'");
}

// The line and the chip that owns it (which the caller must close).
struct FoundLine {
    gpiod_chip* chip = nullptr;
    gpiod_line* line = nullptr;
};

Result<FoundLine> findLine(const GpioRequest& request)
{
    errno = 0;
    if (request.chip.empty()) {
        gpiod_line* line = gpiod_line_find(request.line.c_str());
        if (line == nullptr)
            return errno == ENOENT || errno == 0
                       ? fail(Errc::not_found, describe(request) + ": no such line on any chip")
                       : fail(osError(describe(request) + ": search", errno));
        return FoundLine{gpiod_line_get_chip(line), line};
    }
    gpiod_chip* chip = gpiod_chip_open_lookup(request.chip.c_str());
    if (chip == nullptr)
        return fail(osError(errno == ENOENT || errno == 0 ? Errc::not_found : Errc::io,
                            "gpio: open chip '" + request.chip + "'", errno == 0 ? ENOENT : errno));
    errno = 0;
    gpiod_line* line = gpiod_chip_find_line(chip, request.line.c_str());
    if (line == nullptr) {
        const int err = errno;
        gpiod_chip_close(chip);
        return err == ENOENT || err == 0
                   ? fail(Errc::not_found, describe(request) + ": no such line")
                   : fail(osError(describe(request) + ": search", err));
    }
    return FoundLine{chip, line};
}

} // namespace

Result<std::unique_ptr<GpioLine>> GpiodProvider::request(const GpioRequest& request)
{
    if (request.line.empty())
        return fail(Errc::invalid_argument, "gpio: request without a line name");
    if (request.initialValue != 0 && request.initialValue != 1)
        return fail(Errc::invalid_argument, describe(request) + ": initial value " +
                                                std::to_string(request.initialValue) +
                                                " is not 0 or 1");
    auto found = findLine(request);
    if (!found)
        return fail(found.error());

    gpiod_line_request_config config{};
    config.consumer = request.consumer.c_str();
    config.request_type = request.direction == GpioDirection::output
                              ? GPIOD_LINE_REQUEST_DIRECTION_OUTPUT
                              : GPIOD_LINE_REQUEST_DIRECTION_INPUT;
    config.flags = request.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    // The default value is logical too: libgpiod inverts it for active-low lines.
    if (gpiod_line_request(found->line, &config, request.initialValue) < 0) {
        const int err = errno;
        gpiod_chip_close(found->chip);
        return fail(
            osError(err == EBUSY ? Errc::busy : Errc::io, describe(request) + ": request", err));
    }
    return std::make_unique<GpiodLine>(request.line, request.direction, request.activeLow,
                                       found->chip, found->line);
}

} // namespace camhead::hal::linux
