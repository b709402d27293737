// selftest: register, bus, sensor, LUT, frame-sync and interrupt checks as a PASS/FAIL table.
#include "diag.hpp"

#include "camhead/drivers/imx219.hpp"
#include "camhead/drivers/pca9548.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/base/json.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace camhead::diag {

using nlohmann::json;

namespace {

struct Check {
    explicit Check(std::string checkName) : name(std::move(checkName)) {}

    std::string name;
    bool passed = true;
    std::string detail;      // what was checked, for a PASS
    std::vector<std::string> problems;

    void problem(std::string text)
    {
        passed = false;
        problems.push_back(std::move(text));
    }
};

const regs::Register& reg(const regs::Instance& instance, std::string_view name)
{
    return *instance.ip->findRegister(name);
}

// Read-modify-write of one field of a named register.
Status setField(Session& session, const regs::Instance& instance, std::string_view regName,
                std::string_view fieldName, std::uint32_t value)
{
    const auto& r = reg(instance, regName);
    const auto* field = r.findField(fieldName);
    auto current = session.read(instance, r.offset);
    if (!current)
        return fail(current.error());
    const std::uint32_t word = r.access == regs::Access::w1c ? field->insert(0, value)
                                                             : field->insert(*current, value);
    return session.write(instance, r.offset, word);
}

Check scratchCheck(Session& session)
{
    Check check{"scratch"};
    const auto& sysid = *session.design().findInstance("sysid");
    const auto& scratch = reg(sysid, "SCRATCH");
    auto original = session.read(sysid, scratch.offset);
    if (!original) {
        check.problem(original.error().message());
        return check;
    }
    std::uint32_t stuckLow = 0, stuckHigh = 0;
    for (int pass = 0; pass < 2; ++pass)
        for (unsigned bit = 0; bit < 32; ++bit) {
            const std::uint32_t pattern = pass == 0 ? 1u << bit : ~(1u << bit);
            auto s = session.write(sysid, scratch.offset, pattern);
            auto back = s ? session.read(sysid, scratch.offset) : Result<std::uint32_t>(fail(s.error()));
            if (!back) {
                check.problem("sysid.SCRATCH: " + back.error().message());
                return check;
            }
            stuckLow |= pattern & ~*back;
            stuckHigh |= ~pattern & *back;
        }
    (void)session.write(sysid, scratch.offset, *original);
    if (stuckLow)
        check.problem("sysid.SCRATCH bits " + hex(stuckLow, 8) + " stuck at 0 (walking ones and zeros)");
    if (stuckHigh)
        check.problem("sysid.SCRATCH bits " + hex(stuckHigh, 8) + " stuck at 1 (walking ones and zeros)");
    check.detail = "sysid.SCRATCH walking ones and zeros over 32 bits";
    return check;
}

// Read-only registers that are not live readings hold their reset values.
Check roResetCheck(Session& session)
{
    Check check{"ro-reset"};
    unsigned checked = 0;
    for (const auto& instance : session.design().instances) {
        // Analog readings, live STATUS flags and the bitstream's build time are
        // not reset constants; identity, geometry, counters and statistics are
        // until something runs.
        if (instance.ip->name == "sysmon")
            continue;
        for (const auto& r : instance.ip->registers) {
            if (r.access != regs::Access::ro || r.name == "BUILD_TIMESTAMP" || r.name == "STATUS")
                continue;
            auto value = session.read(instance, r.offset);
            ++checked;
            if (!value)
                check.problem(std::string(instance.name) + "." + std::string(r.name) + ": " +
                              value.error().message());
            else if (*value != r.reset)
                check.problem(std::string(instance.name) + "." + std::string(r.name) + " is " +
                              hex(*value, 8) + ", reset value " + hex(r.reset, 8));
        }
    }
    check.detail = std::to_string(checked) + " read-only registers at their reset values";
    return check;
}

// Where the board file puts I2C devices: every object in it with a "bus" naming
// an I2C bus and an "address" (switches, sensors, transmitters, ...), so a
// section added to the schema later is scanned too.
struct ExpectedDevice {
    std::string bus, mux;
    int channel = -1;
    std::uint8_t address = 0;
    std::string what; // "$.sensors[3]"
};

void collectDevices(const board::Board& board, const json& node, const std::string& path,
                    std::vector<ExpectedDevice>& out)
{
    if (node.is_array()) {
        for (std::size_t i = 0; i < node.size(); ++i)
            collectDevices(board, node[i], path + "[" + std::to_string(i) + "]", out);
        return;
    }
    if (!node.is_object())
        return;
    auto text = [&](const char* key) {
        auto it = node.find(key);
        return it != node.end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    auto number = [&](const char* key) -> std::optional<std::uint64_t> {
        auto it = node.find(key);
        if (it == node.end())
            return std::nullopt;
        if (it->is_number_unsigned())
            return it->get<std::uint64_t>();
        return it->is_string() ? parseNumber(it->get<std::string>(), 0x7f) : std::nullopt;
    };
    const std::string bus = text("bus");
    if (!bus.empty() && board.findI2cBus(bus))
        if (auto address = number("address"); address && *address <= 0x7f) {
            const std::string mux = text("mux");
            const auto channel = number("channel");
            out.push_back({bus, mux, mux.empty() || !channel ? -1 : int(*channel),
                           std::uint8_t(*address), path});
        }
    for (const auto& [key, value] : node.items())
        collectDevices(board, value, path + "." + key, out);
}

Check busScanCheck(Session& session)
{
    Check check{"bus-scan"};
    const auto& board = session.board();
    auto text = readTextFileLimited(board.file.string());
    auto file = text ? parseJsonDocument(*text, board.file.string()) : Result<json>(fail(text.error()));
    if (!file) {
        check.problem(file.error().message());
        return check;
    }
    std::vector<ExpectedDevice> devicesInFile;
    collectDevices(board, *file, "$", devicesInFile);
    unsigned segments = 0, devices = 0;
    for (const auto& busDesc : board.i2cBuses) {
        auto bus = session.platform().i2c(busDesc.name);
        if (!bus) {
            check.problem(bus.error().message());
            continue;
        }
        // (switch, channel) -> devices expected there; the bus's own devices answer on every channel.
        std::map<std::uint8_t, std::string> rootExpected;
        std::map<std::pair<std::string, int>, std::map<std::uint8_t, std::string>> channels;
        channels[{"", -1}] = {};
        for (const auto& device : devicesInFile) {
            if (device.bus != busDesc.name)
                continue;
            if (device.channel < 0)
                rootExpected[device.address] = device.what;
            else
                channels[{device.mux, device.channel}][device.address] = device.what;
        }
        for (const auto& [where, extra] : channels) {
            std::string name = busDesc.name;
            if (where.second >= 0) {
                const auto* mux = board.findMux(where.first);
                if (!mux) {
                    check.problem(busDesc.name + ": the board file names no switch '" + where.first + "'");
                    continue;
                }
                drivers::Pca9548 driver(**bus, mux->address);
                name += "/" + where.first + ".ch" + std::to_string(where.second);
                if (auto s = driver.select(unsigned(where.second)); !s) {
                    check.problem(name + ": cannot select: " + s.error().message());
                    continue;
                }
            }
            auto expected = rootExpected;
            expected.insert(extra.begin(), extra.end());
            ++segments;
            std::set<std::uint8_t> found;
            bool broken = false;
            for (int address = 0x03; address <= 0x77 && !broken; ++address) {
                auto ack = (*bus)->probe(std::uint8_t(address));
                if (!ack) {
                    check.problem(name + ": probe of " + hex(address, 2) + ": " + ack.error().message());
                    broken = true;
                } else if (*ack) {
                    found.insert(std::uint8_t(address));
                }
            }
            if (broken)
                continue;
            for (const auto& [address, what] : expected)
                if (!found.count(address))
                    check.problem(name + ": no answer at " + hex(address, 2) + " (" + what + ")");
            for (auto address : found)
                if (!expected.count(address))
                    check.problem(name + ": unexpected device at " + hex(address, 2));
            devices += unsigned(expected.size());
            if (where.second >= 0) {
                drivers::Pca9548 driver(**bus, board.findMux(where.first)->address);
                (void)driver.disableAll();
            }
        }
    }
    check.detail = std::to_string(segments) + " segments scanned, " + std::to_string(devices) +
                   " devices where the board file puts them";
    return check;
}

Check sensorIdCheck(const pipeline::BringupReport& report)
{
    Check check{"sensor-ids"};
    for (const auto& probe : report.sensors) {
        const std::string where = "slot " + std::to_string(probe.slot) + " " + probe.part + " at " + probe.where;
        if (probe.error)
            check.problem(where + ": " + probe.error->message());
        else if (probe.part == "imx219" && probe.chipId != drivers::Imx219::chipId)
            check.problem(where + ": chip id " + hex(probe.chipId.value_or(0), 4) + ", expected " +
                          hex(drivers::Imx219::chipId, 4));
    }
    check.detail = std::to_string(report.sensorsUp()) + " of " + std::to_string(report.sensors.size()) +
                   " sensors answer with their chip id";
    return check;
}

// A small LUT whose every pixel samples camera 0: enough for the stitcher's CRC check.
Result<std::vector<std::uint8_t>> testLut(const board::Board& board)
{
    lut::Lut table;
    table.grid = lut::PanoramaGrid::defaults(lut::GridType::equirect, 16, 8);
    table.k = 1;
    table.blend = lut::BlendMode::nearest;
    for (const auto& slot : board.sensors)
        table.cameras.push_back({"cam" + std::to_string(slot.slot), 1640, 1232, 0});
    if (table.cameras.empty())
        table.cameras.push_back({"cam0", 1640, 1232, 0});
    table.cameras[0].pixels = std::uint32_t(table.pixelCount());
    table.entries.resize(table.pixelCount());
    for (std::size_t i = 0; i < table.pixelCount(); ++i) {
        lut::Contribution c;
        c.x = std::uint16_t((i % 16) << lut::Contribution::kPositionFracBits);
        c.y = std::uint16_t((i / 16) << lut::Contribution::kPositionFracBits);
        c.camera = 0;
        c.weight = std::uint16_t(lut::Contribution::kWeightOne);
        c.gain = 1 << lut::Contribution::kGainFracBits;
        table.entries[i] = c.pack();
    }
    return lut::serializeLut(table);
}

// The LUT a --lut FILE names, read and checked before the selftest touches the head: a file
// that cannot be read or is not a LUT is a usage error, not a failed check.
Result<std::vector<std::uint8_t>> userLut(const std::string& file)
{
    auto parsed = lut::readLutFile(file);
    if (!parsed)
        return fail(parsed.error());
    // The verified file's bytes again, without a second read: the format is deterministic.
    auto serialized = lut::serializeLut(*parsed);
    if (!serialized)
        return fail(Errc::invalid_argument, file + ": " + serialized.error().message());
    return serialized;
}

// Uploads `bytes` (the --lut file's, or none: the board's test LUT) and checks the stitcher's CRC.
Check lutCheck(Session& session, std::optional<std::vector<std::uint8_t>> given, const std::string& givenName)
{
    Check check{"lut-crc"};
    std::vector<std::uint8_t> bytes;
    std::string what = "test LUT 16x8 K=1";
    if (given) {
        bytes = std::move(*given);
        what = givenName;
    } else {
        auto made = testLut(session.board());
        if (!made) {
            check.problem("test LUT: " + made.error().message());
            return check;
        }
        bytes = std::move(*made);
    }
    const auto& stitcher = *session.design().findInstance("stitcher");
    auto window = session.window("stitcher");
    if (!window) {
        check.problem(window.error().message());
        return check;
    }
    auto irq = session.platform().irq("stitcher");
    drivers::StitcherDriver driver(**window, irq ? *irq : nullptr, session.platform().dma());
    const unsigned maxK = session.design().capability("max_contributions").value_or(1);
    if (auto s = driver.loadLut(bytes, maxK); !s) {
        check.problem("upload: " + s.error().message());
        return check;
    }
    // lut-crc: the emulated head flips its bit at the first frame; selftest streams none
    // before this check, so it flips the bit of its own upload.
    if (session.hasFault(platform::EmuFault::Kind::lutCrc))
        if (auto* memory = session.platform().memoryAccess()) {
            const auto lo = session.read(stitcher, reg(stitcher, "LUT_ADDR_LO").offset);
            const auto hi = session.read(stitcher, reg(stitcher, "LUT_ADDR_HI").offset);
            const std::uint64_t address = std::uint64_t(hi.value_or(0)) << 32 | lo.value_or(0);
            if (auto mem = memory->mapMemory(address, bytes.size()); mem)
                (*mem)[bytes.size() - 1] ^= 0x01;
        }
    if (auto s = setField(session, stitcher, "CTRL", "START", 1); !s) {
        check.problem("start: " + s.error().message());
        return check;
    }
    auto expected = session.read(stitcher, reg(stitcher, "LUT_CRC_EXPECTED").offset);
    auto computed = session.read(stitcher, reg(stitcher, "LUT_CRC_COMPUTED").offset);
    auto code = session.read(stitcher, reg(stitcher, "ERR_CODE").offset);
    if (!expected || !computed || !code) {
        check.problem("stitcher registers unreadable");
        return check;
    }
    const auto* codeField = reg(stitcher, "ERR_CODE").findField("CODE");
    const auto* lutCrc = codeField->findEnum("LUT_CRC");
    if (*computed != *expected || (lutCrc && codeField->extract(*code) == lutCrc->value))
        check.problem("stitcher computed LUT CRC " + hex(*computed, 8) + ", expected " + hex(*expected, 8) +
                      " (" + what + ")");
    // Leave the stitcher as reset left it.
    (void)setField(session, stitcher, "CTRL", "SOFT_RESET", 1);
    check.detail = what + ": stitcher CRC " + hex(*computed, 8) + " matches LUT_CRC_EXPECTED";
    return check;
}

// Frame sync on for a few periods: its counter advances and it interrupts.
void frameChecks(Session& session, Check& counters, Check& irqCheck)
{
    const auto& sysid = *session.design().findInstance("sysid");
    auto count = [&]() { return session.read(sysid, reg(sysid, "FSYNC_COUNT").offset); };
    auto before = count();
    Status s = before ? setField(session, sysid, "FSYNC_CTRL", "ENABLE", 1) : Status(fail(before.error()));
    if (!s) {
        counters.problem("sysid.FSYNC_CTRL: " + s.error().message());
        irqCheck.problem("frame sync not running");
        return;
    }
    constexpr unsigned waitMs = 200;
    session.sleepMs(waitMs);
    auto after = count();
    if (!after)
        counters.problem("sysid.FSYNC_COUNT: " + after.error().message());
    else if (*after <= *before)
        counters.problem("sysid.FSYNC_COUNT stayed at " + std::to_string(*before) + " for " +
                         std::to_string(waitMs) + " ms with FSYNC_CTRL.ENABLE set");
    else
        counters.detail = "sysid.FSYNC_COUNT " + std::to_string(*before) + " -> " + std::to_string(*after) +
                          " in " + std::to_string(waitMs) + " ms";

    auto irq = session.irq("sysid");
    if (!irq) {
        irqCheck.problem(irq.error().message());
    } else {
        Status setup = setField(session, sysid, "IRQ_STATUS", "FRAME_SYNC", 1);
        if (setup)
            setup = setField(session, sysid, "IRQ_MASK", "FRAME_SYNC", 1);
        if (setup)
            setup = setField(session, sysid, "CTRL", "IRQ_ENABLE", 1);
        if (setup)
            setup = (*irq)->enable();
        if (!setup) {
            irqCheck.problem("setup: " + setup.error().message());
        } else if (auto event = (*irq)->wait(std::chrono::milliseconds(waitMs)); !event) {
            irqCheck.problem("frame-sync interrupt: " + event.error().message());
        } else {
            irqCheck.detail = "frame-sync interrupt delivered on the sysid line (event " +
                              std::to_string(*event) + ")";
        }
        (void)setField(session, sysid, "CTRL", "IRQ_ENABLE", 0);
        (void)setField(session, sysid, "IRQ_MASK", "FRAME_SYNC", 0);
        (void)setField(session, sysid, "IRQ_STATUS", "FRAME_SYNC", 1);
    }
    (void)setField(session, sysid, "FSYNC_CTRL", "ENABLE", 0);
}

} // namespace

int cmdSelftest(Session& session, const Args& args)
{
    if (!args.positional.empty())
        return usageError("selftest", "takes no arguments besides --lut FILE");
    std::optional<std::vector<std::uint8_t>> given;
    std::string givenName;
    if (args.has("--lut")) {
        givenName = args.options.at("--lut");
        auto bytes = userLut(givenName);
        if (!bytes)
            return usageError("selftest", "--lut " + bytes.error().message());
        given = std::move(*bytes);
    }
    std::vector<Check> checks;
    // Register checks first, while the head is as reset (or bring-up) left it.
    checks.push_back(roResetCheck(session));
    checks.push_back(scratchCheck(session));
    auto report = session.ensureBringup();
    if (!report) {
        Check bringup{"bring-up"};
        bringup.problem(report.error().message());
        checks.push_back(bringup);
    } else {
        checks.push_back(busScanCheck(session));
        checks.push_back(sensorIdCheck(**report));
    }
    checks.push_back(lutCheck(session, std::move(given), givenName));
    Check counters{"frame-counters"};
    Check irq{"irq"};
    frameChecks(session, counters, irq);
    checks.push_back(counters);
    checks.push_back(irq);

    unsigned failed = 0;
    json list = json::array();
    for (const auto& check : checks) {
        failed += check.passed ? 0 : 1;
        list.push_back({{"name", check.name}, {"result", check.passed ? "PASS" : "FAIL"},
                        {"detail", check.detail}, {"problems", check.problems}});
    }
    if (session.options().json) {
        printJson({{"board", session.board().name}, {"checks", list},
                   {"passed", checks.size() - failed}, {"failed", failed}});
    } else {
        std::printf("%-15s %-6s %s\n", "check", "result", "detail");
        for (const auto& check : checks) {
            if (check.passed) {
                std::printf("%-15s PASS   %s\n", check.name.c_str(), check.detail.c_str());
                continue;
            }
            for (std::size_t i = 0; i < check.problems.size(); ++i)
                std::printf("%-15s FAIL   %s\n", check.name.c_str(), check.problems[i].c_str());
        }
        std::printf("selftest on %s: %zu passed, %u failed\n", session.board().name.c_str(),
                    checks.size() - failed, failed);
    }
    return failed ? exitFailed : exitOk;
}

} // namespace camhead::diag
