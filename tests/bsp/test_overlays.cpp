// The boards' PL overlays: compiled, applied onto the real base trees, checked against the manifest.
#include "../flash/command.hpp"

#include "camhead/board/board.hpp"
#include "camhead/budget/budget.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/regs/panohead_manifest.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using camhead::test::runCommand;
using camhead::test::shellQuote;
namespace manifest = camhead::regs::panohead;

namespace {

const fs::path sourceDir = CAMHEAD_SOURCE_DIR;

struct BoardCase {
    std::string board;
    std::string baseDtb;
};

const BoardCase boards[] = {{"zed-ring8", "zynq-zed.dtb"}, {"zcu104-ring8", "zynqmp-zcu104-revC.dtb"}};

std::string hexCells(std::uint64_t value, int cells)
{
    std::ostringstream out;
    out << std::hex;
    if (cells == 2)
        out << (value >> 32) << ' ';
    out << (value & 0xFFFFFFFFu);
    return out.str();
}

// Compiles the checked-in overlay and applies it onto the board's real base tree.
class MergedTree {
public:
    explicit MergedTree(const BoardCase& c)
    {
        dir_ = fs::temp_directory_path() / ("camhead-bsp-" + std::to_string(::getpid()) + "-" + c.board);
        fs::create_directories(dir_);
        const fs::path dtso = sourceDir / "bsp" / c.board / "camhead-panohead.dtso";
        const fs::path dtbo = dir_ / "camhead.dtbo";
        merged_ = dir_ / "merged.dtb";
        compile = runCommand(std::string(CAMHEAD_DTC) + " -@ -q -I dts -O dtb -o " +
                             shellQuote(dtbo) + " " + shellQuote(dtso));
        apply = runCommand(std::string(CAMHEAD_FDTOVERLAY) + " -i " +
                           shellQuote(fs::path(CAMHEAD_DATA_DIR) / "dts" / c.baseDtb) + " -o " +
                           shellQuote(merged_) + " " + shellQuote(dtbo));
    }
    ~MergedTree() { fs::remove_all(dir_); }

    // fdtget -t FORMAT, trimmed; "" when the property is missing.
    std::string get(const std::string& node, const std::string& property, const char* format = "s") const
    {
        auto r = runCommand(std::string(CAMHEAD_FDTGET) + " -t " + format + " " + shellQuote(merged_) +
                            " " + shellQuote(node) + " " + shellQuote(property));
        while (!r.output.empty() && r.output.back() == '\n')
            r.output.pop_back();
        return r.status == 0 ? r.output : "";
    }
    bool hasNode(const std::string& node) const
    {
        return runCommand(std::string(CAMHEAD_FDTGET) + " -l " + shellQuote(merged_) + " " +
                          shellQuote(node)).status == 0;
    }

    camhead::test::CommandResult compile, apply;

private:
    fs::path dir_, merged_;
};

nlohmann::json readJson(const fs::path& file)
{
    std::ifstream in(file);
    return nlohmann::json::parse(in);
}

} // namespace

TEST_CASE("each board overlay compiles with dtc -@ and applies onto its real base tree", "[bsp]")
{
    for (const auto& c : boards) {
        INFO(c.board);
        MergedTree tree(c);
        REQUIRE(tree.compile.status == 0);
        REQUIRE(tree.apply.status == 0);
        CHECK(tree.hasNode("/axi"));
    }
}

TEST_CASE("every PL interrupt goes to the base tree's GIC", "[bsp]")
{
    for (const auto& c : boards) {
        INFO(c.board);
        const auto spec = readJson(sourceDir / "bsp" / c.board / "overlay.json");
        MergedTree tree(c);
        REQUIRE(tree.apply.status == 0);
        const std::string gic = spec["pl"]["gic"]["path"].get<std::string>();
        REQUIRE(tree.hasNode(gic));
        const std::string phandle = tree.get(gic, "phandle", "u");
        CHECK(phandle == std::to_string(spec["pl"]["gic"]["phandle"].get<int>()));
        CHECK(tree.get("/axi/" + std::string(c.board == "zed-ring8" ? "camhead-sysid@43c00000"
                                                                    : "camhead-sysid@a0000000"),
                       "interrupt-parent", "u") == phandle);
    }
}

