// Emulated DDR: DMA buffers with bus addresses that models can reach.
#include "camhead/hal/emu/memory.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;

TEST_CASE("a DMA buffer is visible to models at its bus address", "[emu][memory]")
{
    EmuMemory memory(0x1000'0000, 16 << 20);
    EmuDmaAllocator allocator(memory);
    auto buffer = allocator.allocate(8192, "lut");
    REQUIRE(buffer);
    CHECK((*buffer)->busAddress() == 0x1000'0000);
    (*buffer)->cpu()[100] = 0x5a;
    auto view = memory.map((*buffer)->busAddress() + 100, 1);
    REQUIRE(view);
    CHECK((*view)[0] == 0x5a);
    CHECK((*buffer)->syncForDevice(0, 8192));
    CHECK((*buffer)->syncForDevice(4096, 8192).error().code() == Errc::out_of_window);
}

TEST_CASE("allocations are aligned, disjoint and reused after release", "[emu][memory]")
{
    EmuMemory memory(0x1000'0000, 1 << 20);
    EmuDmaAllocator allocator(memory);
    auto a = allocator.allocate(100, "a");
    auto b = allocator.allocate(5000, "b");
    REQUIRE(a);
    REQUIRE(b);
    CHECK((*b)->busAddress() == 0x1000'1000);
    const auto reused = (*a)->busAddress();
    a->reset();
    auto c = allocator.allocate(4096, "c");
    REQUIRE(c);
    CHECK((*c)->busAddress() == reused);
    CHECK(memory.bytesAllocated() == 5000 + 4096);
}

TEST_CASE("running out of emulated DDR is a clear error", "[emu][memory]")
{
    EmuMemory memory(0x1000'0000, 1 << 20);
    EmuDmaAllocator allocator(memory);
    auto big = allocator.allocate(2 << 20, "framebuffer0");
    REQUIRE_FALSE(big);
    CHECK(big.error().code() == Errc::no_memory);
    CHECK(big.error().message().find("framebuffer0: emulated DDR: no room for 2097152 bytes") == 0);
}

TEST_CASE("models cannot reach outside emulated DDR", "[emu][memory]")
{
    EmuMemory memory(0x1000'0000, 1 << 20);
    CHECK(memory.map(0x0fff'fff0, 16).error().code() == Errc::out_of_window);
    CHECK(memory.map(0x1000'0000 + (1 << 20) - 8, 16).error().code() == Errc::out_of_window);
    CHECK(memory.map(0x1000'0000 + (1 << 20) - 16, 16));
}
