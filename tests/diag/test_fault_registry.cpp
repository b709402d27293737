// The one fault registry (camheadd --inject, camhead-diag --emu-fault) and the capabilities
// the emulated head offers through Platform, without a cast to the emulator.
#include "camhead/board/board.hpp"
#include "camhead/platform/capabilities.hpp"
#include "camhead/platform/faults.hpp"
#include "camhead/platform/platform.hpp"

#include <catch2/catch.hpp>

#include <map>
#include <set>

using namespace camhead;
using platform::EmuFault;

namespace {

std::unique_ptr<platform::Platform> open(const std::string& name)
{
    auto board = board::loadBoard(name, board::defaultBspDir());
    REQUIRE(board);
    auto opened = platform::openPlatform(*board);
    REQUIRE(opened);
    return std::move(*opened);
}

} // namespace

TEST_CASE("every fault of the registry parses from an example of its syntax", "[faults]")
{
    const std::map<EmuFault::Kind, const char*> examples = {
        {EmuFault::Kind::sensorNack, "sensor-nack:3"},
        {EmuFault::Kind::sensorDie, "sensor-die:3@5"},
        {EmuFault::Kind::i2cStuck, "i2c-stuck:cam-i2c@2"},
        {EmuFault::Kind::lutCrc, "lut-crc"},
        {EmuFault::Kind::frameTimeout, "frame-timeout:2@7"},
        {EmuFault::Kind::designMismatch, "design-mismatch"},
        {EmuFault::Kind::sensorCorrupt, "sensor-corrupt:5"},
        {EmuFault::Kind::muxStuck, "mux-stuck:cam-mux"},
        {EmuFault::Kind::hwSet, "hw-set:sysid.SCRATCH=0x12"},
        {EmuFault::Kind::stuckLow, "stuck-low:sysid.SCRATCH:0x10"},
        {EmuFault::Kind::ignoreWrites, "ignore-writes:sysid.IRQ_MASK"},
    };
    std::set<std::string_view> names;
    for (const auto& kind : platform::faultKinds()) {
        INFO(kind.name);
        CHECK(names.insert(kind.name).second);
        CHECK(std::string_view(kind.syntax).substr(0, kind.name.size()) == kind.name);
        CHECK(&platform::faultKind(kind.kind) == &kind);
        CHECK(platform::findFaultKind(kind.name) == &kind);
        CHECK(platform::faultHelp().find("  " + std::string(kind.syntax) + " ") != std::string::npos);
        REQUIRE(examples.count(kind.kind));
        auto fault = platform::parseFault(examples.at(kind.kind));
        REQUIRE(fault);
        CHECK(fault->kind == kind.kind);
        CHECK(fault->deprecated.empty());
    }
    CHECK(names.size() == examples.size());

    auto die = platform::parseFault("sensor-die:3@5").value();
    CHECK(die.camera == 3);
    CHECK(die.frame == 5);
    auto set = platform::parseFault("hw-set:sysid.SCRATCH=0x12").value();
    CHECK(set.target == "sysid.SCRATCH");
    CHECK(set.value == 0x12);
    auto stuck = platform::parseFault("i2c-stuck:cam-i2c@2").value();
    CHECK(stuck.bus == "cam-i2c");
    CHECK(stuck.camera == -1);
}

TEST_CASE("old camhead-diag names are aliases with a warning; bad specs name the spec", "[faults]")
{
    auto old = platform::parseFault("bus-stuck:cam-mux");
    REQUIRE(old);
    CHECK(old->kind == EmuFault::Kind::muxStuck);
    CHECK(platform::deprecationWarning(*old) == "bus-stuck is deprecated; use mux-stuck");
    auto lut = platform::parseFault("lut-corrupt");
    REQUIRE(lut);
    CHECK(lut->kind == EmuFault::Kind::lutCrc);
    CHECK(platform::deprecationWarning(platform::parseFault("lut-crc").value()).empty());

    auto unknown = platform::parseFault("sensor-explode:1");
    REQUIRE_FALSE(unknown);
    CHECK(unknown.error().message() == "'sensor-explode:1': unknown fault (" + platform::faultNames() + ")");
    for (const char* bad : {"sensor-nack", "sensor-nack:x", "sensor-die:3", "sensor-die:3@0", "lut-crc:1",
                            "hw-set:sysid.SCRATCH", "stuck-low:sysid.SCRATCH", "mux-stuck:", "i2c-stuck:@3"}) {
        INFO(bad);
        auto fault = platform::parseFault(bad);
        REQUIRE_FALSE(fault);
        CHECK(fault.error().message().find(std::string("'") + bad + "'") == 0);
    }
}