TEST_CASE("the checked-in overlays are what the generator makes of the manifest and board files", "[bsp]")
{
    for (const auto& c : boards) {
        INFO(c.board);
        const auto r = runCommand(std::string(CAMHEAD_PYTHON) + " " +
                                  shellQuote(sourceDir / "tools/flash/gen_overlay.py") + " --root " +
                                  shellQuote(sourceDir) + " --design " +
                                  shellQuote(sourceDir / "fpga-bitstreams/panohead") + " --board " +
                                  shellQuote(sourceDir / "bsp" / c.board) + " --check " +
                                  shellQuote(sourceDir / "bsp" / c.board / "camhead-panohead.dtso"));
        INFO(r.output);
        CHECK(r.status == 0);
    }
}

TEST_CASE("overlay addresses and IRQs are the manifest's, relocated by the board's overlay.json", "[bsp]")
{
    for (const auto& c : boards) {
        INFO(c.board);
        const auto spec = readJson(sourceDir / "bsp" / c.board / "overlay.json");
        const std::uint64_t plBase = std::stoull(spec["pl"]["base"].get<std::string>(), nullptr, 0);
        const int f2pBase = spec["pl"]["f2p_spi_base"].get<int>();
        const int cells = spec["soc"] == "zynqmp" ? 2 : 1;
        auto board = camhead::board::loadBoardFile(sourceDir / "bsp" / c.board / "board.json");
        REQUIRE(board);
        MergedTree tree(c);
        REQUIRE(tree.apply.status == 0);
        const std::uint64_t origin = manifest::instance::sysid.base;
        for (const auto& inst : manifest::allInstances) {
            INFO(inst.name);
            const camhead::board::IpWindowDesc* window = nullptr;
            for (const auto& w : board->ipWindows)
                if (w.instance == inst.name)
                    window = &w;
            REQUIRE(window);
            const std::uint64_t addr = plBase + (inst.base - origin);
            std::ostringstream node;
            node << "/axi/" << window->uio << "@" << std::hex << addr;
            REQUIRE(tree.hasNode(node.str()));
            CHECK(tree.get(node.str(), "reg", "x") == hexCells(addr, cells) + " " + hexCells(inst.size, cells));
            CHECK(tree.get(node.str(), "compatible").find("generic-uio") != std::string::npos);
            if (inst.irq >= 0) {
                // Manifest irq: Zynq-7000 SPI, IRQ_F2P[n] = 29 + n.
                CHECK(tree.get(node.str(), "interrupts", "u") ==
                      "0 " + std::to_string(f2pBase + inst.irq - 29) + " 4");
            } else {
                CHECK(tree.get(node.str(), "interrupts", "u").empty());
            }
        }
        if (c.board == "zcu104-ring8")
            CHECK(tree.hasNode("/axi/camhead-sysid@a0000000"));
        if (c.board == "zed-ring8")
            CHECK(tree.get("/axi/camhead-stitcher@43c90000", "interrupts", "u") == "0 30 4");
    }
}

