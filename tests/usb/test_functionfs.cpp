// The FunctionFS backend's ep0 blobs (linux/usb/functionfs.h layouts) and its open errors.
#include "camhead/usb/functionfs_device.hpp"
#include "camhead/usb/emu_transport.hpp"

#include <catch2/catch.hpp>

#include <linux/usb/functionfs.h>

using namespace camhead;
using namespace camhead::usb;

namespace {

class NullFunction final : public DeviceFunction {
public:
    Status controlOut(const Setup&, std::span<const std::uint8_t>) override { return ok(); }
    Result<Bytes> controlIn(const Setup&) override { return Bytes{}; }
    void bulkOut(std::span<const std::uint8_t>) override {}
    void link(bool) override {}
};

} // namespace

TEST_CASE("the FunctionFS descriptors are v2 with one vendor interface at full and high speed", "[usb][functionfs]")
{
    const Bytes d = functionFsDescriptors();
    REQUIRE(d.size() == 20 + 2 * (9 + 7));
    CHECK(getLe32(d, 0) == FUNCTIONFS_DESCRIPTORS_MAGIC_V2);
    CHECK(getLe32(d, 4) == d.size());
    CHECK(getLe32(d, 8) == (FUNCTIONFS_HAS_FS_DESC | FUNCTIONFS_HAS_HS_DESC));
    CHECK(getLe32(d, 12) == 2);
    CHECK(getLe32(d, 16) == 2);
    for (std::size_t base : {std::size_t{20}, std::size_t{36}}) {
        CHECK(d[base] == 9);      // interface descriptor
        CHECK(d[base + 1] == 4);
        CHECK(d[base + 4] == 1);  // one endpoint
        CHECK(d[base + 5] == interfaceClass);
        CHECK(d[base + 6] == interfaceSubClass);
        CHECK(d[base + 7] == interfaceProtocol);
        CHECK(d[base + 9] == 7);  // endpoint descriptor
        CHECK(d[base + 10] == 5);
        CHECK(d[base + 11] == 0x01); // ep1 OUT
        CHECK(d[base + 12] == 2);    // bulk
    }
    CHECK(getLe16(d, 20 + 9 + 4) == 64);
    CHECK(getLe16(d, 36 + 9 + 4) == 512);
}

TEST_CASE("the FunctionFS strings hold the interface name in en-US", "[usb][functionfs]")
{
    const Bytes s = functionFsStrings("camhead control");
    CHECK(getLe32(s, 0) == FUNCTIONFS_STRINGS_MAGIC);
    CHECK(getLe32(s, 4) == s.size());
    CHECK(getLe32(s, 8) == 1);
    CHECK(getLe32(s, 12) == 1);
    CHECK(getLe16(s, 16) == 0x0409);
    CHECK(toText(std::span(s).subspan(18)) == std::string("camhead control") + '\0');
}

TEST_CASE("opening FunctionFS where it is not mounted names ep0", "[usb][functionfs]")
{
    NullFunction function;
    auto device = FunctionFsDevice::open("/nonexistent/usb-ffs/camhead", function);
    REQUIRE_FALSE(device);
    CHECK(device.error().code() == Errc::not_found);
    CHECK_THAT(device.error().message(),
               Catch::StartsWith("FunctionFS /nonexistent/usb-ffs/camhead/ep0: No such file or directory"));
}
