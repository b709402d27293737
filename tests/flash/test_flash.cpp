// camhead-flash end to end: bundles, signatures, A/B install, rollback, power loss at every step.
#include "command.hpp"

#include "camhead/update/sha256.hpp"
#include "camhead/update/install_steps.hpp"
#include "camhead/update/signing_key.hpp"
#include "camhead/update/tar_reader.hpp"
#include "camhead/update/tar_writer.hpp"
#include "camhead/update/uboot_env.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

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

namespace {

unsigned modeOf(const fs::path& file)
{
    struct stat st {};
    REQUIRE(::stat(file.c_str(), &st) == 0);
    return st.st_mode & 07777u;
}

// The output of a --json run: exactly one JSON object.
nlohmann::json jsonOf(const CommandResult& r)
{
    INFO(r.output);
    nlohmann::json j;
    REQUIRE_NOTHROW(j = nlohmann::json::parse(r.output));
    REQUIRE(j.is_object());
    return j;
}

} // namespace

TEST_CASE("install --bootlimit and CAMHEAD_FLASH_FREE_BYTES take whole numbers in range, else exit 2", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    for (const char* bad : {"abc", "-1", "0", "101", "3x", " 3", "+3", "", "4294967299"}) {
        INFO("--bootlimit '" << bad << "'");
        auto r = f.install("v1.bundle", std::string("--board zcu104-ring8 --bootlimit ") + shellQuote(bad));
        CHECK(r.status == 2);
        CHECK(contains(r, "--bootlimit \"" + std::string(bad) + "\": not a whole number from 1 to 100"));
        CHECK(!fs::exists(f.dir / "root"));
    }
    for (const char* bad : {"abc", "-5", "1e9", "18446744073709551616"}) {
        INFO("CAMHEAD_FLASH_FREE_BYTES=" << bad);
        auto r = f.install("v1.bundle", "--board zcu104-ring8", std::string("CAMHEAD_FLASH_FREE_BYTES=") + bad);
        CHECK(r.status == 2);
        CHECK(contains(r, "CAMHEAD_FLASH_FREE_BYTES \"" + std::string(bad) + "\": not a whole number"));
        CHECK(!fs::exists(f.dir / "root"));
    }
    auto r = f.install("v1.bundle", "--board zcu104-ring8 --bootlimit 100");
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(contains(f.flash("status --root " + f.q("root")), "bootlimit=100"));
}

TEST_CASE("keygen refuses to overwrite a key pair without --force and writes the secret 0600", "[flash]")
{
    FlashFixture f;
    const std::string secret = f.read("k.sec"), pub = f.read("k.pub");
    CHECK(modeOf(f.dir / "k.sec") == 0600);
    auto again = f.flash("keygen --secret " + f.q("k.sec") + " --public " + f.q("k.pub"));
    CHECK(again.status == 1);
    CHECK(contains(again, "exists already"));
    CHECK(contains(again, "--force"));
    CHECK(f.read("k.sec") == secret);
    CHECK(f.read("k.pub") == pub);
    // Only the public file exists: still nothing written.
    fs::remove(f.dir / "k.sec");
    CHECK(f.flash("keygen --secret " + f.q("k.sec") + " --public " + f.q("k.pub")).status == 1);
    CHECK(!fs::exists(f.dir / "k.sec"));
    // A symlink at the secret's name is not followed.
    fs::create_symlink(f.dir / "elsewhere", f.dir / "link.sec");
    CHECK(f.flash("keygen --secret " + f.q("link.sec") + " --public " + f.q("n.pub")).status == 1);
    CHECK(!fs::exists(f.dir / "elsewhere"));
    // Under umask 0 the secret is still 0600, never readable by others on the way.
    auto fresh = f.flash("keygen --secret " + f.q("u.sec") + " --public " + f.q("u.pub"), "umask 0;");
    INFO(fresh.output);
    REQUIRE(fresh.status == 0);
    CHECK(modeOf(f.dir / "u.sec") == 0600);
    for (const auto& entry : fs::directory_iterator(f.dir)) // no temporary left behind
        CHECK(!entry.path().filename().string().starts_with("u.sec."));
    auto forced = f.flash("keygen --force --secret " + f.q("k.sec") + " --public " + f.q("k.pub"));
    INFO(forced.output);
    CHECK(forced.status == 0);
    CHECK(f.read("k.pub") != pub);
    CHECK(modeOf(f.dir / "k.sec") == 0600);
}

