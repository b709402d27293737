// Video timing controller: timing registers, total read-back check, lock wait, enable.
#include "camhead/drivers/vtc.hpp"

#include "camhead/regs/panohead/vtc.hpp"

namespace camhead::drivers {

namespace vtc = regs::panohead::vtc;

Status VtcDriver::program(const VtcTiming& t)
{
    if (auto s = stop(); !s)
        return s;
    struct Item {
        const char* name;
        std::uint32_t offset;
        std::uint32_t value;
    };
    const Item items[] = {{"H_ACTIVE", vtc::H_ACTIVE::offset, t.hActive},
                          {"H_FP", vtc::H_FP::offset, t.hFrontPorch},
                          {"H_SYNC", vtc::H_SYNC::offset, t.hSync},
                          {"H_BP", vtc::H_BP::offset, t.hBackPorch},
                          {"V_ACTIVE", vtc::V_ACTIVE::offset, t.vActive},
                          {"V_FP", vtc::V_FP::offset, t.vFrontPorch},
                          {"V_SYNC", vtc::V_SYNC::offset, t.vSync},
                          {"V_BP", vtc::V_BP::offset, t.vBackPorch},
                          {"PIXEL_CLOCK_KHZ", vtc::PIXEL_CLOCK_KHZ::offset, t.pixelClockKhz}};
    for (const auto& item : items)
        if (auto s = window_.write32(item.offset, item.value); !s)
            return fail(s.error().context(window_.name() + " " + item.name + ": "));
    const std::uint32_t polarity =
        vtc::POLARITY::HSYNC::make(t.hsyncPositive ? 1 : 0) |
        vtc::POLARITY::VSYNC::make(t.vsyncPositive ? 1 : 0) |
        vtc::POLARITY::DE::make(vtc::POLARITY::DE::ACTIVE_HIGH);
    if (auto s = window_.write32(vtc::POLARITY::offset, polarity); !s)
        return fail(s.error().context(window_.name() + " POLARITY: "));
    const std::uint32_t hTotal = t.hActive + t.hFrontPorch + t.hSync + t.hBackPorch;
    const std::uint32_t vTotal = t.vActive + t.vFrontPorch + t.vSync + t.vBackPorch;
    auto h = window_.read32(vtc::H_TOTAL::offset);
    auto v = window_.read32(vtc::V_TOTAL::offset);
    if (!h || !v)
        return fail((!h ? h.error() : v.error()).context(window_.name() + " totals: "));
    if (*h != hTotal || *v != vTotal)
        return fail(Errc::mismatch, window_.name() + ": H_TOTAL/V_TOTAL read back " +
                                        std::to_string(*h) + "x" + std::to_string(*v) +
                                        ", the timing sums to " + std::to_string(hTotal) + "x" +
                                        std::to_string(vTotal));
    const auto deadline = clock_.now() + lockTimeout;
    for (;;) {
        auto st = status();
        if (!st)
            return fail(st.error());
        if (st->locked)
            return ok();
        if (clock_.now() >= deadline)
            return fail(Errc::timeout,
                        window_.name() + ": pixel clock synthesiser did not lock to " +
                            std::to_string(t.pixelClockKhz) + " kHz within 50 ms (STATUS.LOCKED)");
        clock_.sleepFor(std::chrono::milliseconds(1));
    }
}

Status VtcDriver::start()
{
    return window_.update32(vtc::CTRL::offset, vtc::CTRL::ENABLE::mask, vtc::CTRL::ENABLE::make(1));
}

Status VtcDriver::stop()
{
    return window_.update32(vtc::CTRL::offset, vtc::CTRL::ENABLE::mask, 0);
}

Result<VtcStatus> VtcDriver::status()
{
    auto ctrl = window_.read32(vtc::CTRL::offset);
    auto st = window_.read32(vtc::STATUS::offset);
    auto frames = window_.read32(vtc::FRAME_COUNT::offset);
    if (!ctrl || !st || !frames)
        return fail(Error(Errc::io, window_.name() + ": status registers unreadable"));
    return VtcStatus{vtc::CTRL::ENABLE::get(*ctrl) != 0, vtc::STATUS::LOCKED::get(*st) != 0,
                     vtc::STATUS::IN_VBLANK::get(*st) != 0, *frames};
}

} // namespace camhead::drivers
