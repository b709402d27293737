// Flashing over USB: a signed bundle pushed to the emulated head, interrupted at every block
// (unplug before / after the head saw it, timeout, lost status), resumed or rejected.
#include "usb_fixture.hpp"

#include "camhead/update/bundle.hpp"
#include "camhead/update/install_steps.hpp"
#include "camhead/update/signing_key.hpp"
#include "camhead/update/slot_store.hpp"

#include <fstream>
#include <map>
#include <random>

using namespace camhead;
using namespace camhead::usb;
using camhead::test::UsbRig;
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t testBlock = 2048;

struct Keys {
    update::SigningKey secret;
    update::VerifyKey pub;
};

Keys keys()
{
    auto secret = update::SigningKey::generate();
    REQUIRE(secret);
    auto pub = update::VerifyKey::fromRaw(secret->publicKey());
    REQUIRE(pub);
    return {*secret, *pub};
}

fs::path freshDir(const std::string& name)
{
    static int counter = 0;
    const fs::path dir = fs::temp_directory_path() /
                         ("camhead-usb-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

// A bundle of the board file and an ~8 KiB "daemon" (deterministic bytes per seed).
std::string makeBundle(const Keys& k, const std::string& board, const std::string& version, unsigned seed)
{
    const fs::path dir = freshDir("src");
    std::mt19937 rng(seed);
    std::string bin(8000, '\0');
    for (auto& c : bin)
        c = static_cast<char>(rng());
    std::ofstream(dir / "camheadd", std::ios::binary) << bin;
    const fs::path boardFile = fs::path(CAMHEAD_SOURCE_DIR) / "bsp" / "emu-ring8" / "board.json";
    std::vector<update::PayloadSource> sources = {{"board", boardFile, "bsp/" + board + "/board.json"},
                                                  {"bin", dir / "camheadd", ""}};
    auto archive = update::Bundle::build(board, "panohead", *update::Version::parse(version), sources, k.secret);
    REQUIRE(archive);
    fs::remove_all(dir);
    return *archive;
}

fs::path installOnce(const Keys& k)
{
    const fs::path root = freshDir("template");
    auto bundle = update::Bundle::fromArchive(makeBundle(k, "emu-ring8", "1.0.0", 1), "1.0.0", k.pub);
    REQUIRE(bundle);
    update::InstallOptions options;
    options.board = "emu-ring8";
    options.freeBytes = 1u << 30;
    update::InstallSteps steps;
    std::string report;
    auto slot = update::SlotStore(root).install(*bundle, options, steps, report);
    REQUIRE(slot);
    REQUIRE(*slot == "a");
    return root;
}

// A target root with 1.0.0 installed and confirmed in slot a: installed once per key,
// then copied (an install fsyncs every file; copies keep the tests fast).
fs::path installedRoot(const Keys& k)
{
    static struct Templates {
        std::map<std::string, fs::path> roots;
        ~Templates()
        {
            for (const auto& [id, root] : roots)
                fs::remove_all(root);
        }
    } templates;
    const std::string id = k.pub.fingerprint();
    if (!templates.roots.count(id))
        templates.roots[id] = installOnce(k);
    const fs::path root = freshDir("root");
    fs::copy(templates.roots[id], root, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    return root;
}

DfuConfig config(const Keys& k, const fs::path& root)
{
    return DfuConfig{root, k.pub, "emu-ring8", false, 3, std::uint64_t{1} << 30, 512u << 20};
}

// Slot a still 1.0.0 and booted, slot b not committed.
void requireUntouched(const fs::path& root, const Keys& k)
{
    update::SlotStore store(root);
    const auto a = store.inspect("a", &k.pub);
    CHECK(a.intact);
    CHECK(a.version == "1.0.0");
    CHECK_FALSE(store.inspect("b", &k.pub).committed);
    update::UbootEnv env(root / "boot" / "uboot.env", root / "boot" / "uboot-redund.env");
    REQUIRE(env.load());
    CHECK(env.get("camhead_slot") == "a");
}

void requireInstalled(const fs::path& root, const Keys& k, const std::string& version)
{
    update::SlotStore store(root);
    const auto b = store.inspect("b", &k.pub);
    CHECK(b.intact);
    CHECK(b.version == version);
    update::UbootEnv env(root / "boot" / "uboot.env", root / "boot" / "uboot-redund.env");
    REQUIRE(env.load());
    CHECK(env.get("camhead_slot") == "b");
    CHECK(env.get("upgrade_available") == "1");
}

// An installed root, its update target and the emulated head serving it.
struct Flash {
    Keys k;
    fs::path root;
    DfuTarget dfu;
    UsbRig rig;

    explicit Flash(Keys keys_ = keys())
        : k(std::move(keys_)), root(installedRoot(k)), dfu(config(k, root)), rig(&dfu)
    {
    }

    ~Flash() { fs::remove_all(root); }
};

PushOptions small()
{
    PushOptions o;
    o.blockSize = testBlock;
    return o;
}

} // namespace

TEST_CASE_METHOD(Flash, "a pushed bundle is verified and installed into the inactive slot", "[usb][dfu]")
{
    const std::string bundle = makeBundle(k, "emu-ring8", "1.1.0", 2);
    std::vector<std::uint32_t> progress;
    PushOptions options = small();
    options.progress = [&](std::uint32_t done, std::uint32_t) { progress.push_back(done); };
    auto pushed = rig.client->push(bundle, options);
    REQUIRE(pushed);
    const std::uint32_t blocks = static_cast<std::uint32_t>((bundle.size() + testBlock - 1) / testBlock);
    CHECK(pushed->blocks == blocks);
    CHECK(pushed->resumedAt == 0);
    CHECK(pushed->resent == 0);
    CHECK(progress.size() == blocks);
    CHECK_THAT(pushed->installReport, Catch::StartsWith("installed emu-ring8 1.1.0 into slot b"));
    requireInstalled(root, k, "1.1.0");
    auto status = rig.client->dfuStatus();
    REQUIRE(status);
    CHECK(status->state == DfuState::manifestDone);
    CHECK((*rig.client->status())["dfu_state"] == "dfuMANIFEST-WAIT-RESET");
}

TEST_CASE("a push interrupted at any block leaves the slots untouched and resumes there", "[usb][dfu]")
{
    const Keys k = keys();
    const std::string bundle = makeBundle(k, "emu-ring8", "1.1.0", 3);
    const std::uint32_t blocks = static_cast<std::uint32_t>((bundle.size() + testBlock - 1) / testBlock);
    REQUIRE(blocks >= 5);
    struct Mode {
        const char* name;
        EmuTransport::Fault fault;
        bool delivered;
        Errc errc;
    };
    const Mode modes[] = {{"unplug before the head saw the block", EmuTransport::Fault::unplug, false, Errc::device_gone},
                          {"unplug after the head took the block", EmuTransport::Fault::unplug, true, Errc::device_gone},
                          {"timeout of the block", EmuTransport::Fault::timeout, false, Errc::timeout}};
    for (const Mode& mode : modes) {
        for (std::uint32_t at = 0; at < blocks; ++at) {
            INFO(mode.name << " at block " << at);
            Flash f(k);
            const fs::path& root = f.root;
            UsbRig& rig = f.rig;
            rig.link->arm(EmuTransport::Kind::bulk, at, mode.fault, mode.delivered);
            auto first = rig.client->push(bundle, small());
            REQUIRE_FALSE(first);
            CHECK(first.error().code() == mode.errc);
            CHECK_THAT(first.error().message(), Catch::Contains("DFU block " + std::to_string(at) + ":"));
            requireUntouched(root, k);
            rig.link->replug();
            auto resumed = rig.client->push(bundle, small());
            REQUIRE(resumed);
            CHECK(resumed->resumedAt == (mode.delivered ? at + 1 : at));
            requireInstalled(root, k, "1.1.0");
        }
    }
}

TEST_CASE_METHOD(Flash, "a push whose status poll is lost resumes after the acknowledged block", "[usb][dfu]")
{
    const std::string bundle = makeBundle(k, "emu-ring8", "1.1.0", 4);
    // Exchanges: UNLOCK, ENTER_UPDATE, DFU_BEGIN (2 transfers each), then per block
    // DFU_STATUS (2). Unplug on the status command after block 2.
    rig.link->arm(EmuTransport::Kind::control, 6 + 2 * 2, EmuTransport::Fault::unplug, true);
    auto first = rig.client->push(bundle, small());
    REQUIRE_FALSE(first);
    CHECK(first.error().code() == Errc::device_gone);
    requireUntouched(root, k);
    rig.link->replug();
    auto resumed = rig.client->push(bundle, small());
    REQUIRE(resumed);
    CHECK(resumed->resumedAt == 3);
    requireInstalled(root, k, "1.1.0");
}

TEST_CASE_METHOD(Flash, "a block corrupted in flight is rejected by its crc and resent", "[usb][dfu]")
{
    rig.link->arm(EmuTransport::Kind::bulk, 4, EmuTransport::Fault::corrupt);
    auto pushed = rig.client->push(makeBundle(k, "emu-ring8", "1.1.0", 5), small());
    REQUIRE(pushed);
    CHECK(pushed->resent == 1);
    requireInstalled(root, k, "1.1.0");
}

TEST_CASE_METHOD(Flash, "a different bundle after an interruption starts over at block 0", "[usb][dfu]")
{
    rig.link->arm(EmuTransport::Kind::bulk, 3, EmuTransport::Fault::unplug);
    REQUIRE_FALSE(rig.client->push(makeBundle(k, "emu-ring8", "1.1.0", 6), small()));
    rig.link->replug();
    auto other = rig.client->push(makeBundle(k, "emu-ring8", "1.2.0", 7), small());
    REQUIRE(other);
    CHECK(other->resumedAt == 0);
    requireInstalled(root, k, "1.2.0");
}

TEST_CASE_METHOD(Flash, "a bundle signed by another key is rejected at the manifest and discarded", "[usb][dfu]")
{
    const Keys stranger = keys();
    const std::string bundle = makeBundle(stranger, "emu-ring8", "1.1.0", 8);
    auto rejected = rig.client->push(bundle, small());
    REQUIRE_FALSE(rejected);
    CHECK(rejected.error().code() == Errc::refused);
    CHECK_THAT(rejected.error().message(), Catch::Contains("DFU_MANIFEST refused by the head (bundle verification failed)"));
    CHECK_THAT(rejected.error().message(), Catch::Contains("image discarded, slots untouched"));
    requireUntouched(root, k);
    auto status = rig.client->dfuStatus();
    REQUIRE(status);
    CHECK(status->state == DfuState::error);
    CHECK(status->received == 0);
    // Rejected is final: the same bundle again starts over, and is rejected again.
    auto again = rig.client->push(bundle, small());
    REQUIRE_FALSE(again);
    requireUntouched(root, k);
}

TEST_CASE_METHOD(Flash, "a tampered payload, a wrong board and a downgrade are rejected before install", "[usb][dfu]")
{
    std::string tampered = makeBundle(k, "emu-ring8", "1.1.0", 9);
    tampered[tampered.size() - 2048] ^= 0x01; // inside the last payload's data
    auto bad = rig.client->push(tampered, small());
    REQUIRE_FALSE(bad);
    CHECK_THAT(bad.error().message(), Catch::Contains("bundle verification failed"));
    requireUntouched(root, k);

    auto wrongBoard = rig.client->push(makeBundle(k, "zcu104-ring8", "1.1.0", 10), small());
    REQUIRE_FALSE(wrongBoard);
    CHECK_THAT(wrongBoard.error().message(), Catch::Contains("wrong board"));
    requireUntouched(root, k);

    auto older = rig.client->push(makeBundle(k, "emu-ring8", "0.9.0", 11), small());
    REQUIRE_FALSE(older);
    CHECK_THAT(older.error().message(), Catch::Contains("downgrade refused"));
    requireUntouched(root, k);
}

TEST_CASE_METHOD(Flash, "an unplug during the manifest leaves a result the host can read after replug", "[usb][dfu]")
{
    const std::string bundle = makeBundle(k, "emu-ring8", "1.1.0", 12);
    const std::uint32_t blocks = static_cast<std::uint32_t>((bundle.size() + testBlock - 1) / testBlock);
    // Unplug on DFU_MANIFEST's command before the head got it: nothing installed, and the
    // whole image is still held, so the next push sends no block.
    rig.link->arm(EmuTransport::Kind::control, 6 + 2 * blocks, EmuTransport::Fault::unplug, false);
    REQUIRE_FALSE(rig.client->push(bundle, small()));
    requireUntouched(root, k);
    rig.link->replug();
    auto resumed = rig.client->push(bundle, small());
    REQUIRE(resumed);
    CHECK(resumed->resumedAt == blocks);
    requireInstalled(root, k, "1.1.0");
}

TEST_CASE_METHOD(Flash, "DFU requests out of order are refused with the state named", "[usb][dfu]")
{
    REQUIRE(rig.client->unlock());
    REQUIRE(rig.client->enterUpdate());
    auto early = rig.client->exchange(Selector::dfuManifest);
    REQUIRE_FALSE(early);
    CHECK_THAT(early.error().message(), Catch::EndsWith("DFU_MANIFEST in state dfuIDLE"));
    Bytes begin;
    putLe32(begin, 4000);
    putLe32(begin, testBlock);
    putLe32(begin, 0);
    REQUIRE(rig.client->exchange(Selector::dfuBegin, begin));
    REQUIRE(rig.link->bulkOut(encodeBlock(1, Bytes(testBlock, 0))));
    auto st = rig.client->dfuStatus();
    REQUIRE(st);
    CHECK(st->state == DfuState::error);
    CHECK(st->code == Code::dfuSequence);
    CHECK(st->message == "DFU block 1 out of sequence: expected block 0");
    auto big = rig.client->exchange(Selector::dfuBegin, Bytes(12, 0));
    REQUIRE_FALSE(big);
    CHECK_THAT(big.error().message(), Catch::Contains("image size 0 is not within"));
    requireUntouched(root, k);
}

TEST_CASE_METHOD(Flash, "a stalled bulk endpoint ends the push; the next push resumes at that block", "[usb][dfu]")
{
    const std::string bundle = makeBundle(k, "emu-ring8", "1.1.0", 13);
    rig.link->arm(EmuTransport::Kind::bulk, 2, EmuTransport::Fault::stall);
    auto stalled = rig.client->push(bundle, small());
    REQUIRE_FALSE(stalled);
    CHECK(stalled.error().code() == Errc::io);
    CHECK(stalled.error().message() == "DFU block 2: emulated usb link: bulk OUT stalled");
    requireUntouched(root, k);
    auto resumed = rig.client->push(bundle, small());
    REQUIRE(resumed);
    CHECK(resumed->resumedAt == 2);
    requireInstalled(root, k, "1.1.0");
}
