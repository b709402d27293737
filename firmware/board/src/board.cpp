// Board file loader: JSON to Board, with path-precise validation errors.
#include "camhead/board/board.hpp"
#include "camhead/board/ddr.hpp"
#include "camhead/chips/pca9548a.hpp"

#include "camhead/drivers/camera_sensor_properties.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/base/json.hpp"
#include "camhead/regs/regmap.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <set>

#ifndef CAMHEAD_DEFAULT_BSP_DIR
#define CAMHEAD_DEFAULT_BSP_DIR "bsp"
#endif

namespace camhead::board {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Reader = JsonReader;

std::string indexed(const std::string& path, const char* key, std::size_t i)
{
    return path + "." + key + "[" + std::to_string(i) + "]";
}

void readI2c(Reader& r, const json& root, Board& board)
{
    const json* list = r.array(root, "$", "i2c");
    for (std::size_t i = 0; list && i < list->size(); ++i) {
        const auto path = indexed("$", "i2c", i);
        const json& item = (*list)[i];
        if (item.is_object())
            r.onlyKeys(item, path, {"name", "device", "clock_hz", "description"});
        I2cBusDesc bus;
        bus.name = r.string(item, path, "name", true);
        bus.device = r.string(item, path, "device", !board.emulated);
        bus.clockHz = static_cast<std::uint32_t>(
            r.integer(item, path, "clock_hz", false, 400'000, 3'400'000));
        if (!r.failed() && bus.clockHz != 100'000 && bus.clockHz != 400'000 &&
            bus.clockHz != 1'000'000)
            r.problem(path + ".clock_hz", std::to_string(bus.clockHz) +
                                              " Hz is not 100000, 400000 or 1000000");
        board.i2cBuses.push_back(bus);
    }
}

void readMuxes(Reader& r, const json& root, Board& board)
{
    const json* list = r.array(root, "$", "i2c_muxes");
    for (std::size_t i = 0; list && i < list->size(); ++i) {
        const auto path = indexed("$", "i2c_muxes", i);
        const json& item = (*list)[i];
        if (item.is_object())
            r.onlyKeys(item, path, {"name", "part", "bus", "address", "reset_gpio", "description"});
        MuxDesc mux;
        mux.name = r.string(item, path, "name", true);
        mux.part = r.string(item, path, "part", true);
        mux.bus = r.string(item, path, "bus", true);
        mux.address = static_cast<std::uint8_t>(r.integer(item, path, "address", true, 0, 0x7f));
        mux.resetGpio = r.string(item, path, "reset_gpio", false);
        if (!r.failed() && mux.part != "pca9548a")
            r.problem(path + ".part", "unknown mux part \"" + mux.part + "\" (known: pca9548a)");
        if (!r.failed() && !board.findI2cBus(mux.bus))
            r.problem(path + ".bus", "no I2C bus named \"" + mux.bus + "\"");
        board.muxes.push_back(mux);
    }
}

void readSpi(Reader& r, const json& root, Board& board)
{
    const json* list = r.array(root, "$", "spi");
    for (std::size_t i = 0; list && i < list->size(); ++i) {
        const auto path = indexed("$", "spi", i);
        const json& item = (*list)[i];
        if (item.is_object())
            r.onlyKeys(item, path, {"name", "device", "mode", "speed_hz", "bits_per_word", "description"});
        SpiDesc spi;
        spi.name = r.string(item, path, "name", true);
        spi.device = r.string(item, path, "device", !board.emulated);
        spi.mode = static_cast<std::uint8_t>(r.integer(item, path, "mode", false, 0, 3));
        spi.speedHz = static_cast<std::uint32_t>(
            r.integer(item, path, "speed_hz", false, 10'000'000, 100'000'000));
        spi.bitsPerWord =
            static_cast<std::uint8_t>(r.integer(item, path, "bits_per_word", false, 8, 32));
        if (!r.failed() && spi.speedHz < 1'000)
            r.problem(path + ".speed_hz", std::to_string(spi.speedHz) +
                                              " Hz is below the minimum 1000 Hz");
        if (!r.failed() && spi.bitsPerWord == 0)
            r.problem(path + ".bits_per_word", "0 is not a word size (1 to 32)");
        for (const auto& other : board.spiDevices)
            if (!r.failed() && other.name == spi.name)
                r.problem(path + ".name", "SPI device \"" + spi.name + "\" is listed twice");
        board.spiDevices.push_back(spi);
    }
}

void readGpio(Reader& r, const json& root, Board& board)
{
    const json* list = r.array(root, "$", "gpio");
    std::set<std::string> names;
    for (std::size_t i = 0; list && i < list->size(); ++i) {
        const auto path = indexed("$", "gpio", i);
        const json& item = (*list)[i];
        if (item.is_object())
            r.onlyKeys(item, path, {"chip", "line", "active_low", "description"});
        GpioLineDesc line;
        line.chip = r.string(item, path, "chip", true);
        line.line = r.string(item, path, "line", true);
        line.activeLow = r.boolean(item, path, "active_low", false);
        if (!r.failed() && !names.insert(line.line).second)
            r.problem(path + ".line", "line \"" + line.line + "\" is declared twice");
        board.gpioLines.push_back(line);
    }
}

void checkGpioRef(Reader& r, const Board& board, const std::string& path, const std::string& name)
{
    if (!r.failed() && !name.empty() && !board.findGpio(name))
        r.problem(path, "no GPIO line named \"" + name + "\" in $.gpio");
}

// "capture": {"backend": "fpga" | "libcamera" | "v4l2", "camera": ID,
//             "video": NODE, "subdev": NODE, "controls": MODEL}; absent: fpga.
void readCapture(Reader& r, const json& item, const std::string& path, CaptureDesc& capture)
{
    const json* desc = r.member(item, path, "capture", false);
    if (!desc)
        return;
    const std::string where = path + ".capture";
    if (!desc->is_object()) {
        r.problem(where, "expected an object");
        return;
    }
    r.onlyKeys(*desc, where, {"backend", "camera", "video", "subdev", "controls"});
    const std::string backend = r.string(*desc, where, "backend", true);
    if (backend == "fpga") {
        capture.backend = CaptureDesc::Backend::fpga;
    } else if (backend == "libcamera") {
        capture.backend = CaptureDesc::Backend::libcamera;
        capture.camera = r.string(*desc, where, "camera", true);
    } else if (backend == "v4l2") {
        capture.backend = CaptureDesc::Backend::v4l2;
        capture.video = r.string(*desc, where, "video", true);
        capture.subdev = r.string(*desc, where, "subdev", false);
    } else if (!r.failed()) {
        r.problem(where + ".backend", "unknown capture backend \"" + backend + "\" (known: fpga, libcamera, v4l2)");
    }
    capture.controls = r.string(*desc, where, "controls", false);
}

void readSensors(Reader& r, const json& root, Board& board, const regs::Design& design)
{
    const json* list = r.array(root, "$", "sensors");
    std::set<int> slots;
    std::set<std::string> placements;
    std::set<std::string> receivers;
    for (std::size_t i = 0; list && i < list->size(); ++i) {
        const auto path = indexed("$", "sensors", i);
        const json& item = (*list)[i];
        SensorSlot s;
        // A misspelt key ("emu_arrays") must not quietly fall back to a default.
        if (item.is_object())
            r.onlyKeys(item, path, {"slot", "part", "capture", "bus", "mux", "channel", "address", "reset_gpio",
                                    "power_gpio", "receiver", "emu_array", "description"});
        s.slot = static_cast<int>(r.integer(item, path, "slot", true, 0, 63));
        s.part = r.string(item, path, "part", true);
        readCapture(r, item, path, s.capture);
        if (s.capture.backend != CaptureDesc::Backend::fpga) { // the kernel owns the sensor
            if (!r.failed() && !slots.insert(s.slot).second)
                r.problem(path + ".slot", "camera slot " + std::to_string(s.slot) + " is used twice");
            board.sensors.push_back(s);
            continue;
        }
        s.bus = r.string(item, path, "bus", true);
        s.mux = r.string(item, path, "mux", false);
        s.muxChannel =
            s.mux.empty() ? -1 : static_cast<int>(r.integer(item, path, "channel", true, 0, chips::pca9548a::channels - 1));
        s.resetGpio = r.string(item, path, "reset_gpio", false);
        s.powerGpio = r.string(item, path, "power_gpio", false);
        s.receiver = r.string(item, path, "receiver", true);
        if (r.member(item, path, "emu_array", false)) {
            const auto sides = r.numbers(item, path, "emu_array", true, 2, 2);
            const auto side = [](double v) { return v >= 2 && v <= 65535 && v == double(int(v)); };
            if (!r.failed() && !board.emulated)
                r.problem(path + ".emu_array", "an emulated pixel array is for emulated boards only");
            else if (!r.failed() && (!side(sides[0]) || !side(sides[1])))
                r.problem(path + ".emu_array", "expected [columns, rows], integers 2..65535");
            else if (!r.failed() && s.part != "cmv12000") // only its model renders a smaller array
                r.problem(path + ".emu_array", "the emulated " + s.part +
                                                   " renders its whole array; emu_array is for a cmv12000 slot");
            else if (!r.failed())
                s.emuArray = std::pair{int(sides[0]), int(sides[1])};
            const auto* part = drivers::findSensorProperties(s.part);
            if (!r.failed() && part && (s.emuArray->first > part->arrayWidth || s.emuArray->second > part->arrayHeight))
                r.problem(path + ".emu_array", std::to_string(s.emuArray->first) + "x" +
                                                   std::to_string(s.emuArray->second) + " is larger than the " +
                                                   std::string(part->part) + "'s " + std::to_string(part->arrayWidth) +
                                                   "x" + std::to_string(part->arrayHeight) + " array");
        }
        if (r.failed())
            break;
        if (s.part == "imx219") {
            s.busKind = SensorBus::i2c;
            s.address = static_cast<std::uint8_t>(r.integer(item, path, "address", true, 0, 0x7f));
            const auto* bus = board.findI2cBus(s.bus);
            if (!bus)
                r.problem(path + ".bus", "no I2C bus named \"" + s.bus + "\"");
        } else if (s.part == "cmv12000") {
            s.busKind = SensorBus::spi;
            bool found = false;
            for (const auto& spi : board.spiDevices)
                found = found || spi.name == s.bus;
            if (!found)
                r.problem(path + ".bus", "no SPI device named \"" + s.bus + "\"");
        } else {
            r.problem(path + ".part", "unknown sensor part \"" + s.part +
                                          "\" (known: imx219, cmv12000)");
        }
        if (!r.failed() && !s.mux.empty()) {
            const auto* mux = board.findMux(s.mux);
            if (!mux)
                r.problem(path + ".mux", "no I2C mux named \"" + s.mux + "\"");
            else if (mux->bus != s.bus)
                r.problem(path + ".mux", "mux \"" + s.mux + "\" is on bus \"" + mux->bus +
                                             "\", not \"" + s.bus + "\"");
        }
        checkGpioRef(r, board, path + ".reset_gpio", s.resetGpio);
        checkGpioRef(r, board, path + ".power_gpio", s.powerGpio);
        if (!r.failed() && !slots.insert(s.slot).second)
            r.problem(path + ".slot", "camera slot " + std::to_string(s.slot) + " is used twice");
        const std::string placement =
            s.bus + "/" + s.mux + "/" + std::to_string(s.muxChannel) + "/" + hex(s.address, 2);
        if (!r.failed() && s.busKind == SensorBus::i2c && !placements.insert(placement).second)
            r.problem(path + ".address",
                      "address " + hex(s.address, 2) + " on bus \"" + s.bus + "\"" +
                          (s.mux.empty() ? "" : " channel " + std::to_string(s.muxChannel) +
                                                    " of \"" + s.mux + "\"") +
                          " is taken by another sensor");
        // One chip select, one sensor: SPI has no addresses to tell two apart.
        if (!r.failed() && s.busKind == SensorBus::spi && !placements.insert("spi:" + s.bus).second)
            r.problem(path + ".bus", "SPI device \"" + s.bus + "\" already has a sensor");
        if (!r.failed()) {
            const auto* instance = design.findInstance(s.receiver);
            if (!instance || instance->ip->name != "camrx")
                r.problem(path + ".receiver", "\"" + s.receiver + "\" is not a camrx instance of design " +
                                                  std::string(design.name));
            else if (!receivers.insert(s.receiver).second)
                r.problem(path + ".receiver", "receiver \"" + s.receiver + "\" is used twice");
        }
        board.sensors.push_back(s);
    }
    if (!r.failed()) {
        const auto cameras = design.capability("cameras").value_or(0);
        if (board.sensors.size() > cameras)
            r.problem("$.sensors", std::to_string(board.sensors.size()) +
                                       " sensors but design " + std::string(design.name) +
                                       " receives at most " + std::to_string(cameras));
    }
}

void readIpWindows(Reader& r, const json& root, Board& board, const regs::Design& design)
{
    const json* ip = r.member(root, "$", "ip", !board.emulated);
    if (!ip)
        return;
    if (!ip->is_object()) {
        r.problem("$.ip", "expected an object mapping instance names to windows");
        return;
    }
    for (const auto& [instance, desc] : ip->items()) {
        const std::string path = "$.ip." + instance;
        if (!design.findInstance(instance)) {
            r.problem(path, "design " + std::string(design.name) + " has no instance \"" +
                                instance + "\"");
            return;
        }
        IpWindowDesc window;
        window.instance = instance;
        r.onlyKeys(desc, path, {"uio", "phys", "description"});
        window.uio = r.string(desc, path, "uio", false);
        if (r.member(desc, path, "phys", false))
            window.phys = r.integer(desc, path, "phys", true, 0, ~0ull);
        if (!r.failed() && window.uio.empty() == !window.phys.has_value())
            r.problem(path, "give exactly one of \"uio\" or \"phys\"");
        board.ipWindows.push_back(window);
    }
    if (r.failed() || board.emulated)
        return;
    for (const auto& instance : design.instances) {
        bool mapped = false;
        for (const auto& w : board.ipWindows)
            mapped = mapped || w.instance == instance.name;
        if (!mapped) {
            r.problem("$.ip", "instance \"" + std::string(instance.name) + "\" of design " +
                                  std::string(design.name) + " has no window (uio or phys)");
            return;
        }
    }
}

void readMemory(Reader& r, const json& root, Board& board)
{
    const json* memory = r.member(root, "$", "memory", true);
    if (!memory)
        return;
    // The keys of the other kind of board are refused, not ignored: a udmabuf on an emulated
    // board (or emu_size on a real one) would otherwise read as configured.
    r.onlyKeys(*memory, "$.memory",
               board.emulated ? std::set<std::string>{"emu_base", "emu_size", "ddr", "description"}
                              : std::set<std::string>{"udmabuf", "ddr", "description"});
    if (board.emulated) {
        board.memory.emuBase = r.integer(*memory, "$.memory", "emu_base", true, 0, ~0ull);
        board.memory.emuSize = r.integer(*memory, "$.memory", "emu_size", true, 0, 1ull << 34);
        if (!r.failed() && board.memory.emuSize < (1u << 20))
            r.problem("$.memory.emu_size", "emulated DDR must be at least 1 MiB");
        if (!r.failed() && board.memory.emuBase > ~0ull - board.memory.emuSize)
            r.problem("$.memory.emu_base", hex(board.memory.emuBase) + " + emu_size " +
                                               hex(board.memory.emuSize) +
                                               " runs past the end of the 64-bit address space");
    } else {
        board.memory.udmabuf = r.string(*memory, "$.memory", "udmabuf", true);
    }
    board.memory.ddr = r.string(*memory, "$.memory", "ddr", false);
    if (!r.failed() && !board.memory.ddr.empty() && !findDdrPreset(board.memory.ddr))
        r.problem("$.memory.ddr", "unknown DDR \"" + board.memory.ddr + "\" (known: " + ddrPresetNames() + ")");
}

void readHdmi(Reader& r, const json& root, Board& board)
{
    const json* desc = r.member(root, "$", "hdmi", false);
    if (!desc)
        return;
    HdmiDesc hdmi;
    r.onlyKeys(*desc, "$.hdmi",
               {"transmitter", "bus", "address", "edid_address", "hpd_gpio", "emu_monitor_edid", "description"});
    hdmi.transmitter = r.string(*desc, "$.hdmi", "transmitter", true);
    hdmi.bus = r.string(*desc, "$.hdmi", "bus", true);
    hdmi.address = static_cast<std::uint8_t>(r.integer(*desc, "$.hdmi", "address", false, 0x39, 0x7f));
    hdmi.edidAddress =
        static_cast<std::uint8_t>(r.integer(*desc, "$.hdmi", "edid_address", false, 0x3f, 0x7f));
    hdmi.hpdGpio = r.string(*desc, "$.hdmi", "hpd_gpio", false);
    const std::string edid = r.string(*desc, "$.hdmi", "emu_monitor_edid", false);
    if (r.failed())
        return;
    if (hdmi.transmitter != "adv7511")
        r.problem("$.hdmi.transmitter", "unknown HDMI transmitter \"" + hdmi.transmitter +
                                            "\" (known: adv7511)");
    else if (!board.findI2cBus(hdmi.bus))
        r.problem("$.hdmi.bus", "no I2C bus named \"" + hdmi.bus + "\"");
    else if (hdmi.address == hdmi.edidAddress)
        r.problem("$.hdmi.edid_address", "the EDID map cannot share the main map's address " +
                                             hex(hdmi.address, 2));
    checkGpioRef(r, board, "$.hdmi.hpd_gpio", hdmi.hpdGpio);
    if (!edid.empty()) {
        hdmi.emuMonitorEdid = board.file.parent_path() / edid;
        if (!r.failed() && !fs::exists(hdmi.emuMonitorEdid))
            r.problem("$.hdmi.emu_monitor_edid",
                      "EDID file " + hdmi.emuMonitorEdid.string() + " does not exist");
    }
    board.hdmi = hdmi;
}

} // namespace

const I2cBusDesc* Board::findI2cBus(const std::string& busName) const
{
    for (const auto& bus : i2cBuses)
        if (bus.name == busName)
            return &bus;
    return nullptr;
}

const MuxDesc* Board::findMux(const std::string& muxName) const
{
    for (const auto& mux : muxes)
        if (mux.name == muxName)
            return &mux;
    return nullptr;
}

const GpioLineDesc* Board::findGpio(const std::string& lineName) const
{
    for (const auto& line : gpioLines)
        if (line.line == lineName)
            return &line;
    return nullptr;
}

std::span<const std::string_view> cosimulatedIpTypes(Board::Cosim cosim)
{
    static constexpr std::string_view verilator[] = {"camrx", "stitcher"};
    if (cosim == Board::Cosim::verilator)
        return verilator;
    return {};
}

bool isCosimulated(const Board& board, std::string_view ipType)
{
    const auto types = cosimulatedIpTypes(board.cosim);
    return std::find(types.begin(), types.end(), ipType) != types.end();
}

namespace {

// "ptp": required with frame_sync "ptp", refused without it (docs/tile-link.md).
void readPtp(Reader& r, const json& root, Board& board)
{
    const json* ptp = r.member(root, "$", "ptp", !r.failed() && board.frameSync == FrameSync::ptp);
    if (r.failed() || !ptp)
        return;
    if (board.frameSync != FrameSync::ptp) {
        r.problem("$.ptp", "only with \"frame_sync\": \"ptp\"");
        return;
    }
    if (!ptp->is_object()) {
        r.problem("$.ptp", "must be an object");
        return;
    }
    r.onlyKeys(*ptp, "$.ptp",
               {"interface", "domain", "clock", "transport", "delay_mechanism", "time_stamping", "priority1",
                "log_sync_interval", "max_offset_ns", "config_dir"});
    PtpDesc desc;
    desc.interface = r.string(*ptp, "$.ptp", "interface", true);
    // A Linux interface name: 1..15 characters, none that would end a config line or a section.
    const bool nameOk = !desc.interface.empty() && desc.interface.size() <= 15 &&
                        std::all_of(desc.interface.begin(), desc.interface.end(), [](char c) {
                            return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
                        });
    if (!r.failed() && !nameOk)
        r.problem("$.ptp.interface", "\"" + desc.interface + "\" is not an interface name (1..15 of A-Z a-z 0-9 . _ -)");
    // ptp4l's section names: [IFACE] with one of these would merge into or open the wrong section.
    if (!r.failed() && (desc.interface == "global" || desc.interface == "unicast_master_table"))
        r.problem("$.ptp.interface", "\"" + desc.interface + "\" is a ptp4l section name, not an interface");
    desc.domain = static_cast<int>(r.integer(*ptp, "$.ptp", "domain", false, 0, 127));
    desc.priority1 = static_cast<int>(r.integer(*ptp, "$.ptp", "priority1", false, 128, 255));
    const auto pick = [&](const char* key, const std::vector<std::string>& names, const std::string& fallback) {
        const std::string value = r.string(*ptp, "$.ptp", key, false, fallback);
        for (std::size_t i = 0; i < names.size(); ++i)
            if (value == names[i])
                return int(i);
        if (!r.failed()) {
            std::string known;
            for (const auto& n : names)
                known += (known.empty() ? "" : ", ") + n;
            r.problem(std::string("$.ptp.") + key, "\"" + value + "\" is not one of " + known);
        }
        return 0;
    };
    desc.clock = static_cast<PtpDesc::Clock>(pick("clock", {"auto", "master", "slave"}, "auto"));
    desc.transport = static_cast<PtpDesc::Transport>(pick("transport", {"UDPv4", "UDPv6", "L2"}, "UDPv4"));
    desc.delay = static_cast<PtpDesc::Delay>(pick("delay_mechanism", {"E2E", "P2P"}, "E2E"));
    desc.hardwareTimestamps = pick("time_stamping", {"hardware", "software"}, "hardware") == 0;
    const double interval = r.number(*ptp, "$.ptp", "log_sync_interval", false, 0);
    if (!r.failed() && !(interval >= -7 && interval <= 4 && interval == std::floor(interval)))
        r.problem("$.ptp.log_sync_interval", "an integer -7..4 (log2 seconds between Sync messages)");
    desc.logSyncInterval = static_cast<int>(interval);
    desc.maxOffsetNs = r.number(*ptp, "$.ptp", "max_offset_ns", false, 1000);
    if (!r.failed() && !(desc.maxOffsetNs > 0 && desc.maxOffsetNs <= 1e9))
        r.problem("$.ptp.max_offset_ns", "0 < nanoseconds <= 1e9");
    const std::string dir = r.string(*ptp, "$.ptp", "config_dir", false, desc.configDir.string());
    if (!r.failed() && dir.empty())
        r.problem("$.ptp.config_dir", "an empty path");
    // The directory lands in the commands file's lines and ptp4l's: no blank or control character
    // may split or end one.
    if (!r.failed() && std::any_of(dir.begin(), dir.end(), [](char c) {
            return static_cast<unsigned char>(c) <= 0x20 || c == 0x7f;
        }))
        r.problem("$.ptp.config_dir", "a path without blanks or control characters");
    if (r.failed())
        return;
    desc.configDir = board.file.parent_path() / dir; // an absolute dir stays as it is
    board.ptp = desc;
}

// "role", "link" and "frame_sync" (docs/tile-link.md).
void readRole(Reader& r, const json& root, Board& board)
{
    const std::string role = r.string(root, "$", "role", false, "single");
    if (role == "cluster")
        board.role = Role::cluster;
    else if (role == "concentrator")
        board.role = Role::concentrator;
    else if (role != "single")
        r.problem("$.role", "\"" + role + "\" is not a role (known: single, cluster, concentrator)");
    const std::string sync = r.string(root, "$", "frame_sync", false, board.role == Role::cluster ? "link" : "local");
    if (sync == "link")
        board.frameSync = FrameSync::link;
    else if (sync == "ptp")
        board.frameSync = FrameSync::ptp;
    else if (sync != "local")
        r.problem("$.frame_sync", "\"" + sync + "\" is not a frame-sync source (known: local, link, ptp)");
    if (!r.failed() && board.role == Role::cluster && board.frameSync == FrameSync::local)
        r.problem("$.frame_sync", "a cluster takes its frame numbers from its concentrator: \"link\" (or \"ptp\")");
    if (!r.failed() && board.role != Role::cluster && board.frameSync == FrameSync::link)
        r.problem("$.frame_sync", "\"link\" is for a cluster; a " + std::string(roleName(board.role)) +
                                      " board keeps its own frame sync: \"local\" (or \"ptp\")");
    if (!r.failed() && board.frameSync == FrameSync::ptp && board.role == Role::single)
        r.problem("$.frame_sync", "\"ptp\" is for the boards of a head (\"role\": \"cluster\" or \"concentrator\")");
    if (!r.failed() && board.frameSync == FrameSync::ptp && board.emulated)
        r.problem("$.frame_sync", "an emulated board has no PTP hardware clock: \"link\" (a cluster) or \"local\"");
    readPtp(r, root, board);
    const json* link = r.member(root, "$", "link", board.role != Role::single);
    if (r.failed() || !link)
        return;
    if (board.role == Role::single) {
        r.problem("$.link", "a single board has no links (\"role\": \"cluster\" or \"concentrator\")");
        return;
    }
    const bool cluster = board.role == Role::cluster;
    if (link->is_object()) {
        if (cluster)
            r.onlyKeys(*link, "$.link", {"concentrator", "board", "partition", "bandwidth_bytes_per_s"});
        else
            r.onlyKeys(*link, "$.link",
                       {"listen", "clusters", "partition", "bandwidth_bytes_per_s", "late_frames", "late_min_s",
                        "join_timeout_s"});
    }
    LinkDesc desc;
    const char* endpointKey = cluster ? "concentrator" : "listen";
    desc.endpoint = r.string(*link, "$.link", endpointKey, true);
    if (!r.failed() && desc.endpoint.rfind("unix:", 0) != 0 && desc.endpoint.rfind("tcp:", 0) != 0)
        r.problem(std::string("$.link.") + endpointKey,
                  "\"" + desc.endpoint + "\" is not an endpoint (unix:PATH or tcp:HOST:PORT)");
    const std::string partition = r.string(*link, "$.link", "partition", true);
    if (cluster)
        desc.board = static_cast<int>(r.integer(*link, "$.link", "board", true, 0, 62));
    else {
        desc.clusters = static_cast<int>(r.integer(*link, "$.link", "clusters", true, 0, 63));
        desc.lateFrames = static_cast<int>(r.integer(*link, "$.link", "late_frames", false, 2, 60));
        desc.joinTimeoutS = r.number(*link, "$.link", "join_timeout_s", false, 60);
        desc.lateMinS = r.number(*link, "$.link", "late_min_s", false, 0.5);
        if (!r.failed() && !(desc.lateMinS >= 0 && desc.lateMinS <= 600))
            r.problem("$.link.late_min_s", "0 <= seconds <= 600");
        if (!r.failed() && desc.clusters < 1)
            r.problem("$.link.clusters", "a concentrator needs at least one cluster");
        if (!r.failed() && desc.lateFrames < 1)
            r.problem("$.link.late_frames", "at least 1 frame");
        if (!r.failed() && !(desc.joinTimeoutS > 0 && desc.joinTimeoutS <= 3600))
            r.problem("$.link.join_timeout_s", "0 < seconds <= 3600");
    }
    desc.bandwidthBytesPerS = r.number(*link, "$.link", "bandwidth_bytes_per_s", true);
    if (!r.failed() && !(desc.bandwidthBytesPerS > 0 && desc.bandwidthBytesPerS <= 1e12))
        r.problem("$.link.bandwidth_bytes_per_s", "a link's bandwidth must be > 0 and at most 1e12 bytes/s");
    if (r.failed())
        return;
    desc.partition = board.file.parent_path() / partition;
    if (!fs::is_regular_file(desc.partition / "partition.json"))
        r.problem("$.link.partition", "no partition.json in " + desc.partition.string() +
                                          " (camhead-lut partition writes one)");
    board.link = desc;
}

} // namespace

const char* ptpClockName(PtpDesc::Clock clock)
{
    return clock == PtpDesc::Clock::master ? "master" : clock == PtpDesc::Clock::slave ? "slave" : "auto";
}

const char* roleName(Role role)
{
    return role == Role::cluster ? "cluster" : role == Role::concentrator ? "concentrator" : "single";
}

Result<Board> parseBoard(const std::string& text, const fs::path& file)
{
    auto parsed = parseJsonDocument(text, file.string());
    if (!parsed)
        return fail(parsed.error());
    const json& root = *parsed;
    Reader r(file.string());
    Board board;
    board.file = file;
    const std::string schema = r.string(root, "$", "schema", true);
    if (!r.failed() && schema != "camhead-board/1")
        r.problem("$.schema", "\"" + schema + "\" is not camhead-board/1");
    if (root.is_object()) // a misspelt section ("sensor") must not read as an absent one
        r.onlyKeys(root, "$", {"schema", "name", "description", "emulated", "design", "rig", "bitstream", "i2c",
                               "i2c_muxes", "spi", "gpio", "sensors", "ip", "memory", "hdmi", "cosim", "role",
                               "link", "frame_sync", "ptp"});
    board.name = r.string(root, "$", "name", true);
    board.description = r.string(root, "$", "description", false);
    board.emulated = r.boolean(root, "$", "emulated", false);
    if (root.is_object() && root.contains("cosim")) {
        // Co-simulation: the emulated head takes some IP windows from verilated RTL
        // (firmware/platform/rtl); only builds configured with CAMHEAD_RTL have it.
        const std::string cosim = r.string(root, "$", "cosim", true);
        if (r.failed()) {
        } else if (cosim != "verilator") {
            r.problem("$.cosim", "\"" + cosim + "\" is not a co-simulation backend (known: verilator)");
        } else if (!board.emulated) {
            r.problem("$.cosim", "co-simulation is for emulated boards only (\"emulated\": true)");
        } else if (!CAMHEAD_HAVE_COSIM) {
            r.problem("$.cosim", "this build has no RTL co-simulation; configure with -DCAMHEAD_RTL=ON");
        } else {
            board.cosim = Board::Cosim::verilator;
        }
    }
    board.design = r.string(root, "$", "design", true);
    const std::string rig = r.string(root, "$", "rig", true);
    board.bitstream = r.string(root, "$", "bitstream", !board.emulated && !r.failed());
    if (r.failed())
        return fail(r.error());

    const regs::Design* design = regs::findDesign(board.design);
    if (!design) {
        std::string known;
        for (const auto* d : regs::designs())
            known += (known.empty() ? "" : ", ") + std::string(d->name);
        r.problem("$.design", "unknown PL design \"" + board.design + "\" (known: " + known + ")");
        return fail(r.error());
    }
    board.rig = file.parent_path() / rig;
    if (!fs::exists(board.rig))
        r.problem("$.rig", "rig file " + board.rig.string() + " does not exist");

    readI2c(r, root, board);
    readMuxes(r, root, board);
    readSpi(r, root, board);
    readGpio(r, root, board);
    for (std::size_t i = 0; i < board.muxes.size(); ++i)
        checkGpioRef(r, board, indexed("$", "i2c_muxes", i) + ".reset_gpio",
                     board.muxes[i].resetGpio);
    readSensors(r, root, board, *design);
    readIpWindows(r, root, board, *design);
    readMemory(r, root, board);
    readHdmi(r, root, board);
    readRole(r, root, board);
    if (r.failed())
        return fail(r.error());
    return board;
}

Result<Board> loadBoardFile(const fs::path& file)
{
    // Capped (kMaxTextFileBytes): --board /dev/zero is refused instead of read forever.
    auto text = readTextFileLimited(file.string());
    if (!text)
        return fail(text.error());
    return parseBoard(*text, file);
}

Result<Board> loadBoard(const std::string& nameOrPath, const fs::path& bspDir)
{
    fs::path path(nameOrPath);
    if (nameOrPath.find('/') == std::string::npos && !fs::exists(path))
        path = bspDir / nameOrPath;
    if (fs::is_directory(path))
        path /= "board.json";
    if (!fs::exists(path)) {
        std::string known;
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(bspDir, ec))
            if (fs::exists(entry.path() / "board.json"))
                known += (known.empty() ? "" : ", ") + entry.path().filename().string();
        return fail(Errc::not_found, "no board \"" + nameOrPath + "\" (looked for " +
                                         path.string() + "; boards in " + bspDir.string() +
                                         ": " + (known.empty() ? "none" : known) + ")");
    }
    return loadBoardFile(path);
}

fs::path defaultBspDir()
{
    if (const char* env = std::getenv("CAMHEAD_BSP_DIR"); env && *env)
        return env;
    return CAMHEAD_DEFAULT_BSP_DIR;
}

} // namespace camhead::board
