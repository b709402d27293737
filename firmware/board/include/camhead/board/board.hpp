// A camera board described as data (bsp/<board>/board.json), loaded and validated.
#pragma once

#include "camhead/base/result.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace camhead::board {

struct I2cBusDesc {
    std::string name;    // board-local name, "cam-i2c"
    std::string device;  // Linux: "/dev/i2c-1"; emulated: unused
    std::uint32_t clockHz = 400'000;
};

struct MuxDesc {
    std::string name; // "mux70"
    std::string part; // "pca9548a"
    std::string bus;  // I2cBusDesc::name
    std::uint8_t address = 0x70;
    std::string resetGpio; // optional line name (active low)
};

struct SpiDesc {
    std::string name;   // "cmv-spi"
    std::string device; // "/dev/spidev1.0"
    std::uint8_t mode = 0;
    std::uint32_t speedHz = 10'000'000;
    std::uint8_t bitsPerWord = 8;
};

struct GpioLineDesc {
    std::string chip; // gpiochip label, "zynqmp_gpio" or "gpiochip0"
    std::string line; // gpio-line-names entry
    bool activeLow = false;
};

enum class SensorBus : std::uint8_t { i2c, spi };

// Where a slot's pixels come from: one of our PL receivers (the sensor on our
// I2C/SPI), or a kernel-driven camera (the kernel owns the sensor; the
// firmware still sets its exposure and stitches its frames).
struct CaptureDesc {
    enum class Backend : std::uint8_t { fpga, libcamera, v4l2 };
    Backend backend = Backend::fpga;
    std::string camera;   // libcamera camera id
    std::string video;    // v4l2: capture video node, "/dev/video0"
    std::string subdev;   // v4l2: sensor sub-device with the controls (optional)
    std::string controls; // sensor control model; empty: the part's
};

struct SensorSlot {
    int slot = 0;          // camera index in the rig
    std::string part;      // "imx219", "cmv12000"
    SensorBus busKind = SensorBus::i2c;
    std::string bus;       // I2C bus or SPI device name
    std::string mux;       // empty: directly on the bus
    int muxChannel = -1;
    std::uint8_t address = 0; // I2C only
    std::string resetGpio; // line name
    std::string powerGpio; // line name, optional
    std::string receiver;  // IP instance receiving its pixels, "camrx3" (fpga capture)
    CaptureDesc capture;
    // "emu_array" (emulated boards only): the emulated part's pixel array, smaller than the
    // real one so that tests stay fast; its model and its driver's modes use it.
    std::optional<std::pair<int, int>> emuArray;
};

struct IpWindowDesc {
    std::string instance;          // "camrx0", an instance of the design
    std::string uio;               // UIO device name, or
    std::optional<std::uint64_t> phys; // physical address through /dev/mem
};

struct MemoryDesc {
    std::string udmabuf;        // real boards: u-dma-buf device name
    std::uint64_t emuBase = 0;  // emulated boards: DDR window for DMA buffers
    std::uint64_t emuSize = 0;
    std::string ddr; // optional: the DDR the PL reads and writes, a DdrPreset name (board/ddr.hpp)
};

// The HDMI transmitter (optional "hdmi" section): its bus, addresses and hot-plug line.
struct HdmiDesc {
    std::string transmitter = "adv7511";
    std::string bus;                      // I2cBusDesc::name
    std::uint8_t address = 0x39;          // main map
    std::uint8_t edidAddress = 0x3f;      // where the EDID map is programmed
    std::string hpdGpio;                  // optional line name
    std::filesystem::path emuMonitorEdid; // emulated boards: the virtual monitor's EDID
};

// A head of several boards (issue #22, docs/tile-link.md): what this board is in it.
// single: today's one board (cameras, stitcher and outputs); cluster: stitches its share of a
// partition and sends its tiles to a concentrator; concentrator: assembles the clusters' tiles
// into the panorama and feeds the outputs.
enum class Role : std::uint8_t { single, cluster, concentrator };
const char* roleName(Role role);
// Where frame numbers and timing come from: this board's frame-sync generator, (a cluster) the
// concentrator's sync and credit over the tile link, or (a cluster or a concentrator on real
// hardware) PTP: the board's clock disciplined by linuxptp (ptp4l and phc2sys, their config
// files written by the firmware, "ptp" below); a cluster still numbers its frames from the
// link's sync, and its tiles carry the PTP time. Emulated boards have no PTP clock: refused.
enum class FrameSync : std::uint8_t { local, link, ptp };