TEST_CASE("boot-attempt does not boot a DAMAGED slot: the other intact slot boots instead", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.build("v2.bundle", "2.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.boot(1).status == 0);
    REQUIRE(f.install("v2.bundle").status == 0);
    f.write("root/opt/camhead/slot-b/bin/camheadd", "truncated");
    REQUIRE(contains(f.flash("status --root " + f.q("root")), "slot b: version 2.0.0, board zcu104-ring8, DAMAGED"));
    auto r = f.boot(2);
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(contains(r, "boot slot a (version 1.0.0"));
    CHECK(contains(r, "slot b is not bootable: DAMAGED: bin/camheadd does not match its manifest entry"));
    CHECK(fs::read_symlink(f.dir / "root/opt/camhead/current") == "slot-a");
    CHECK(contains(f.flash("status --root " + f.q("root")), "camhead_slot=a"));
    // Both damaged: nothing is booted, the reason is named.
    f.write("root/opt/camhead/slot-a/bin/camheadd", "truncated");
    auto none = f.boot(3);
    CHECK(none.status == 1);
    CHECK(contains(none, "nothing to boot"));
}

TEST_CASE("a signed payload mode 0777 is installed without group/other write", "[flash]")
{
    using namespace camhead::update;
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    // Re-sign the bundle with bin/camheadd at mode 0777 (a signer's mistake, not tampering).
    auto entries = TarReader::read(f.read("v1.bundle"), "v1.bundle");
    REQUIRE(entries);
    auto manifest = nlohmann::json::parse((*entries)[0].data);
    for (auto& p : manifest["payloads"])
        if (p["path"] == "bin/camheadd")
            p["mode"] = 0777;
    const std::string text = manifest.dump(2) + "\n";
    auto key = SigningKey::load(f.dir / "k.sec");
    REQUIRE(key);
    TarWriter tar;
    REQUIRE(tar.add("manifest.json", text));
    REQUIRE(tar.add("manifest.sig", toHex(key->sign(text)) + "\n"));
    for (std::size_t i = 2; i < entries->size(); ++i)
        REQUIRE(tar.add((*entries)[i].name, (*entries)[i].data, 0777));
    f.write("wide.bundle", tar.finish());
    REQUIRE(contains(f.flash("verify " + f.q("wide.bundle") + " --pubkey " + f.q("k.pub")), "good signature"));
    auto r = f.install("wide.bundle", "--board zcu104-ring8");
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(modeOf(f.dir / "root/opt/camhead/slot-a/bin/camheadd") == 0755);
    CHECK(modeOf(f.dir / "root/opt/camhead/slot-a/bsp/zcu104-ring8/board.json") == 0644);
}

TEST_CASE("verify, install and keys refuse devices and oversized files instead of aborting", "[flash]")
{
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    auto r = f.flash("verify /dev/zero --pubkey " + f.q("k.pub"));
    CHECK(r.status == 1);
    CHECK(contains(r, "bundle /dev/zero: a device, not a file"));
    r = f.install("/dev/zero", "--board zcu104-ring8");
    CHECK(r.status == 1);
    r = f.flash("verify " + f.q("v1.bundle") + " --pubkey /dev/zero");
    CHECK(r.status == 1);
    CHECK(contains(r, "public key /dev/zero: larger than the limit of 1048576 bytes"));
    r = f.flash("build --board zcu104-ring8 --version 1.0.0 --key /dev/zero --out " + f.q("x.bundle") +
                " --bsp-dir " + shellQuote(sourceDir / "bsp"));
    CHECK(r.status == 1);
    CHECK(contains(r, "secret key /dev/zero: larger than the limit"));
    r = f.flash("build --board zcu104-ring8 --version 1.0.0 --key " + f.q("k.sec") + " --out " + f.q("x.bundle") +
                " --bsp-dir " + shellQuote(sourceDir / "bsp") + " --bin /dev/zero");
    CHECK(r.status == 1);
    CHECK(contains(r, "payload /dev/zero: a device, not a file"));
}

TEST_CASE("camhead-flash --version prints the shared version text, --json a JSON object", "[flash]")
{
    FlashFixture f;
    auto r = f.flash("--version");
    CHECK(r.status == 0);
    CHECK(r.output.starts_with("camhead-flash "));
    CHECK(contains(r, "PL design panohead"));
    auto j = jsonOf(f.flash("--version --json"));
    CHECK(j["program"] == "camhead-flash");
    // build --version V is still the bundle's version.
    REQUIRE(f.build("v1.bundle", "1.2.3").status == 0);
    CHECK(contains(f.flash("verify " + f.q("v1.bundle") + " --pubkey " + f.q("k.pub")), "version 1.2.3"));
}

TEST_CASE("camhead-flash --json prints one JSON object per command, failures as ok:false with the same exit status", "[flash]")
{
    FlashFixture f;
    auto k = f.flash("keygen --json --secret " + f.q("j.sec") + " --public " + f.q("j.pub"));
    CHECK(k.status == 0);
    CHECK(jsonOf(k)["fingerprint"].get<std::string>().size() == 16);
    auto b = f.flash("build --json --board zcu104-ring8 --version 1.0.0 --key " + f.q("k.sec") + " --out " +
                     f.q("v1.bundle") + " --bsp-dir " + shellQuote(sourceDir / "bsp") + " --bin " + f.q("camheadd"));
    CHECK(b.status == 0);
    CHECK(jsonOf(b)["version"] == "1.0.0");
    auto v = jsonOf(f.flash("verify --json " + f.q("v1.bundle") + " --pubkey " + f.q("k.pub")));
    CHECK(v["ok"] == true);
    CHECK(v["board"] == "zcu104-ring8");
    bool hasDaemon = false;
    for (const auto& p : v["payloads"])
        hasDaemon = hasDaemon || (p["path"] == "bin/camheadd" && p["mode"] == 0755);
    CHECK(hasDaemon);
    auto i = f.install("v1.bundle", "--json --board zcu104-ring8 --bootlimit 2");
    CHECK(i.status == 0);
    CHECK(jsonOf(i)["slot"] == "a");
    auto boot = f.flash("boot-attempt --json --root " + f.q("root") + " --boot-id j1");
    CHECK(boot.status == 0);
    auto bj = jsonOf(boot);
    CHECK(bj["slot"] == "a");
    CHECK(bj["message"].get<std::string>().starts_with("boot slot a"));
    auto st = jsonOf(f.flash("status --json --root " + f.q("root") + " --pubkey " + f.q("k.pub")));
    CHECK(st["environment"]["camhead_slot"] == "a");
    CHECK(st["slots"]["a"]["intact"] == true);
    CHECK(st["slots"]["a"]["version"] == "1.0.0");
    CHECK(st["slots"]["b"]["committed"] == false);
    CHECK(jsonOf(f.flash("confirm --json --root " + f.q("root")))["ok"] == true);

    auto usage = f.install("v1.bundle", "--json --bootlimit abc");
    CHECK(usage.status == 2);
    auto uj = jsonOf(usage);
    CHECK(uj["ok"] == false);
    CHECK(uj["error"].get<std::string>().find("--bootlimit") != std::string::npos);
    auto bad = f.flash("verify --json " + f.q("v1.bundle") + " --pubkey " + f.q("j.pub"));
    CHECK(bad.status == 1);
    auto badj = jsonOf(bad);
    CHECK(badj["ok"] == false);
    CHECK(badj["error"].get<std::string>().find("bad signature") != std::string::npos);
    // A file name that is not UTF-8 does not break the JSON.
    auto odd = f.flash("verify --json " + shellQuote((f.dir / "no\xff.bundle").string()) + " --pubkey " + f.q("k.pub"));
    CHECK(odd.status == 1);
    CHECK(jsonOf(odd)["ok"] == false);
}

TEST_CASE("camhead-flash takes --json before the command; a missing --pubkey is a usage error", "[flash]")
{
    FlashFixture f;
    // --json first was "unknown command \"--json\"".
    auto k = f.flash("--json keygen --secret " + f.q("p.sec") + " --public " + f.q("p.pub"));
    CHECK(k.status == 0);
    CHECK(jsonOf(k)["fingerprint"].get<std::string>().size() == 16);
    auto v = f.flash("--json --version");
    CHECK(v.status == 0);
    CHECK(jsonOf(v)["program"] == "camhead-flash");
    // Without --pubkey, verify and install exit 2 (it was 1), as JSON too.
    auto noKey = f.flash("verify " + f.q("x.bundle"));
    CHECK(noKey.status == 2);
    CHECK(noKey.output.find("camhead-flash: --pubkey is required") != std::string::npos);
    noKey = f.flash("--json verify " + f.q("x.bundle"));
    CHECK(noKey.status == 2);
    CHECK(jsonOf(noKey)["error"] == "--pubkey is required");
    noKey = f.flash("install " + f.q("x.bundle") + " --root " + f.q("root"));
    CHECK(noKey.status == 2);
    CHECK(noKey.output.find("--pubkey is required") != std::string::npos);
    auto two = f.flash("verify a.bundle b.bundle --pubkey " + f.q("p.pub"));
    CHECK(two.status == 2);
    CHECK(two.output.find("name one bundle file") != std::string::npos);
}

TEST_CASE("a bootlimit out of range in the environment (older camhead-flash) is clamped to 1..100", "[flash]")
{
    using namespace camhead::update;
    FlashFixture f;
    REQUIRE(f.build("v1.bundle", "1.0.0").status == 0);
    REQUIRE(f.build("v2.bundle", "2.0.0").status == 0);
    REQUIRE(f.install("v1.bundle", "--board zcu104-ring8").status == 0);
    REQUIRE(f.boot(1).status == 0);
    REQUIRE(f.install("v2.bundle").status == 0);
    auto setLimit = [&](const std::string& value) {
        UbootEnv env(f.dir / "root/boot/uboot.env", f.dir / "root/boot/uboot-redund.env");
        REQUIRE(env.load());
        env.set("bootlimit", value);
        InstallSteps steps;
        REQUIRE(env.save(steps));
    };
    setLimit("0"); // rolled back before slot b was ever tried
    auto first = f.boot(2);
    INFO(first.output);
    CHECK(contains(first, "boot slot b (version 2.0.0, board zcu104-ring8): pending confirmation, attempt 1 of 1"));
    CHECK(contains(f.boot(3), "rollback: slot b was not confirmed after 1 boot attempts"));

    REQUIRE(f.install("v2.bundle").status == 0);
    setLimit("4294967295"); // --bootlimit -1 once stored this: rollback never came
    CHECK(contains(f.boot(4), "attempt 1 of 100"));
}

TEST_CASE("a payload named like another's temporary (x.json.tmp next to x.json) survives the install", "[flash]")
{
    FlashFixture f;
    f.write("x.json", "{\"a\": 1}\n");
    f.write("x.json.tmp", "{\"b\": 2}\n");
    REQUIRE(f.build("v1.bundle", "1.0.0", "zcu104-ring8",
                    "--config " + f.q("x.json.tmp") + " --config " + f.q("x.json"))
                .status == 0);
    auto r = f.install("v1.bundle", "--board zcu104-ring8");
    INFO(r.output);
    REQUIRE(r.status == 0);
    auto s = f.flash("status --root " + f.q("root"));
    INFO(s.output);
    CHECK(contains(s, "slot a: version 1.0.0, board zcu104-ring8, intact"));
    CHECK(f.read("root/opt/camhead/slot-a/etc/x.json.tmp") == "{\"b\": 2}\n");
    for (const auto& entry : fs::directory_iterator(f.dir / "root/opt/camhead/slot-a/etc")) // no temporary left
        CHECK((entry.path().filename() == "x.json" || entry.path().filename() == "x.json.tmp"));
}
