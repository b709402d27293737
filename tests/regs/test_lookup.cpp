// Name and number look-ups in the runtime register-map table.
#include "camhead/regs/panohead.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <set>
#include <string>

using namespace camhead;

TEST_CASE("a design is found by name and by its sysid design id", "[regs][lookup]")
{
    const regs::Design* byName = regs::findDesign("panohead");
    REQUIRE(byName != nullptr);
    CHECK(byName->name == "panohead");
    CHECK(regs::findDesignById(0x50414e01u) == byName);
    CHECK(regs::findDesignById(regs::panohead::designId) == byName);
}

TEST_CASE("an unknown design name or id finds nothing", "[regs][lookup]")
{
    CHECK(regs::findDesign("nosuchdesign") == nullptr);
    CHECK(regs::findDesign("") == nullptr);
    CHECK(regs::findDesign("PANOHEAD") == nullptr);
    CHECK(regs::findDesignById(0xdeadbeefu) == nullptr);
}

TEST_CASE("an instance is found by name and points at its IP core", "[regs][lookup]")
{
    const regs::Design& design = *regs::findDesign("panohead");
    const regs::Instance* camrx3 = design.findInstance("camrx3");
    REQUIRE(camrx3 != nullptr);
    CHECK(camrx3->base == 0x43C40000u);
    CHECK(camrx3->size == 0x10000u);
    CHECK(camrx3->irq == -1);
    CHECK(camrx3->ip == design.findIpCore("camrx"));
    CHECK(design.findInstance("stitcher")->irq == 30);
    CHECK(design.findInstance("camrx8") == nullptr);
    CHECK(design.findIpCore("nosuchip") == nullptr);
}

TEST_CASE("a capability is found by name and an unknown one gives nothing", "[regs][lookup]")
{
    const regs::Design& design = *regs::findDesign("panohead");
    CHECK(design.capability("cameras") == 8u);
    CHECK(design.capability("max_contributions") == 4u);
    CHECK(design.capability("framebuffers") == 2u);
    CHECK_FALSE(design.capability("warp_drive").has_value());
}

TEST_CASE("array elements are found by expanded name and by offset", "[regs][lookup]")
{
    const regs::IpCore* camrx = regs::findDesign("panohead")->findIpCore("camrx");
    REQUIRE(camrx != nullptr);
    const regs::Register* hist0 = camrx->findRegister("HIST0");
    const regs::Register* hist63 = camrx->findRegister("HIST63");
    REQUIRE(hist0 != nullptr);
    REQUIRE(hist63 != nullptr);
    CHECK(hist0->offset == regs::panohead::camrx::HIST_BASE);
    CHECK(hist63->offset == regs::panohead::camrx::HIST::offset(63));
    CHECK(camrx->findRegister("HIST64") == nullptr);
    CHECK(camrx->findRegister("HIST") == nullptr);
    CHECK(camrx->findRegister(hist63->offset) == hist63);
    CHECK(camrx->findRegister("RING_ADDR2")->offset == 0x018u);
}

TEST_CASE("a register is found by offset and an unmapped or unaligned offset finds nothing", "[regs][lookup]")
{
    const regs::IpCore* stitcher = regs::findDesign("panohead")->findIpCore("stitcher");
    REQUIRE(stitcher != nullptr);
    const regs::Register* reg = stitcher->findRegister(regs::panohead::stitcher::LUT_CRC_COMPUTED::offset);
    REQUIRE(reg != nullptr);
    CHECK(reg->name == "LUT_CRC_COMPUTED");
    CHECK(reg->access == regs::Access::ro);
    CHECK(stitcher->findRegister(0x0ffcu) == nullptr);
    CHECK(stitcher->findRegister(0x0002u) == nullptr);
}

TEST_CASE("registers and offsets are unique within every IP core", "[regs][lookup]")
{
    for (const regs::Design* design : regs::designs())
        for (const regs::IpCore* ip : design->ipCores) {
            std::set<std::string_view> names;
            std::set<std::uint32_t> offsets;
            for (const regs::Register& reg : ip->registers) {
                INFO(ip->name << "." << reg.name);
                CHECK(names.insert(reg.name).second);
                CHECK(offsets.insert(reg.offset).second);
                CHECK(reg.offset % 4 == 0);
                CHECK(reg.offset + 4 <= ip->windowSize);
                CHECK(ip->findRegister(reg.name) == &reg);
                CHECK(ip->findRegister(reg.offset) == &reg);
            }
        }
}

TEST_CASE("a field is found by name and its enumerators by name and by value", "[regs][lookup]")
{
    const regs::Register* ctrl = regs::findDesign("panohead")->findIpCore("stitcher")->findRegister("CTRL");
    REQUIRE(ctrl != nullptr);
    const regs::Field* blend = ctrl->findField("BLEND");
    REQUIRE(blend != nullptr);
    const regs::EnumValue* feather = blend->findEnum("FEATHER");
    REQUIRE(feather != nullptr);
    CHECK(feather->value == regs::panohead::stitcher::CTRL::BLEND::FEATHER);
    REQUIRE(blend->findEnum(2u) != nullptr);
    CHECK(blend->findEnum(2u)->name == "GAUSSIAN");
    CHECK(blend->findEnum(3u) == nullptr);
    CHECK(blend->findEnum("BILINEAR") == nullptr);
    CHECK(ctrl->findField("NOSUCH") == nullptr);
    CHECK(ctrl->findField("START")->access == regs::Access::wo);
}

TEST_CASE("access classes print and parse as the sources spell them", "[regs][lookup]")
{
    for (regs::Access access : {regs::Access::rw, regs::Access::ro, regs::Access::wo, regs::Access::rc,
                                regs::Access::w1c}) {
        INFO(regs::accessName(access));
        CHECK(regs::parseAccess(regs::accessName(access)) == access);
    }
    CHECK(regs::accessName(regs::Access::w1c) == "w1c");
    CHECK(regs::accessName(regs::Access::rc) == "rc");
    CHECK_FALSE(regs::parseAccess("RW").has_value());
    CHECK_FALSE(regs::parseAccess("r").has_value());
    CHECK_FALSE(regs::parseAccess("").has_value());
}