// The "ptp" section (frame_sync "ptp"; docs/tile-link.md): what ptp4l's and phc2sys's config
// files say (cluster::ptp4lConfig) and the offset bound the board reports beyond.
struct PtpDesc {
    std::string interface;             // the network interface ptp4l runs on (eth0)
    int domain = 0;                    // domainNumber, 0..127
    enum class Clock : std::uint8_t { automatic, master, slave } clock = Clock::automatic;
    enum class Transport : std::uint8_t { udpv4, udpv6, l2 } transport = Transport::udpv4;
    enum class Delay : std::uint8_t { e2e, p2p } delay = Delay::e2e;
    bool hardwareTimestamps = true;    // time_stamping hardware (else software)
    int priority1 = 128;               // the best-master-clock priority, 0..255
    int logSyncInterval = 0;           // log2 seconds between Syncs, -7..4
    double maxOffsetNs = 1000;         // |master_offset| above this is reported, not accepted
    std::filesystem::path configDir = "/run/camhead/ptp"; // where the firmware writes the files
};
const char* ptpClockName(PtpDesc::Clock clock);

// The "link" section of a cluster or a concentrator.
struct LinkDesc {
    std::string endpoint;            // cluster: "concentrator", where it listens; concentrator: "listen"
    std::filesystem::path partition; // the camhead-lut partition folder, resolved against the board folder
    int board = -1;                  // cluster: its board index in the partition
    int clusters = 0;                // concentrator: how many clusters the partition has
    double bandwidthBytesPerS = 0;   // each link's modelled bandwidth (bytes per second)
    int lateFrames = 2;              // concentrator: frames a cluster may be late before it is lost
    double lateMinS = 0.5;           // concentrator: ... and never less than this wall time
    double joinTimeoutS = 60;        // concentrator: how long the start waits for every cluster
};

struct Board {
    std::filesystem::path file; // where it was loaded from
    std::string name;
    std::string description;
    bool emulated = false;
    // "cosim" (emulated boards only): some IP windows are simulated RTL instead of the models.
    enum class Cosim { none, verilator } cosim = Cosim::none;
    std::string design;            // expected PL design
    std::filesystem::path rig;     // rig calibration, resolved against the board folder
    std::string bitstream;         // firmware file name for fpga_manager (real boards)
    std::vector<I2cBusDesc> i2cBuses;
    std::vector<MuxDesc> muxes;
    std::vector<SpiDesc> spiDevices;
    std::vector<GpioLineDesc> gpioLines;
    std::vector<SensorSlot> sensors;
    std::vector<IpWindowDesc> ipWindows; // empty on emulated boards: every instance is modelled
    MemoryDesc memory;
    std::optional<HdmiDesc> hdmi;
    Role role = Role::single;
    std::optional<LinkDesc> link; // cluster and concentrator
    FrameSync frameSync = FrameSync::local;
    std::optional<PtpDesc> ptp; // frame_sync "ptp"

    const I2cBusDesc* findI2cBus(const std::string& name) const;
    const MuxDesc* findMux(const std::string& name) const;
    const GpioLineDesc* findGpio(const std::string& line) const;
};

// Load and validate. Errors name the file, the JSON path and what is wrong:
// "bsp/x/board.json: $.sensors[2].address: 0x90 is not a 7-bit I2C address".
// The IP types a co-simulation backend takes from simulated RTL (the other windows stay models):
// one list for the backend that builds the cores and for the checks that refuse, before bring-up,
// what needs a model's register file (hw-set).
std::span<const std::string_view> cosimulatedIpTypes(Board::Cosim cosim);
bool isCosimulated(const Board& board, std::string_view ipType);

Result<Board> loadBoardFile(const std::filesystem::path& file);
Result<Board> parseBoard(const std::string& text, const std::filesystem::path& file);

// NAME (a folder under bspDir) or a PATH to a board.json or its folder.
Result<Board> loadBoard(const std::string& nameOrPath, const std::filesystem::path& bspDir);

// The bsp/ folder of this source tree or installation: $CAMHEAD_BSP_DIR, else
// the compiled-in default.
std::filesystem::path defaultBspDir();

} // namespace camhead::board
