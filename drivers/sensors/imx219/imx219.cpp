// IMX219 power sequencing and identification over I2C.
#include "camhead/drivers/imx219.hpp"

namespace camhead::drivers {

using namespace std::chrono_literals;

namespace {
// Supplies settle before XCLR may rise (regulator ramp, generous).
constexpr hal::Nanos supplySettle = 500us;
// After XCLR rises the sensor needs 6.2 ms before the first I2C access.
constexpr hal::Nanos xclrStartup = 6200us;
} // namespace

Status Imx219::route()
{
    if (!wiring_.bus)
        return fail(Errc::invalid_argument, "imx219: no I2C bus wired");
    if (wiring_.mux)
        return wiring_.mux->select(wiring_.muxChannel);
    return ok();
}

Status Imx219::powerUp()
{
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(0); !s)
            return s;
    if (wiring_.power) {
        if (auto s = wiring_.power->set(1); !s)
            return s;
        clock_.sleepFor(supplySettle);
    }
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(1); !s)
            return s;
    clock_.sleepFor(xclrStartup);
    return ok();
}

Status Imx219::powerDown()
{
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(0); !s)
            return s;
    if (wiring_.power)
        return wiring_.power->set(0);
    return ok();
}

Result<std::uint16_t> Imx219::identify()
{
    if (auto s = route(); !s)
        return fail(s.error());
    auto id = wiring_.bus->readReg16(wiring_.address, regChipId, 2);
    if (!id)
        return fail(Error(id.error()).context("imx219 at " + hex(wiring_.address, 2)));
    if (*id != chipId)
        return fail(Errc::mismatch, "imx219 at " + hex(wiring_.address, 2) + ": chip id " +
                                        hex(*id, 4) + ", expected " + hex(chipId, 4));
    return static_cast<std::uint16_t>(*id);
}

} // namespace camhead::drivers
