// The Verilator co-simulation backend: camrx and stitcher windows on verilated RTL, their AXI4
// masters on the emulated DDR (verilator_backend.hpp).
#include "camhead/platform/rtl/verilator_backend.hpp"

#include "Vcamrx.h"
#include "Vstitcher.h"
#include "verilated.h"

#include "camhead/board/board.hpp"
#include "camhead/hal/rtl/axi4_read_slave.hpp"
#include "camhead/hal/rtl/axi4_write_slave.hpp"
#include "camhead/hal/rtl/axi_lite_window.hpp"
#include "camhead/hal/rtl/ddr_model.hpp"
#include "camhead/hal/rtl/emu_ddr.hpp"
#include "camhead/regs/panohead/camrx.hpp"
#include "camhead/regs/panohead/stitcher.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

namespace camhead::platform::rtl {

namespace {

namespace cx = regs::panohead::camrx;
namespace st = regs::panohead::stitcher;
using Clock = std::chrono::steady_clock;

// What the backend reports in summary(): per IP type, cores, cycles, runs, wall time.
struct Tally {
    int cores = 0;
    std::uint64_t cycles = 0, runs = 0, pixels = 0;
    std::uint64_t cacheHits = 0, cacheMisses = 0; // stitcher: source-cache lookups (8-byte words)
    std::uint64_t ddrBytes = 0;                   // stitcher: read and written on its ports
    Clock::duration wall{};
};

// A verilated core behind its AXI4-Lite window.
template <typename Top> struct Verilated {
    std::unique_ptr<VerilatedContext> context = std::make_unique<VerilatedContext>();
    std::unique_ptr<Top> top = std::make_unique<Top>(context.get());
    hal::rtl::AxiLiteWindow<Top> bus;
    explicit Verilated(const regs::Instance& instance, std::uint64_t timeoutTicks = 256)
        : bus(std::string(instance.name), *top, instance.size, instance.base, timeoutTicks)
    {
    }
    ~Verilated() { top->final(); }
};

// camrx: frames into its AXI4-Stream input at one pixel a clock (tready is always 1).
class CamrxCore final : public hal::rtl::CosimCore {
public:
    CamrxCore(const hal::rtl::CoreSite& site, Tally& tally, hal::rtl::DdrModel* model)
        : core_(site.instance), ddr_(*core_.top, hal::rtl::emuDdrWriter(site.memory), 1), model_(model), tally_(tally)
    {
        ++tally_.cores;
        auto& top = *core_.top;
        top.frame_start = 0;
        top.s_axis_tvalid = 0;
        top.s_axis_tdata = 0;
        top.s_axis_tuser = 0;
        top.s_axis_tlast = 0;
        ddr_.setStalls(0, 0, 0);
        ddr_.attach(model_);
        core_.bus.onTick([this] { afterEdge(); });
        core_.bus.reset();
    }

    hal::MmioWindow& window() override { return core_.bus; }
    std::uint64_t cycles() const override { return core_.bus.ticks(); }

    Status receive(const hal::emu::RawFrame& frame) override
    {
        const auto started = Clock::now();
        const std::uint64_t ticks0 = core_.bus.ticks();
        auto status = take(frame);
        tally_.cycles += core_.bus.ticks() - ticks0;
        tally_.wall += Clock::now() - started;
        ++tally_.runs;
        tally_.pixels += std::uint64_t(frame.width) * std::uint64_t(frame.height);
        return status;
    }

private:
    Result<std::uint32_t> reg(std::uint32_t offset) { return core_.bus.read32(offset); }

    Status take(const hal::emu::RawFrame& frame)
    {
        auto ctrl = reg(cx::CTRL::offset);
        auto count = reg(cx::FRAME_COUNT::offset);
        auto flags = reg(cx::ERR_FLAGS::offset);
        if (!ctrl || !count || !flags)
            return fail(!ctrl ? ctrl.error() : !count ? count.error() : flags.error());
        if (!cx::CTRL::ENABLE::get(*ctrl))
            return fail(Errc::refused, core_.bus.name() + ": frame dropped, receiver disabled");
        // The frame trigger (a test-pattern frame starts on it), then the sensor's pixels.
        core_.top->frame_start = 1;
        core_.bus.tick();
        core_.top->frame_start = 0;
        beats_.clear();
        beats_.reserve(frame.pixels.size());
        for (int y = 0; y < frame.height; ++y)
            for (int x = 0; x < frame.width; ++x)
                beats_.push_back({frame.pixels[std::size_t(y) * std::size_t(frame.width) + std::size_t(x)],
                                  x == 0 && y == 0, x == frame.width - 1});
        next_ = 0;
        while (next_ < beats_.size())
            core_.bus.run(256);
        // The last lines: demosaic, bursts, responses; then published or flagged.
        const std::uint64_t guard = std::uint64_t(frame.width) * 40 + 4096;
        for (std::uint64_t waited = 0; waited < guard; waited += 128) {
            core_.bus.run(128);
            auto nowCount = reg(cx::FRAME_COUNT::offset);
            auto nowFlags = reg(cx::ERR_FLAGS::offset);
            if (!nowCount || !nowFlags)
                return fail(!nowCount ? nowCount.error() : nowFlags.error());
            if (*nowFlags & ~*flags)
                return fail(Errc::mismatch, core_.bus.name() + ": frame dropped, ERR_FLAGS " + hex(*nowFlags, 8));
            if (*nowCount != *count && ddr_.idle())
                return ok();
        }
        return fail(Errc::timeout, core_.bus.name() + ": frame not published within " + std::to_string(guard) +
                                       " cycles of its last pixel");
    }

