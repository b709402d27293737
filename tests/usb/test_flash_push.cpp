// camhead-flash push --usb: usage errors, unreadable bundles, bad device names, no such head.
#include "../flash/command.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

using camhead::test::runCommand;
using camhead::test::shellQuote;

namespace {

camhead::test::CommandResult flash(const std::string& args)
{
    const std::string emulator = CAMHEAD_FLASH_EMULATOR;
    return runCommand((emulator.empty() ? "" : emulator + " ") + shellQuote(CAMHEAD_FLASH) + " " + args);
}

std::string someFile()
{
    const auto path = std::filesystem::temp_directory_path() / "camhead-usb-push-test.bundle";
    std::ofstream(path) << "not a bundle";
    return path.string();
}

} // namespace

TEST_CASE("push without --usb or without a bundle is a usage error", "[usb][flash]")
{
    auto noUsb = flash("push " + shellQuote(someFile()));
    CHECK(noUsb.status == 2);
    CHECK_THAT(noUsb.output, Catch::StartsWith("camhead-flash: push needs --usb [VID:PID|SERIAL]"));
    auto noBundle = flash("push --usb 1d6b:0104");
    CHECK(noBundle.status == 2);
    CHECK_THAT(noBundle.output, Catch::StartsWith("camhead-flash: push takes one bundle file"));
}

TEST_CASE("push names a bundle it cannot open and a device name it cannot parse", "[usb][flash]")
{
    auto missing = flash("push /nonexistent/x.bundle --usb");
    CHECK(missing.status == 1);
    CHECK(missing.output == "camhead-flash: error: bundle /nonexistent/x.bundle: cannot open: No such file or directory\n");
    auto bad = flash("push " + shellQuote(someFile()) + " --usb 1d6b:zz04");
    CHECK(bad.status == 2);
    CHECK_THAT(bad.output, Catch::StartsWith("camhead-flash: --usb 1d6b:zz04: VID:PID must be two 4-digit hex numbers"));
}

TEST_CASE("push with --pubkey checks the bundle before looking for a head", "[usb][flash]")
{
    const auto key = std::filesystem::temp_directory_path() / "camhead-usb-push-test.pub";
    std::ofstream(key) << "camhead-ed25519-public-v1 " << std::string(64, '0') << "\n";
    auto r = flash("push " + shellQuote(someFile()) + " --usb --pubkey " + shellQuote(key.string()));
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::StartsWith("camhead-flash: error: "));
    CHECK_THAT(r.output, !Catch::Contains("USB device"));
}

TEST_CASE("push to a head that is not attached says which one is missing", "[usb][flash]")
{
    auto r = flash("push " + shellQuote(someFile()) + " --usb no-such-camhead-serial --timeout-ms 100");
    CHECK(r.status == 1);
    const bool notFound = r.output.find("no USB device with the camhead interface matches serial "
                                        "no-such-camhead-serial") != std::string::npos;
    const bool noUsb = r.output.find("camhead-flash: error: libusb") != std::string::npos;
    CHECK((notFound || noUsb));
}

TEST_CASE("serve-usb names a FunctionFS mount that is not there, and needs a board", "[usb][flash]")
{
    const auto dir = std::filesystem::temp_directory_path() / "camhead-usb-serve-test";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "root");
    const std::string sec = shellQuote((dir / "k.sec").string());
    const std::string pub = shellQuote((dir / "k.pub").string());
    REQUIRE(flash("keygen --secret " + sec + " --public " + pub).status == 0);
    const std::string root = shellQuote((dir / "root").string());
    auto noBoard = flash("serve-usb --ffs /nonexistent/ffs --root " + root + " --pubkey " + pub);
    CHECK(noBoard.status == 2);
    CHECK_THAT(noBoard.output, Catch::Contains("names the board: pass --board"));
    auto noFfs = flash("serve-usb --ffs /nonexistent/ffs --root " + root + " --pubkey " + pub + " --board emu-ring8");
    CHECK(noFfs.status == 1);
    CHECK(noFfs.output == "camhead-flash: error: FunctionFS /nonexistent/ffs/ep0: No such file or directory "
                          "(is functionfs mounted there?)\n");
    std::filesystem::remove_all(dir);
}