TEST_CASE("overlays give the board file's GPIO line names, I2C bus, mux channels, DMA pool and bitstream", "[bsp]")
{
    for (const auto& c : boards) {
        INFO(c.board);
        auto board = camhead::board::loadBoardFile(sourceDir / "bsp" / c.board / "board.json");
        REQUIRE(board);
        MergedTree tree(c);
        REQUIRE(tree.apply.status == 0);
        CHECK(tree.get("/fpga-full", "firmware-name") == board->bitstream);

        const auto spec = readJson(sourceDir / "bsp" / c.board / "overlay.json");
        const std::uint64_t plBase = std::stoull(spec["pl"]["base"].get<std::string>(), nullptr, 0);
        auto at = [&](const char* key, const char* prefix) {
            std::ostringstream node;
            node << "/axi/" << prefix << "@" << std::hex
                 << plBase + std::stoull(spec["peripherals"][key]["offset"].get<std::string>(), nullptr, 0);
            return node.str();
        };
        const std::string gpio = at("gpio", "gpio"), i2c = at("i2c", "i2c");
        std::string expected;
        for (const auto& line : board->gpioLines)
            expected += (expected.empty() ? "" : " ") + line.line;
        CHECK(tree.get(gpio, "gpio-line-names") == expected);
        CHECK(tree.get(gpio, "xlnx,gpio-width", "u") == std::to_string(board->gpioLines.size()));

        const std::string device = board->i2cBuses.at(0).device; // "/dev/i2c-N"
        CHECK(tree.get("/aliases", "i2c" + device.substr(9)) == i2c);
        CHECK(tree.get(i2c, "clock-frequency", "u") == std::to_string(board->i2cBuses.at(0).clockHz));
        const auto& mux = board->muxes.at(0);
        std::ostringstream muxNode;
        muxNode << i2c << "/i2c-mux@" << std::hex << unsigned(mux.address);
        CHECK(tree.get(muxNode.str(), "status") == "disabled"); // userspace owns the switch
        for (const auto& s : board->sensors) {
            std::ostringstream cam;
            cam << muxNode.str() << "/i2c@" << s.muxChannel << "/camera@" << std::hex << unsigned(s.address);
            CHECK(tree.hasNode(cam.str()));
        }
        const std::string pool = "/" + board->memory.udmabuf;
        CHECK(tree.get(pool, "device-name") == board->memory.udmabuf);
        CHECK(tree.get(pool, "compatible") == "ikwzm,u-dma-buf");
        CHECK(tree.hasNode("/reserved-memory/camhead-dma"));
        CHECK(tree.get(pool, "memory-region", "x") == tree.get("/reserved-memory/camhead-dma", "phandle", "x"));
        // The pool is the DDR budget's for the mode the board is sized for: every region the
        // firmware allocates, as camhead_budget derives it (camhead-diag budget).
        const auto& dma = spec["dma"];
        const auto& mode = dma["mode"];
        camhead::budget::Mode sized;
        sized.width = mode["width"].get<int>();
        sized.height = mode["height"].get<int>();
        sized.k = mode["k"].get<int>();
        sized.displayWidth = mode["display_width"].get<int>();
        sized.displayHeight = mode["display_height"].get<int>();
        auto rig = camhead::calib::loadRig(board->rig, camhead::calib::RigFormat::camhead);
        REQUIRE(rig);
        auto budget = camhead::budget::compute(*board, *rig, *camhead::regs::findDesign(board->design), sized);
        REQUIRE(budget);
        REQUIRE(dma["regions"].size() == budget->memory.size());
        for (std::size_t i = 0; i < budget->memory.size(); ++i) {
            INFO(c.board << " region " << i << ": overlay.json's dma.regions must be camhead-diag budget's");
            CHECK(dma["regions"][i]["name"] == budget->memory[i].name);
            CHECK(dma["regions"][i]["count"] == budget->memory[i].count);
            CHECK(dma["regions"][i]["bytes"] == budget->memory[i].bytes);
        }
        CHECK(std::stoull(tree.get(pool, "size", "u")) == budget->poolBytes);
    }
}

TEST_CASE("the overlay generator refuses a board file that lacks an instance's UIO name", "[bsp]")
{
    const fs::path dir = fs::temp_directory_path() / ("camhead-bsp-bad-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    auto board = readJson(sourceDir / "bsp/zcu104-ring8/board.json");
    board["ip"].erase("stitcher");
    std::ofstream(dir / "board.json") << board.dump(2);
    fs::copy_file(sourceDir / "bsp/zcu104-ring8/overlay.json", dir / "overlay.json");
    const auto r = runCommand(std::string(CAMHEAD_PYTHON) + " " +
                              shellQuote(sourceDir / "tools/flash/gen_overlay.py") + " --design " +
                              shellQuote(sourceDir / "fpga-bitstreams/panohead") + " --board " +
                              shellQuote(dir) + " --out " + shellQuote(dir / "x.dtso"));
    fs::remove_all(dir);
    CHECK(r.status == 1);
    CHECK(r.output.find("no UIO name for instance stitcher") != std::string::npos);
}