TEST_CASE("checkFault refuses what the board or its design does not have", "[faults]")
{
    auto board = board::loadBoard("emu-ring8", board::defaultBspDir()).value();
    const auto* design = regs::findDesign(board.design);
    REQUIRE(design);
    auto check = [&](const char* spec) { return platform::checkFault(platform::parseFault(spec).value(), board, *design); };
    CHECK(check("sensor-nack:7"));
    CHECK(check("stuck-low:sysid.SCRATCH:0x1"));
    CHECK(check("mux-stuck:cam-mux"));
    CHECK(check("lut-crc"));
    const std::pair<const char*, const char*> refused[] = {
        {"sensor-nack:9", "sensor-nack:9: no camera slot 9 on board emu-ring8"},
        {"i2c-stuck:nosuch@2", "i2c-stuck:nosuch@2: no I2C bus nosuch on board emu-ring8"},
        {"mux-stuck:nosuch", "mux-stuck:nosuch: no I2C switch nosuch on board emu-ring8"},
        {"ignore-writes:sysid.NOPE", "ignore-writes:sysid.NOPE: sysid has no register NOPE"},
        {"hw-set:nosuch.X=1", "hw-set:nosuch.X=1: 'nosuch.X' is not INSTANCE.REGISTER of design panohead"},
    };
    for (const auto& [spec, message] : refused) {
        auto s = check(spec);
        REQUIRE_FALSE(s);
        CHECK(s.error().message() == message);
    }
}

TEST_CASE("hw-set on a co-simulated instance is refused before bring-up; other windows and fault kinds are not",
          "[faults]")
{
    // As rtl-ring8 is (its board file needs an RTL build; the check needs only the board's data).
    auto board = board::loadBoard("emu-ring8", board::defaultBspDir()).value();
    board.name = "cosim-ring8";
    board.cosim = board::Board::Cosim::verilator;
    const auto* design = regs::findDesign(board.design);
    REQUIRE(design);
    CHECK(board::isCosimulated(board, "camrx"));
    CHECK(board::isCosimulated(board, "stitcher"));
    CHECK_FALSE(board::isCosimulated(board, "sysid"));
    auto check = [&](const char* spec) { return platform::checkFault(platform::parseFault(spec).value(), board, *design); };
    auto refused = check("hw-set:stitcher.STATUS=0x1");
    REQUIRE_FALSE(refused);
    CHECK(refused.error().code() == Errc::invalid_argument);
    CHECK(refused.error().message() ==
          "hw-set:stitcher.STATUS=0x1: stitcher is co-simulated RTL on board cosim-ring8: hw-set needs a model's "
          "register file (stuck-low and ignore-writes work on any window)");
    CHECK_FALSE(check("hw-set:camrx0.STATUS=0x1"));
    CHECK(check("hw-set:sysid.SCRATCH=0x1"));
    CHECK(check("stuck-low:stitcher.CTRL:0x1"));
    CHECK(check("ignore-writes:camrx0.CTRL"));
    board.cosim = board::Board::Cosim::none;
    CHECK(check("hw-set:stitcher.STATUS=0x1"));
}

TEST_CASE("the emulated head offers its capabilities through Platform and plays injected faults",
          "[faults][platform]")
{
    auto head = open("emu-ring8");
    REQUIRE(head->faults());
    REQUIRE(head->memoryAccess());
    REQUIRE(head->inspector());
    REQUIRE(head->hdmiCapture()); // emu-ring8 has an "hdmi" section
    auto* injector = head->faults();
    CHECK(injector->injected().empty());

    auto sysid = head->window("sysid").value();
    const auto scratch = head->design().findInstance("sysid")->ip->findRegister("SCRATCH")->offset;
    REQUIRE(sysid->write32(scratch, 0xffffffffu));
    CHECK(sysid->read32(scratch).value() == 0xffffffffu);
    REQUIRE(injector->inject(platform::parseFault("stuck-low:sysid.SCRATCH:0x10").value()));
    REQUIRE(injector->inject(platform::parseFault("stuck-low:sysid.SCRATCH:0x1").value()));
    sysid = head->window("sysid").value(); // now the faulty window
    CHECK(sysid->read32(scratch).value() == 0xffffffeeu);
    REQUIRE(injector->inject(platform::parseFault("ignore-writes:sysid.SCRATCH").value()));
    REQUIRE(sysid->write32(scratch, 0));
    CHECK(sysid->read32(scratch).value() == 0xffffffeeu);
    CHECK(injector->injected().size() == 3);
    // A fault the board cannot have is refused, and not recorded.
    CHECK_FALSE(injector->inject(platform::parseFault("sensor-nack:9").value()));
    CHECK(injector->injected().size() == 3);

    // The inventory: the bus, its switch and sensors, the GPIO lines of the board.
    auto bus = head->inspector()->i2cReport("cam-i2c");
    REQUIRE(bus);
    CHECK(bus->devices.size() >= 9); // the switch and eight sensors
    CHECK_FALSE(head->inspector()->i2cReport("nosuch"));
    CHECK(head->inspector()->gpioLevels().size() == head->board().gpioLines.size());
    // Emulated DDR: what is mapped is the same memory the next time.
    const auto base = head->board().memory.emuBase;
    auto bytes = head->memoryAccess()->mapMemory(base, 4).value();
    bytes[0] = 0x5a;
    CHECK(head->memoryAccess()->mapMemory(base, 1).value()[0] == 0x5a);
}

TEST_CASE("sensor-nack on a kernel-driven slot is refused after the head is built", "[faults][platform]")
{
    auto head = open("emu-ring8-v4l2");
    auto s = head->faults()->inject(platform::parseFault("sensor-nack:2").value());
    REQUIRE_FALSE(s);
    CHECK(s.error().code() == Errc::unsupported);
    CHECK(head->faults()->inject(platform::parseFault("sensor-nack:0").value())); // PL-received slot
}