    void afterEdge()
    {
        auto& top = *core_.top;
        if (beatTaken_)
            ++next_;
        if (next_ < beats_.size()) {
            top.s_axis_tvalid = 1;
            top.s_axis_tdata = beats_[next_].data;
            top.s_axis_tuser = beats_[next_].user;
            top.s_axis_tlast = beats_[next_].last;
        } else {
            top.s_axis_tvalid = 0;
            top.s_axis_tuser = 0;
            top.s_axis_tlast = 0;
        }
        if (model_)
            model_->step();
        ddr_.afterEdge(); // evaluates the model with every input of the next edge
        beatTaken_ = top.s_axis_tvalid && top.s_axis_tready;
    }

    struct Beat {
        std::uint16_t data;
        bool user, last;
    };
    Verilated<Vcamrx> core_;
    hal::rtl::Axi4WriteSlave<Vcamrx> ddr_;
    hal::rtl::DdrModel* model_;
    Tally& tally_;
    std::vector<Beat> beats_;
    std::size_t next_ = 0;
    bool beatTaken_ = false;
};

// stitcher: a write of CTRL.START runs the frame to its end inside the write; the irq line
// then raises the instance's HAL event.
class StitcherCore final : public hal::rtl::CosimCore {
public:
    StitcherCore(const hal::rtl::CoreSite& site, Tally& tally, hal::rtl::DdrModel* model)
        : core_(site.instance), reader_(*core_.top, hal::rtl::emuDdrReader(site.memory), 2),
          writer_(*core_.top, hal::rtl::emuDdrWriter(site.memory), 3), window_(*this, site.instance), raiseIrq_(site.raiseIrq),
          model_(model), tally_(tally)
    {
        ++tally_.cores;
        // with the board's DDR model its latency, else the fixed one
        reader_.setStalls(0, model_ ? 0 : kDdrLatencyCycles, 0);
        writer_.setStalls(0, 0, 0);
        reader_.attach(model_);
        writer_.attach(model_);
        core_.bus.onTick([this] {
            if (model_)
                model_->step();
            reader_.afterEdge();
            writer_.afterEdge();
        });
        core_.bus.reset();
    }

    hal::MmioWindow& window() override { return window_; }
    std::uint64_t cycles() const override { return core_.bus.ticks(); }

private:
    // The window the driver sees: the core's bus, and the frame run at a START.
    class Window final : public hal::MmioWindow {
    public:
        Window(StitcherCore& core, const regs::Instance& instance)
            : MmioWindow(std::string(instance.name), instance.size, instance.base), core_(core)
        {
        }

    private:
        Result<std::uint32_t> doRead32(std::uint64_t offset) override { return core_.core_.bus.read32(offset); }
        Status doWrite32(std::uint64_t offset, std::uint32_t value) override
        {
            if (auto s = core_.core_.bus.write32(offset, value); !s)
                return s;
            if (offset == st::CTRL::offset && st::CTRL::START::get(value))
                return core_.runFrame();
            return ok();
        }
        StitcherCore& core_;
    };

    Status runFrame()
    {
        const auto started = Clock::now();
        const std::uint64_t ticks0 = core_.bus.ticks();
        auto width = core_.bus.read32(st::OUT_WIDTH::offset);
        auto height = core_.bus.read32(st::OUT_HEIGHT::offset);
        // A hung core must end, a slow frame must not: the budget grows with the frame's work
        // (pixels x K contributions, at most ~300 cycles each measured with HDR and Gaussian).
        auto lutK = core_.bus.read32(st::LUT_K::offset);
        const std::uint64_t work = std::uint64_t(width ? *width : 0) * std::uint64_t(height ? *height : 0) *
                                   std::max<std::uint64_t>(1, lutK ? st::LUT_K::K::get(*lutK) : 1);
        const std::uint64_t maxCycles = std::max(kMinMaxCycles, work * kCyclesPerContribution);
        Status result = ok();
        for (std::uint64_t waited = 0;; waited += 1024) {
            if (waited > maxCycles) {
                result = fail(Errc::timeout, window_.name() + ": frame not finished within " +
                                                 std::to_string(maxCycles) + " simulated cycles");
                break;
            }
            core_.bus.run(1024);
            auto status = core_.bus.read32(st::STATUS::offset);
            if (!status) {
                result = fail(status.error());
                break;
            }
            if (!st::STATUS::BUSY::get(*status) && reader_.idle() && writer_.idle())
                break;
        }
        tally_.cycles += core_.bus.ticks() - ticks0;
        tally_.wall += Clock::now() - started;
        ++tally_.runs;
        tally_.ddrBytes += reader_.bytes() + writer_.beats() * 8 - ddrBytes_;
        ddrBytes_ = reader_.bytes() + writer_.beats() * 8;
        if (width && height)
            tally_.pixels += std::uint64_t(*width) * *height;
        tally_.cacheHits += core_.top->dbg_cache_hits; // per frame: cleared at its start
        tally_.cacheMisses += core_.top->dbg_cache_misses;
        if (core_.top->irq && raiseIrq_)
            raiseIrq_();
        return result;
    }

