// camhead-flash end to end: bundles, signatures, A/B install, rollback, power loss at every step.
#include "command.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using camhead::test::CommandResult;
using camhead::test::runCommand;
using camhead::test::shellQuote;

namespace {

const fs::path sourceDir = CAMHEAD_SOURCE_DIR;

// A scratch folder with a key pair and small payloads, removed afterwards.
class FlashFixture {
public:
    FlashFixture()
    {
        static int counter = 0;
        dir = fs::temp_directory_path() /
              ("camhead-flash-" + std::to_string(::getpid()) + "-" + std::to_string(++counter));
        fs::create_directories(dir);
        std::ofstream(dir / "camheadd", std::ios::binary) << std::string(3000, 'x') << "daemon";
        std::ofstream(dir / "panohead.bit.bin", std::ios::binary) << std::string(5000, '\x5a');
        std::ofstream(dir / "camheadd.service") << "[Service]\n";
        REQUIRE(flash("keygen --secret " + q("k.sec") + " --public " + q("k.pub")).status == 0);
    }
    ~FlashFixture() { fs::remove_all(dir); }

    std::string q(const std::string& name) const { return shellQuote(dir / name); }

    CommandResult flash(const std::string& args, const std::string& env = {}) const
    {
        std::string emulator = CAMHEAD_FLASH_EMULATOR;
        return runCommand(env + (env.empty() ? "" : " ") + emulator + (emulator.empty() ? "" : " ") +
                          shellQuote(CAMHEAD_FLASH) + " " + args);
    }

    CommandResult build(const std::string& out, const std::string& version,
                        const std::string& board = "zcu104-ring8", const std::string& extra = {}) const
    {
        return flash("build --board " + board + " --version " + version + " --key " + q("k.sec") +
                     " --out " + q(out) + " --bsp-dir " + shellQuote(sourceDir / "bsp") + " --bin " +
                     q("camheadd") + " --bitstream " + q("panohead.bit.bin") + " --unit " +
                     q("camheadd.service") + " " + extra);
    }
    CommandResult install(const std::string& bundle, const std::string& extra = {},
                          const std::string& env = {}) const
    {
        return flash("install " + q(bundle) + " --pubkey " + q("k.pub") + " --root " + q("root") +
                     " " + extra, env);
    }
    CommandResult boot(int id) const
    {
        return flash("boot-attempt --root " + q("root") + " --boot-id boot" + std::to_string(id));
    }

    std::string read(const std::string& name) const
    {
        std::ifstream in(dir / name, std::ios::binary);
        std::ostringstream s;
        s << in.rdbuf();
        return s.str();
    }
    void write(const std::string& name, const std::string& data) const
    {
        std::ofstream(dir / name, std::ios::binary | std::ios::trunc) << data;
    }

    fs::path dir;
};

bool contains(const CommandResult& r, const std::string& text)
{
    return r.output.find(text) != std::string::npos;
}

} // namespace

TEST_CASE("a built bundle verifies with the signer's public key and lists every payload", "[flash]")
{
    FlashFixture f;
    auto built = f.build("v1.bundle", "1.0.0");
    INFO(built.output);
    REQUIRE(built.status == 0);
    auto r = f.flash("verify " + f.q("v1.bundle") + " --pubkey " + f.q("k.pub"));
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(contains(r, "good signature; board zcu104-ring8, design panohead, version 1.0.0"));
    for (const char* path : {"bin/camheadd", "firmware/camhead/panohead.bit.bin", "systemd/camheadd.service",
                             "bsp/zcu104-ring8/board.json", "bsp/rigs/ring8-imx219.json"})
        CHECK(contains(r, path));
}

TEST_CASE("the bundle round trip carries this build's own camhead-flash binary (aarch64 in a cross build)", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("self.bundle", "1.0.0", "zcu104-ring8", "--bin " + shellQuote(CAMHEAD_FLASH)).status == 0);
    auto r = f.install("self.bundle", "--board zcu104-ring8");
    INFO(r.output);
    REQUIRE(r.status == 0);
    std::ifstream a(CAMHEAD_FLASH, std::ios::binary), b(f.dir / "root/opt/camhead/slot-a/bin/camhead-flash", std::ios::binary);
    std::ostringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    CHECK(sa.str().size() > 1000);
    CHECK(sa.str() == sb.str());
}

TEST_CASE("a bundle whose payload was changed is refused, naming the file", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    std::string data = f.read("v1.bundle");
    const auto at = data.find("daemon");
    REQUIRE(at != std::string::npos);
    data[at] = 'D';
    f.write("bad.bundle", data);
    auto r = f.flash("verify " + f.q("bad.bundle") + " --pubkey " + f.q("k.pub"));
    CHECK(r.status == 1);
    CHECK(contains(r, "tampered payload bin/camheadd"));
}

TEST_CASE("a bundle whose manifest was changed fails the signature check", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    std::string data = f.read("v1.bundle");
    const auto at = data.find("\"1.0.0\"");
    REQUIRE(at != std::string::npos);
    data.replace(at, 7, "\"9.0.0\"");
    // Keep the tar header checksum honest so only the signature can catch it.
    f.write("bad.bundle", data);
    auto r = f.flash("verify " + f.q("bad.bundle") + " --pubkey " + f.q("k.pub"));
    CHECK(r.status == 1);
    CHECK(contains(r, "bad signature"));
}

