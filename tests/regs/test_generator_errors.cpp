// The register-map generator refuses broken sources with an error naming the
// file and the register, and writes nothing.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Run {
    int status; // exit status of the generator, -1 when it did not exit normally
    std::string output;
};

// A scratch folder holding one design, removed at the end of the test.
class ScratchDesign {
public:
    explicit ScratchDesign(const std::string& name)
    {
        std::string pattern = (fs::temp_directory_path() / "camhead-regmap-XXXXXX").string();
        REQUIRE(mkdtemp(pattern.data()) != nullptr);
        root_ = pattern;
        dir_ = root_ / name;
        fs::create_directories(dir_ / "ip");
    }
    ~ScratchDesign()
    {
        std::error_code ignored;
        fs::remove_all(root_, ignored);
    }
    ScratchDesign(const ScratchDesign&) = delete;
    ScratchDesign& operator=(const ScratchDesign&) = delete;

    const fs::path& dir() const { return dir_; }
    fs::path out() const { return root_ / "out"; }

    void write(const std::string& relative, const std::string& text) const
    {
        std::ofstream file(dir_ / relative);
        file << text;
        REQUIRE(file.good());
    }
    void write(const std::string& relative, const json& value) const { write(relative, value.dump(2)); }

    Run generate() const
    {
        const std::string command = std::string("'") + CAMHEAD_PYTHON3 + "' '" + CAMHEAD_REGMAP_GEN + "' --out '" +
                                    out().string() + "' '" + dir_.string() + "' 2>&1";
        FILE* pipe = popen(command.c_str(), "r");
        REQUIRE(pipe != nullptr);
        Run run{-1, {}};
        std::array<char, 512> buffer{};
        while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe))
            run.output += buffer.data();
        const int wait = pclose(pipe);
        if (wait != -1 && WIFEXITED(wait))
            run.status = WEXITSTATUS(wait);
        return run;
    }

private:
    fs::path root_;
    fs::path dir_;
};

json minimalDesign()
{
    return json::parse(R"({
        "name": "mini", "id": "0x4d494e49", "version": "0.1.0", "description": "A minimal design.",
        "address_space": {"name": "GP0", "base": "0x40000000", "size": "0x40000000"},
        "capabilities": {"cameras": 1},
        "instances": [
            {"name": "sysid", "ip": "sysid", "base": "0x43C00000", "size": "0x10000", "irq": null, "description": "Identity."},
            {"name": "dev0", "ip": "dev", "base": "0x43C10000", "size": "0x10000", "irq": 29, "description": "A device."}
        ]
    })");
}

json minimalSysid()
{
    return json::parse(R"({
        "name": "sysid", "description": "Identity.", "window_size": "0x10000",
        "registers": [
            {"name": "MAGIC", "offset": "0x0", "access": "ro", "reset": "0x43414d48", "description": "CAMH."},
            {"name": "DESIGN_ID", "offset": "0x4", "access": "ro", "reset": "@design.id", "description": "Id."},
            {"name": "VERSION", "offset": "0x8", "access": "ro", "reset": "@design.version", "description": "Version."},
            {"name": "CAPS", "offset": "0x10", "access": "ro", "reset": "@fields", "description": "Caps.",
             "fields": [{"name": "CAMERAS", "lsb": 0, "width": 8, "reset": "@capabilities.cameras", "description": "Cameras."}]}
        ]
    })");
}

json minimalDevice()
{
    return json::parse(R"({
        "name": "dev", "description": "A device.", "window_size": "0x1000",
        "registers": [
            {"name": "CTRL", "offset": "0x0", "access": "rw", "reset": 0, "description": "Control.",
             "fields": [
                {"name": "ENABLE", "lsb": 0, "width": 1, "description": "Enable."},
                {"name": "MODE", "lsb": 4, "width": 2, "description": "Mode.",
                 "enum": [{"name": "SLOW", "value": 0, "description": "Slow."}, {"name": "FAST", "value": 1, "description": "Fast."}]}
             ]},
            {"name": "STATUS", "offset": "0x4", "access": "ro", "reset": 0, "description": "Status."},
            {"name": "DATA", "offset": "0x100", "count": 4, "stride": 4, "access": "rw", "reset": 0, "description": "Data n."}
        ]
    })");
}