    static constexpr std::uint64_t kMinMaxCycles = 400'000'000;
    static constexpr std::uint64_t kCyclesPerContribution = 1000;
    Verilated<Vstitcher> core_;
    hal::rtl::Axi4ReadSlave<Vstitcher> reader_;
    hal::rtl::Axi4WriteSlave<Vstitcher> writer_;
    Window window_;
    std::function<void()> raiseIrq_;
    hal::rtl::DdrModel* model_;
    Tally& tally_;
    std::uint64_t ddrBytes_ = 0; // read and written so far
};

class VerilatorBackend final : public hal::rtl::CosimBackend {
public:
    Result<std::unique_ptr<hal::rtl::CosimCore>> make(const hal::rtl::CoreSite& site) override
    {
        const std::string_view ip = site.instance.ip->name;
        const auto types = board::cosimulatedIpTypes(board::Board::Cosim::verilator);
        if (std::find(types.begin(), types.end(), ip) == types.end())
            return std::unique_ptr<hal::rtl::CosimCore>(); // a model's window
        // one DDR for every core (they run one after another, so they never contend)
        if (site.ddr && !ddr_)
            ddr_ = std::make_unique<hal::rtl::DdrModel>(*site.ddr);
        if (ip == "camrx")
            return std::unique_ptr<hal::rtl::CosimCore>(std::make_unique<CamrxCore>(site, camrx_, ddr_.get()));
        if (ip == "stitcher")
            return std::unique_ptr<hal::rtl::CosimCore>(std::make_unique<StitcherCore>(site, stitcher_, ddr_.get()));
        return fail(Errc::unsupported, "the verilator backend lists " + std::string(ip) + " as co-simulated but has no core for it");
    }

    std::string summary() const override
    {
        const double hz = 100e6;
        auto line = [hz](const char* name, const Tally& t, const char* per) {
            const double wall = std::chrono::duration<double>(t.wall).count();
            char text[320];
            std::snprintf(text, sizeof text,
                          "%s: %d core%s, %llu runs, %llu cycles (%.3f ms at 100 MHz), %.2f s wall, %.2f Mcycles/s, "
                          "%.3f cycles per %s",
                          name, t.cores, t.cores == 1 ? "" : "s", static_cast<unsigned long long>(t.runs),
                          static_cast<unsigned long long>(t.cycles), double(t.cycles) / hz * 1e3, wall,
                          wall > 0 ? double(t.cycles) / wall / 1e6 : 0.0,
                          t.pixels ? double(t.cycles) / double(t.pixels) : 0.0, per);
            return std::string(text);
        };
        const std::uint64_t lookups = stitcher_.cacheHits + stitcher_.cacheMisses;
        char cache[96];
        std::snprintf(cache, sizeof cache, ", source cache %.1f %% hits of %llu lookups",
                      lookups ? 100.0 * double(stitcher_.cacheHits) / double(lookups) : 0.0,
                      static_cast<unsigned long long>(lookups));
        char ddr[192];
        if (ddr_) {
            const auto& t = ddr_->timing();
            std::snprintf(ddr, sizeof ddr,
                          "; DDR model (board memory.ddr): %.1f B/cycle shared, read latency %u cycles, write response "
                          "%u, %u bursts outstanding a port; stitcher %.2f B/cycle used",
                          t.bytesPerCycle, t.readLatency, t.writeResponseLatency, t.outstanding,
                          stitcher_.cycles ? double(stitcher_.ddrBytes) / double(stitcher_.cycles) : 0.0);
        } else {
            std::snprintf(ddr, sizeof ddr, "; DDR: no board memory.ddr, every read burst answered after %u cycles",
                          kDdrLatencyCycles);
        }
        return "rtl co-simulation (verilator): " + line("camrx", camrx_, "input pixel") + "; " +
               line("stitcher", stitcher_, "output pixel") + cache + ddr;
    }

private:
    Tally camrx_, stitcher_;
    std::unique_ptr<hal::rtl::DdrModel> ddr_; // the cores hold a pointer: the head destroys them first
};

} // namespace

std::unique_ptr<hal::rtl::CosimBackend> makeVerilatorBackend() { return std::make_unique<VerilatorBackend>(); }

} // namespace camhead::platform::rtl
