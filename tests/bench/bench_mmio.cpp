// The cost of a checked register access, against the unchecked volatile load a
// hand-written driver does on its mmap'ed window.
//
//   mmio.read32.emu_register_file    EmuMmioWindow + RegisterFileModel (the
//                                    emulated IP core the tests run against;
//                                    access log off) vs a raw volatile read
//   mmio.read32.checked_memory       MmioWindow::read32 over a plain
//                                    memory-backed window: the bounds and
//                                    alignment check plus the virtual call alone
//   mmio.read32.linux_mapped_window  the Linux backend (MappedWindow, as used for
//                                    UIO and /dev/mem) over a memfd mapping
#include "bench_pair.hpp"

#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/hal/linux/mapped_region.hpp"
#include "camhead/hal/linux/mapped_window.hpp"
#include "camhead/hal/mmio.hpp"
#include "camhead/regs/regmap.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace camhead;

constexpr std::uint64_t kPhysBase = 0x43c00000;

// The baseline of every entry: one volatile 32-bit load from a plain array,
// the register offset opaque to the compiler.
void rawVolatileRead(benchmark::State& state, std::uint64_t offset)
{
    alignas(64) static std::array<std::uint32_t, 1024> words{};
    volatile std::uint32_t* base = words.data();
    for (auto _ : state) {
        benchmark::DoNotOptimize(offset);
        std::uint32_t value = base[offset / 4];
        benchmark::DoNotOptimize(value);
    }
}

void checkedReads(benchmark::State& state, hal::MmioWindow& window, std::uint64_t offset)
{
    for (auto _ : state) {
        benchmark::DoNotOptimize(offset);
        auto value = window.read32(offset);
        if (!value) {
            state.SkipWithError(value.error().describe().c_str());
            break;
        }
        benchmark::DoNotOptimize(*value);
    }
}

// A window over ordinary memory: every access one volatile load/store, as the
// mmap'ed backends do, so what it adds over the baseline is the HAL's check.
class MemoryWindow final : public hal::MmioWindow {
public:
    explicit MemoryWindow(std::uint64_t size)
        : MmioWindow("mem0", size, kPhysBase), words_(static_cast<std::size_t>(size / 4))
    {
    }

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override
    {
        return static_cast<volatile std::uint32_t*>(words_.data())[offset / 4];
    }
    Status doWrite32(std::uint64_t offset, std::uint32_t value) override
    {
        static_cast<volatile std::uint32_t*>(words_.data())[offset / 4] = value;
        return ok();
    }

    std::vector<std::uint32_t> words_;
};

// The IP core the emulated entry reads: the real sysid core of the first PL
// design (its SCRATCH register, rw, no side effects), so the number follows
// the register file model the tests use.
struct EmuTarget {
    const regs::IpCore* ip;
    std::uint64_t offset;
};

EmuTarget emuTarget()
{
    const regs::Design* design = regs::findDesign("panohead");
    const regs::IpCore* ip = design ? design->findIpCore("sysid") : nullptr;
    const regs::Register* reg = ip ? ip->findRegister("SCRATCH") : nullptr;
    if (!reg) {
        std::fprintf(stderr, "bench_mmio: panohead sysid.SCRATCH not found in the register maps\n");
        std::exit(1);
    }
    return {ip, reg->offset};
}

void registerAll()
{
    const EmuTarget target = emuTarget();

    bench::registerPair(
        "mmio.read32.emu_register_file", "raw volatile read",
        [target](benchmark::State& state) {
            hal::emu::RegisterFileModel model("sysid", *target.ip);
            hal::emu::EmuMmioWindow window("sysid", target.ip->windowSize, kPhysBase, model);
            window.setLogging(false);
            checkedReads(state, window, target.offset);
        },
        [target](benchmark::State& state) { rawVolatileRead(state, target.offset); });

    constexpr std::uint64_t offset = 0x40;
    bench::registerPair(
        "mmio.read32.checked_memory", "raw volatile read",
        [](benchmark::State& state) {
            MemoryWindow window(0x1000);
            checkedReads(state, window, offset);
        },
        [](benchmark::State& state) { rawVolatileRead(state, offset); });

    bench::registerPair(
        "mmio.read32.linux_mapped_window", "raw volatile read",
        [](benchmark::State& state) {
            const int fd = memfd_create("bench_mmio", MFD_CLOEXEC);
            if (fd < 0 || ftruncate(fd, 0x1000) != 0) {
                state.SkipWithError("memfd_create/ftruncate failed");
                return;
            }
            auto region = hal::linux::MappedRegion::map(fd, 0, 0x1000, "bench_mmio");
            close(fd);
            if (!region) {
                state.SkipWithError(region.error().describe().c_str());
                return;
            }
            auto window = hal::linux::MappedWindow::create("mapped0", std::move(*region), kPhysBase);
            if (!window) {
                state.SkipWithError(window.error().describe().c_str());
                return;
            }
            checkedReads(state, **window, offset);
        },
        [](benchmark::State& state) { rawVolatileRead(state, offset); });
}

} // namespace

int main(int argc, char** argv)
{
    registerAll();
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv))
        return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