// A scratch copy of the minimal design with `dev` replaced by `device`.
void writeMinimal(const ScratchDesign& scratch, const json& device)
{
    scratch.write("design.json", minimalDesign());
    scratch.write("ip/sysid.json", minimalSysid());
    scratch.write("ip/dev.json", device);
}

// The generator's result on the minimal design with `device` as ip/dev.json.
Run generateMinimal(const json& device)
{
    ScratchDesign scratch("mini");
    writeMinimal(scratch, device);
    Run run = scratch.generate();
    CHECK_FALSE(fs::exists(scratch.out()));
    return run;
}

using Catch::Matchers::Contains;

} // namespace

TEST_CASE("the generator accepts the minimal valid design and writes its headers, table and doc", "[regs][generator]")
{
    ScratchDesign scratch("mini");
    writeMinimal(scratch, minimalDevice());
    const Run run = scratch.generate();
    INFO(run.output);
    CHECK(run.status == 0);
    CHECK(fs::exists(scratch.out() / "include/camhead/regs/mini/dev.hpp"));
    CHECK(fs::exists(scratch.out() / "include/camhead/regs/mini/sysid.hpp"));
    CHECK(fs::exists(scratch.out() / "include/camhead/regs/mini_manifest.hpp"));
    CHECK(fs::exists(scratch.out() / "src/regmap_tables.cpp"));
    CHECK(fs::exists(scratch.out() / "docs/mini.md"));
}

TEST_CASE("overlapping fields are refused naming the file, the register and both fields", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["fields"][1]["lsb"] = 0; // MODE over ENABLE
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("dev.json") && Contains("register CTRL") && Contains("field MODE") &&
                               Contains("overlap") && Contains("ENABLE"));
}

TEST_CASE("an unaligned register offset is refused naming the register", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["offset"] = "0x6";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("dev.json: register STATUS") && Contains("not 4-byte aligned"));
}

TEST_CASE("an unknown access class is refused naming the register and the class", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["access"] = "rx";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register STATUS") && Contains("unknown access class \"rx\""));
}

TEST_CASE("a duplicate register name is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["name"] = "CTRL";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register CTRL") && Contains("duplicate register name"));
}

TEST_CASE("a register colliding with an expanded array element is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["name"] = "DATA2";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("DATA2") && Contains("collides"));
}

TEST_CASE("a duplicate field name is refused naming the register", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["fields"][1]["name"] = "ENABLE";
    device["registers"][0]["fields"][1].erase("enum");
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register CTRL: field ENABLE") && Contains("duplicate field name"));
}

TEST_CASE("two registers at one offset are refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["offset"] = "0x104"; // DATA1
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("overlaps register"));
}

TEST_CASE("a register beyond the IP window is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][2]["offset"] = "0xFF8"; // DATA0..3 end at 0x1008
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register DATA") && Contains("outside"));
}

TEST_CASE("a field beyond bit 31 is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["fields"][1]["lsb"] = 31;
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("field MODE") && Contains("32-bit"));
}

TEST_CASE("a reset value setting bits outside every field is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["reset"] = "0x100";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register CTRL") && Contains("outside every field"));
}

TEST_CASE("a reset value that is none of the field's enumerators is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["reset"] = "0x30"; // MODE = 3
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("field MODE") && Contains("none of its enum values"));
}

TEST_CASE("a writable field in a read-only register is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["fields"] = json::parse(R"([{"name": "BUSY", "lsb": 0, "width": 1, "access": "rw", "description": "Busy."}])");
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register STATUS: field BUSY") && Contains("not allowed in a \"ro\" register"));
}

TEST_CASE("an enumerator too wide for its field is refused", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][0]["fields"][1]["enum"][1]["value"] = 4;
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("field MODE: enum FAST") && Contains("does not fit"));
}