TEST_CASE("a bundle signed with another key is refused as a bad signature", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.flash("keygen --secret " + f.q("other.sec") + " --public " + f.q("other.pub")).status == 0);
    auto r = f.flash("install " + f.q("v1.bundle") + " --pubkey " + f.q("other.pub") + " --root " +
                     f.q("root") + " --board zcu104-ring8");
    CHECK(r.status == 1);
    CHECK(contains(r, "bad signature"));
    CHECK(!fs::exists(f.dir / "root/boot/uboot.env"));
}

TEST_CASE("installing another board's bundle is refused and changes nothing", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.build("zed.bundle", "2.0.0", "zed-ring8").status == 0);
    const std::string env = f.read("root/boot/uboot.env");
    auto r = f.install("zed.bundle");
    CHECK(r.status == 1);
    CHECK(contains(r, "wrong board: the bundle is for zed-ring8, the target is zcu104-ring8"));
    CHECK(f.read("root/boot/uboot.env") == env);
    CHECK(!fs::exists(f.dir / "root/opt/camhead/slot-b/manifest.json"));
}

TEST_CASE("a downgrade is refused naming both versions unless --allow-downgrade", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v2.bundle", "1.2.0").status == 0);
    REQUIRE(f.build("v1.bundle", "1.1.9").status == 0);
    REQUIRE(f.install("v2.bundle", "--board zcu104-ring8").status == 0);
    auto r = f.install("v1.bundle");
    CHECK(r.status == 1);
    CHECK(contains(r, "downgrade refused: bundle version 1.1.9 is older than the installed 1.2.0"));
    CHECK(f.install("v1.bundle", "--allow-downgrade").status == 0);
}

TEST_CASE("an install that does not fit is refused with the sizes", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    auto r = f.install("v1.bundle", "--board zcu104-ring8", "CAMHEAD_FLASH_FREE_BYTES=1000");
    CHECK(r.status == 1);
    CHECK(contains(r, "not enough space"));
    CHECK(contains(r, "1000 are available"));
}

TEST_CASE("an unconfirmed slot rolls back after bootlimit boot attempts", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.build("v2.bundle", "2.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.boot(1).status == 0);
    auto r = f.install("v2.bundle", "--bootlimit 2");
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(contains(r, "into slot b"));
    CHECK(contains(f.boot(2), "boot slot b (version 2.0.0, board zcu104-ring8): pending confirmation, attempt 1 of 2"));
    CHECK(contains(f.boot(2), "already counted")); // a service restart is not a boot
    CHECK(contains(f.boot(3), "attempt 2 of 2"));
    auto back = f.boot(4);
    CHECK(contains(back, "boot slot a (version 1.0.0"));
    CHECK(contains(back, "rollback: slot b was not confirmed after 2 boot attempts"));
    CHECK(fs::read_symlink(f.dir / "root/opt/camhead/current") == "slot-a");
    CHECK(contains(f.boot(5), "boot slot a"));
}

TEST_CASE("a confirmed slot stays booted and becomes the fallback", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.build("v2.bundle", "2.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.install("v2.bundle", "--bootlimit 1").status == 0);
    auto early = f.flash("confirm --root " + f.q("root"));
    CHECK(early.status == 1); // slot b pending but slot a is running
    CHECK(contains(early, "boot it first"));
    REQUIRE(contains(f.boot(1), "boot slot b"));
    auto c = f.flash("confirm --root " + f.q("root"));
    INFO(c.output);
    CHECK(c.status == 0);
    CHECK(contains(c, "confirmed slot b (version 2.0.0"));
    for (int i = 2; i < 5; ++i)
        CHECK(contains(f.boot(i), "boot slot b (version 2.0.0, board zcu104-ring8): confirmed"));
    auto s = f.flash("status --root " + f.q("root") + " --pubkey " + f.q("k.pub"));
    CHECK(contains(s, "camhead_good=b"));
    CHECK(contains(s, "slot a: version 1.0.0, board zcu104-ring8, intact"));
}

TEST_CASE("power loss at every install step leaves the old slot booting, intact", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.build("v2.bundle", "2.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.boot(0).status == 0);
    fs::copy(f.dir / "root", f.dir / "pristine", fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    int steps = 0;
    for (int k = 1; k < 50; ++k) {
        INFO("power lost during step " << k);
        fs::remove_all(f.dir / "root");
        fs::copy(f.dir / "pristine", f.dir / "root", fs::copy_options::recursive | fs::copy_options::copy_symlinks);
        auto r = f.install("v2.bundle", "", "CAMHEAD_FLASH_CRASH_AT=" + std::to_string(k));
        if (r.status == 0) { // k is past the last step: the install completed
            steps = k - 1;
            CHECK(contains(f.boot(k), "boot slot b (version 2.0.0"));
            break;
        }
        REQUIRE(r.status == 75);
        auto b = f.boot(k);
        INFO(b.output);
        REQUIRE(b.status == 0);
        const bool onA = contains(b, "boot slot a (version 1.0.0");
        const bool onB = contains(b, "boot slot b (version 2.0.0");
        CHECK((onA || onB));
        auto s = f.flash("status --root " + f.q("root") + " --pubkey " + f.q("k.pub"));
        CHECK(contains(s, onA ? "slot a: version 1.0.0, board zcu104-ring8, intact"
                              : "slot b: version 2.0.0, board zcu104-ring8, intact"));
        // A new attempt after the power loss completes.
        auto again = f.install("v2.bundle");
        INFO(again.output);
        CHECK((again.status == 0 || (onB && contains(again, "pending confirmation"))));
    }
    CHECK(steps >= 5); // uncommit, clear, payloads, manifest, signature, env
}
