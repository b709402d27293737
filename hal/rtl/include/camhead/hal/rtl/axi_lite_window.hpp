// The RTL backend of the HAL: an MmioWindow whose reads and writes are AXI4-Lite
// transactions on a Verilator model of a PL core, clocked one tick at a time. The unchanged
// drivers then program the RTL exactly as they program a board or the C++ models.
//
// `Top` is a Verilated module with the AXI4-Lite slave ports the generated register banks
// have (aclk, aresetn, s_axi_*; tools/regmap/regmap_sv.py). Responses map like the emulated
// register file's: OKAY -> ok, SLVERR/DECERR -> Errc::refused; a handshake that does not
// complete within `timeoutTicks` -> Errc::timeout.
#pragma once

#include "camhead/hal/mmio.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>

namespace camhead::hal::rtl {

template <typename Top> class AxiLiteWindow final : public MmioWindow {
public:
    AxiLiteWindow(std::string name, Top& top, std::uint64_t size, std::uint64_t physBase,
                  std::uint64_t timeoutTicks = 64)
        : MmioWindow(std::move(name), size, physBase), top_(top), timeoutTicks_(timeoutTicks)
    {
        idle();
    }

    // One rising clock edge (the model is evaluated on both levels).
    void tick()
    {
        top_.aclk = 0;
        if (onClock_)
            onClock_(false);
        top_.eval();
        top_.aclk = 1;
        if (onClock_)
            onClock_(true);
        top_.eval();
        ++ticks_;
        if (onTick_)
            onTick_();
    }
    void run(std::uint64_t ticks)
    {
        for (std::uint64_t i = 0; i < ticks; ++i)
            tick();
    }
    // Synchronous reset: aresetn low for `ticks` edges.
    void reset(std::uint64_t ticks = 4)
    {
        top_.aresetn = 0;
        idle();
        run(ticks);
        top_.aresetn = 1;
        tick();
    }
    std::uint64_t ticks() const { return ticks_; }
    // Called after every edge: a test samples outputs (irq, fsync_out) there.
    void onTick(std::function<void()> callback) { onTick_ = std::move(callback); }
    // Called with aclk's new level before each evaluation: a test drives the core's other
    // clocks there (a pixel clock in step with aclk, or a divided one).
    void onClock(std::function<void(bool level)> callback) { onClock_ = std::move(callback); }

private:
    void idle()
    {
        top_.s_axi_awvalid = 0;
        top_.s_axi_wvalid = 0;
        top_.s_axi_bready = 0;
        top_.s_axi_arvalid = 0;
        top_.s_axi_rready = 0;
        top_.eval();
    }

    Status response(unsigned resp, const char* what, std::uint64_t offset)
    {
        if (resp == 0)
            return ok();
        return fail(Errc::refused, name() + ": " + what + " of offset " + hex(offset, 3) +
                                       (resp == 2 ? " answered SLVERR" : " answered DECERR"));
    }

    Result<std::uint32_t> doRead32(std::uint64_t offset) override
    {
        top_.s_axi_araddr = static_cast<std::remove_reference_t<decltype(top_.s_axi_araddr)>>(offset);
        top_.s_axi_arvalid = 1;
        top_.s_axi_rready = 1;
        std::uint64_t waited = 0;
        for (bool addressTaken = false; !addressTaken; ++waited) {
            if (waited > timeoutTicks_)
                return timedOut("read address", offset);
            top_.eval();
            addressTaken = top_.s_axi_arready;
            tick();
        }
        top_.s_axi_arvalid = 0;
        for (; !top_.s_axi_rvalid; ++waited) {
            if (waited > timeoutTicks_)
                return timedOut("read data", offset);
            tick();
        }
        const std::uint32_t data = top_.s_axi_rdata;
        const unsigned resp = top_.s_axi_rresp;
        tick(); // RVALID && RREADY: the beat is taken
        idle();
        if (auto status = response(resp, "read", offset); !status)
            return fail(status.error());
        return data;
    }

    Status doWrite32(std::uint64_t offset, std::uint32_t value) override
    {
        top_.s_axi_awaddr = static_cast<std::remove_reference_t<decltype(top_.s_axi_awaddr)>>(offset);
        top_.s_axi_wdata = value;
        top_.s_axi_wstrb = 0xf;
        top_.s_axi_awvalid = 1;
        top_.s_axi_wvalid = 1;
        top_.s_axi_bready = 1;
        std::uint64_t waited = 0;
        while (top_.s_axi_awvalid || top_.s_axi_wvalid) {
            if (++waited > timeoutTicks_)
                return fail(timedOut("write address/data", offset).error());
            top_.eval();
            const bool awTaken = top_.s_axi_awvalid && top_.s_axi_awready;
            const bool wTaken = top_.s_axi_wvalid && top_.s_axi_wready;
            tick();
            if (awTaken)
                top_.s_axi_awvalid = 0;
            if (wTaken)
                top_.s_axi_wvalid = 0;
        }
        for (; !top_.s_axi_bvalid; ++waited) {
            if (waited > timeoutTicks_)
                return fail(timedOut("write response", offset).error());
            tick();
        }
        const unsigned resp = top_.s_axi_bresp;
        tick();
        idle();
        return response(resp, "write", offset);
    }

    std::unexpected<Error> timedOut(const char* what, std::uint64_t offset)
    {
        idle();
        return fail(Errc::timeout, name() + ": no AXI4-Lite " + std::string(what) +
                                       " handshake for offset " + hex(offset, 3) + " within " +
                                       std::to_string(timeoutTicks_) + " ticks");
    }

    Top& top_;
    std::uint64_t timeoutTicks_;
    std::uint64_t ticks_ = 0;
    std::function<void()> onTick_;
    std::function<void(bool)> onClock_;
};

} // namespace camhead::hal::rtl