TEST_CASE("a misspelt key is refused rather than ignored", "[regs][generator]")
{
    json device = minimalDevice();
    device["registers"][1]["acess"] = "ro";
    const Run run = generateMinimal(device);
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("register STATUS") && Contains("unknown key \"acess\""));
}

TEST_CASE("overlapping instance windows are refused naming both instances", "[regs][generator]")
{
    ScratchDesign scratch("mini");
    writeMinimal(scratch, minimalDevice());
    json design = minimalDesign();
    design["instances"][1]["base"] = "0x43C00000";
    scratch.write("design.json", design);
    const Run run = scratch.generate();
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("design.json: instance") && Contains("overlaps instance"));
}

TEST_CASE("an identity block whose design id disagrees with the manifest is refused", "[regs][generator]")
{
    ScratchDesign scratch("mini");
    writeMinimal(scratch, minimalDevice());
    json sysid = minimalSysid();
    sysid["registers"][1]["reset"] = "0x12345678";
    scratch.write("ip/sysid.json", sysid);
    const Run run = scratch.generate();
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("sysid.json: register DESIGN_ID") && Contains("0x4d494e49"));
}

TEST_CASE("a syntax error in a source is reported with its file and line", "[regs][generator]")
{
    ScratchDesign scratch("mini");
    writeMinimal(scratch, minimalDevice());
    scratch.write("ip/dev.json", std::string("{\n  \"name\": \"dev\",\n  \"registers\": [\n}\n"));
    const Run run = scratch.generate();
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("dev.json:4:") && Contains("invalid JSON"));
}

TEST_CASE("a broken copy of the real panohead sources is refused and nothing is written", "[regs][generator]")
{
    ScratchDesign scratch("panohead");
    const fs::path source = fs::path(CAMHEAD_SOURCE_DIR) / "fpga-bitstreams/panohead";
    fs::copy(source, scratch.dir(), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    REQUIRE(scratch.generate().status == 0); // the copy itself is valid
    fs::remove_all(scratch.out());

    std::ifstream in(scratch.dir() / "ip/camrx.json");
    json camrx = json::parse(in);
    in.close();
    for (json& reg : camrx["registers"])
        if (reg["name"] == "ERR_FLAGS")
            reg["fields"][3]["lsb"] = 2; // TIMEOUT over SYNC_LOST
    scratch.write("ip/camrx.json", camrx);
    const Run run = scratch.generate();
    CHECK(run.status == 1);
    CHECK_THAT(run.output, Contains("camrx.json: register ERR_FLAGS: field TIMEOUT") && Contains("SYNC_LOST"));
    CHECK_FALSE(fs::exists(scratch.out()));
}

TEST_CASE("\"guarded\" must be a non-empty string on a writable register; it reaches the table", "[regs][generator]")
{
    for (const json& bad : {json(""), json(true), json("  ")}) {
        json device = minimalDevice();
        device["registers"][0]["guarded"] = bad;
        const Run run = generateMinimal(device);
        INFO(bad.dump());
        CHECK(run.status == 1);
        CHECK_THAT(run.output, Contains("register CTRL") && Contains("\"guarded\"") && Contains("non-empty string"));
    }
    json readOnly = minimalDevice();
    readOnly["registers"][1]["guarded"] = "why";
    const Run refused = generateMinimal(readOnly);
    CHECK(refused.status == 1);
    CHECK_THAT(refused.output, Contains("register STATUS") && Contains("\"guarded\" on a ro register"));

    ScratchDesign scratch("mini");
    json device = minimalDevice();
    device["registers"][0]["guarded"] = "the streamer owns ENABLE";
    writeMinimal(scratch, device);
    const Run run = scratch.generate();
    INFO(run.output);
    REQUIRE(run.status == 0);
    std::ifstream in(scratch.out() / "src/regmap_tables.cpp");
    const std::string table((std::istreambuf_iterator<char>(in)), {});
    CHECK_THAT(table, Contains("\"the streamer owns ENABLE\""));
}
