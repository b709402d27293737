// Flow IP through its driver on the emulated core: golden-model agreement, state, errors, counters.
#include "camhead/drivers/flow.hpp"
#include "camhead/flow/flow_filter.hpp"
#include "camhead/hal/emu/flow_model.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/regs/regmap.hpp"
#include "flow_fixtures.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

using namespace camhead;
using namespace camhead::hal::emu;
using camhead::flow::test::Texture;

namespace {

constexpr int W = 96, H = 64;
constexpr hal::Nanos timeout{1'000'000};

struct Rig {
    EmuMemory memory{0x1000'0000, 8u << 20};
    EmuDmaAllocator dma{memory, 64};
    int irqs = 0;
    FlowModel model{"flow0", *regs::findDesign("panohead")->findIpCore("flow"), memory, 4096, 2048,
                    [this] { ++irqs; }};
    EmuMmioWindow window{"flow0", 0x10000, 0x43cd'0000, model};
    drivers::FlowDriver driver{window, nullptr};
    std::unique_ptr<hal::DmaBuffer> in = dma.allocate(std::size_t(W) * H * 3, "flow-in").value();
    std::unique_ptr<hal::DmaBuffer> out = dma.allocate(std::size_t(W) * 4 * H, "flow-out").value();

    // Writes a grey frame as RGB888 into the input buffer.
    void put(const std::vector<std::uint8_t>& grey)
    {
        for (std::size_t i = 0; i < grey.size(); ++i)
            std::memset(in->cpu() + 3 * i, grey[i], 3);
    }
    Status frame(const std::vector<std::uint8_t>& grey)
    {
        put(grey);
        return driver.process({in->busAddress(), W * 3, drivers::FlowPixel::rgb888}, timeout);
    }
};

drivers::FlowConfig configFor(const flow::Params& p)
{
    drivers::FlowConfig c;
    c.width = W;
    c.height = H;
    c.border = unsigned(p.border);
    c.iterations = unsigned(p.iterations);
    c.propagateDeltas = p.propagateDeltas;
    for (const auto& l : p.levels)
        c.levels.push_back({l.gamma, l.maxflow, unsigned(l.smoothIterations)});
    return c;
}

} // namespace

TEST_CASE("The flow core through its driver matches the fixed-point golden model", "[flow][ip]")
{
    Rig rig;
    const flow::Params p = flow::Params::forMaxflow(4, 2);
    REQUIRE(rig.driver.configure(configFor(p)));
    REQUIRE(rig.driver.setOutput(*rig.out));
    auto golden = flow::FixedFlowFilter::create(W, H, p);
    REQUIRE(golden);
    const Texture tex(11);
    for (int k = 0; k < 8; ++k) {
        const auto grey = tex.frame(W, H, 0.9 * k, -0.5 * k);
        REQUIRE(rig.frame(grey));
        REQUIRE(golden->push(grey, W));
    }
    auto got = rig.driver.readFlow();
    REQUIRE(got);
    double maxDiff = 0, meanU = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const std::size_t i = std::size_t(y) * W + x;
            // Q10 to s9.6 rounds half up, as the core does
            const double gu = ((golden->flowU().at(x, y) + 8) >> 4) / 64.0;
            const double gv = ((golden->flowV().at(x, y) + 8) >> 4) / 64.0;
            maxDiff = std::max({maxDiff, std::abs(got->u[i] - gu), std::abs(got->v[i] - gv)});
            meanU += got->u[i];
        }
    meanU /= W * H;
    INFO("max |IP - golden| " << maxDiff << " px, mean u " << meanU);
    CHECK(maxDiff == 0.0);
    CHECK(std::abs(meanU - 0.9) < 0.2);  // and it is a real flow
    CHECK(rig.driver.primed().value());
    auto perf = rig.driver.perf();
    REQUIRE(perf);
    CHECK(perf->frames == 8);
    CHECK(perf->ddrReadBytes == W * H * 3);
    CHECK(perf->ddrWriteBytes == W * H * 4);
    CHECK(perf->cycles > W * H);
    CHECK(rig.irqs == 8);
}

TEST_CASE("Clearing the state makes the next frame prime with zero flow", "[flow][ip]")
{
    Rig rig;
    REQUIRE(rig.driver.configure(configFor(flow::Params::forMaxflow(2, 2))));
    REQUIRE(rig.driver.setOutput(*rig.out));
    const Texture tex(12);
    REQUIRE(rig.frame(tex.frame(W, H, 0, 0)));
    REQUIRE(rig.frame(tex.frame(W, H, 1, 0)));
    CHECK(std::abs(rig.driver.readFlow()->u[std::size_t(H / 2) * W + W / 2]) > 0.05f);
    REQUIRE(rig.driver.clearState());
    CHECK_FALSE(rig.driver.primed().value());
    REQUIRE(rig.frame(tex.frame(W, H, 2, 0)));
    const auto flow = rig.driver.readFlow().value();
    for (float u : flow.u)
        REQUIRE(u == 0.0f);
}

TEST_CASE("The driver refuses parameters the registers cannot hold, naming the field", "[flow][ip]")
{
    Rig rig;
    auto c = configFor(flow::Params::forMaxflow(2, 2));
    c.levels[1].maxflow = 100;
    auto s = rig.driver.configure(c);
    REQUIRE_FALSE(s);
    CHECK(s.error().message().find("level 1: LEVEL_PARAMS.MAXFLOW") != std::string::npos);
    c = configFor(flow::Params::forMaxflow(2, 2));
    c.levels.resize(7, c.levels[0]);
    CHECK(rig.driver.configure(c).error().message().find("LEVELS.COUNT 7") != std::string::npos);
    c = configFor(flow::Params::forMaxflow(2, 2));
    REQUIRE(rig.driver.configure(c));
    auto small = rig.dma.allocate(64, "tiny").value();
    CHECK(rig.driver.setOutput(*small).error().message().find("OUT_ADDR buffer 'tiny'") != std::string::npos);
    CHECK(rig.driver.process({rig.in->busAddress(), W * 3, drivers::FlowPixel::rgb888}, timeout)
              .error()
              .message()
              .find("set the output buffer") != std::string::npos);
}

TEST_CASE("The core stops on a bad geometry, format or buffer with its error code", "[flow][ip]")
{
    Rig rig;
    auto c = configFor(flow::Params::forMaxflow(2, 4)); // 4 levels need 64 pixels a side
    c.height = 40;
    REQUIRE(rig.driver.configure(c));
    REQUIRE(rig.driver.setOutput(*rig.out));
    auto s = rig.driver.process({rig.in->busAddress(), W * 3, drivers::FlowPixel::rgb888}, timeout);
    REQUIRE_FALSE(s);
    CHECK(s.error().code() == Errc::refused);
    CHECK(s.error().message().find("BAD_GEOMETRY") != std::string::npos);
    CHECK(rig.model.lastError().find("SIZE 96x40") != std::string::npos);

    REQUIRE(rig.driver.configure(configFor(flow::Params::forMaxflow(2, 2))));
    s = rig.driver.process({0x0100'0000, W * 3, drivers::FlowPixel::rgb888}, timeout); // not DDR
    REQUIRE_FALSE(s);
    CHECK(s.error().message().find("DDR_READ") != std::string::npos);
    s = rig.driver.process({rig.in->busAddress(), W * 3, drivers::FlowPixel(2)}, timeout);
    REQUIRE_FALSE(s);
    CHECK(s.error().message().find("BAD_FORMAT") != std::string::npos);
    CHECK(rig.model.lastError().find("IN_FORMAT.PIXEL 2") != std::string::npos);
}

TEST_CASE("Mono and XRGB inputs give the same flow as RGB of the same grey", "[flow][ip]")
{
    const Texture tex(13);
    auto run = [&](drivers::FlowPixel pixel, std::size_t bpp) {
        Rig rig;
        REQUIRE(rig.driver.configure(configFor(flow::Params::forMaxflow(2, 2))));
        REQUIRE(rig.driver.setOutput(*rig.out));
        auto buf = rig.dma.allocate(std::size_t(W) * H * 4, "in").value();
        for (int k = 0; k < 3; ++k) {
            const auto grey = tex.frame(W, H, 0.5 * k, 0.25 * k);
            for (std::size_t i = 0; i < grey.size(); ++i)
                for (std::size_t b = 0; b < bpp; ++b)
                    buf->cpu()[i * bpp + b] = grey[i];
            REQUIRE(rig.driver.process({buf->busAddress(), std::uint32_t(W * bpp), pixel}, timeout));
        }
        return rig.driver.readFlow().value().u;
    };
    const auto mono = run(drivers::FlowPixel::mono8, 1);
    CHECK(run(drivers::FlowPixel::rgb888, 3) == mono);
    CHECK(run(drivers::FlowPixel::xrgb8888, 4) == mono);
}
