// IMX219 power sequencing and identification over I2C.
#include "camhead/drivers/imx219.hpp"

namespace camhead::drivers {

Status Imx219::route()
{
    if (!wiring_.bus)
        return fail(Errc::invalid_argument, "imx219: no I2C bus wired");
    if (wiring_.mux)
        return wiring_.mux->select(wiring_.muxChannel);
    return ok();
}

Status Imx219::enableSupplies()
{
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(0); !s)
            return s;
    if (wiring_.power)
        return wiring_.power->set(1);
    return ok();
}

Status Imx219::releaseReset()
{
    if (wiring_.xclr)
        return wiring_.xclr->set(1);
    return ok();
}

Status Imx219::powerUp()
{
    if (auto s = enableSupplies(); !s)
        return s;
    clock_.sleepFor(supplySettle);
    if (auto s = releaseReset(); !s)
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
