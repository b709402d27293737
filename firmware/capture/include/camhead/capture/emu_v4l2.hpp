// An emulated kernel camera: a V4L2 capture video node and its sensor
// sub-device, with the kernel's semantics for the ioctls a client uses
// (S_FMT adjusts instead of failing, REQBUFS adjusts the count, integer
// controls clamp and round to their step, DQBUF answers EAGAIN on a
// non-blocking fd, STREAMOFF returns every buffer, a gone device answers ENODEV).
//
// The sensor latches exposure and gain at each frame start; a value latched at
// the start of frame n reaches the pixels of frame n + delay - 1. A frame is
// delivered once the next frame has started. Each frame's pixels are a level
// proportional to exposure lines x analogue gain, so what a frame was exposed
// with can be read back from it; or, with a renderer (the emulated head's:
// the scene through the slot's rig camera), an SRGGB10 image of the scene at
// that exposure. Time is virtual: polling advances it.
#pragma once

#include "camhead/capture/sensor_controls.hpp"
#include "camhead/capture/v4l2_io.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <vector>

namespace camhead::capture {

// Renders one raw frame: `codes` holds width x height 10-bit RGGB samples,
// lines packed; exposure and gain are what the frame really got.
using EmuRenderer = std::function<void(std::span<std::uint16_t> codes, int width, int height, double exposureUs,
                                       double gain, std::uint64_t sequence)>;

struct EmuCameraSpec {
    std::string video = "/dev/video0";
    std::string subdev = "/dev/v4l-subdev0";
    bool multiplanar = false;
    bool exportDmabuf = true;
    std::vector<std::pair<int, int>> sizes{{1640, 1232}, {3280, 2464}, {640, 480}};
    std::vector<std::uint32_t> fourccs; // empty: SRGGB10 only
    std::int64_t pixelRate = 182'400'000;
    std::int32_t hblank = 1808;       // IMX219: 3448-pixel lines at 1640 wide
    std::int32_t exposureMin = 4, exposureMax = 1759, exposureDefault = 1600;
    std::int32_t gainMin = 0, gainMax = 232, gainDefault = 0;
    SensorControlModel controls;      // gain code model and latch delays
    std::int64_t framePeriodNs = 33'333'333;
    int firstFd = 100;     // handles count from here (several cameras on one EmuV4l2Hub)
    EmuRenderer renderer;  // empty: the exposure level fill
};

class EmuV4l2 final : public V4l2Io {
public:
    explicit EmuV4l2(EmuCameraSpec spec);

    Result<int> open(const std::string& path) override;
    void close(int fd) override;
    int ioctl(int fd, unsigned long request, void* argument) override;
    Result<void*> mmap(int fd, std::size_t length, std::int64_t offset) override;
    void munmap(void* address, std::size_t length) override;
    Result<bool> pollReadable(int fd, hal::Nanos timeout) override;

    // Faults and inspection for tests.
    void unplug() { gone_ = true; }
    bool unplugged() const { return gone_; }
    // The sensor stalls: the next poll waits its whole timeout and no frame starts.
    void stallNextPoll() { stall_ = true; }
    bool hasNode(const std::string& path) const
    {
        return path == spec_.video || (!spec_.subdev.empty() && path == spec_.subdev);
    }
    int firstFd() const { return spec_.firstFd; }
    // Virtual time of this camera (its frame starts so far x its frame period).
    std::int64_t nowNs() const { return nowNs_; }
    void corruptFrame(std::uint64_t sequence) { corrupt_.push_back(sequence); }
    std::uint64_t framesStarted() const { return started_; }
    std::uint64_t framesDropped() const { return dropped_; }
    int openHandles() const { return int(handles_.size()); }
    int mappedBuffers() const { return mapped_; }
    // The level a frame exposed with these settings carries (10-bit, clipped).
    static std::uint16_t levelOf(double lines, double gain);

private:
    enum class Node { video, subdev };
    struct Buffer {
        std::vector<std::uint8_t> memory;
        bool queued = false, done = false;
        std::uint32_t sequence = 0, flags = 0;
        std::int64_t timestampNs = 0;
    };
    struct Control {
        std::int64_t min, max, step, value;
        bool readOnly;
    };

    int videoIoctl(unsigned long request, void* argument);
    int subdevIoctl(unsigned long request, void* argument);
    int controlIoctl(unsigned long request, void* argument);
    void startFrame();
    void fill(Buffer& buffer, double lines, double gain) const;

    EmuCameraSpec spec_;
    std::map<int, Node> handles_;
    int nextFd_ = 100;
    bool gone_ = false;
    bool stall_ = false;
    // Format.
    int width_ = 0, height_ = 0, stride_ = 0;
    std::uint32_t fourcc_ = 0;
    std::size_t sizeImage_ = 0;
    std::vector<Buffer> buffers_;
    int mapped_ = 0;
    bool streaming_ = false;
    // Sensor.
    std::map<std::uint32_t, Control> controls_;
    struct Latched {
        std::uint64_t from;
        double lines, gain;
    };
    std::vector<Latched> exposureHistory_, gainHistory_;
    std::int64_t nowNs_ = 0;
    std::uint64_t started_ = 0; // frame starts so far
    std::uint64_t dropped_ = 0;
    std::vector<std::uint64_t> corrupt_;
};

// Several emulated cameras behind one V4l2Io, as a board's /dev holds several
// video nodes: open() goes to the camera owning the path, every other call to
// the camera owning the handle.
class EmuV4l2Hub final : public V4l2Io {
public:
    static constexpr int fdsPerCamera = 10'000;

    // Adds a camera (its handles get their own range); the hub owns it.
    EmuV4l2& add(EmuCameraSpec spec);
    // The camera owning a video or sub-device node; null when there is none.
    EmuV4l2* camera(const std::string& path);

    Result<int> open(const std::string& path) override;
    void close(int fd) override;
    int ioctl(int fd, unsigned long request, void* argument) override;
    Result<void*> mmap(int fd, std::size_t length, std::int64_t offset) override;
    void munmap(void* address, std::size_t length) override;
    Result<bool> pollReadable(int fd, hal::Nanos timeout) override;

private:
    EmuV4l2* owner(int fd);

    std::vector<std::unique_ptr<EmuV4l2>> cameras_;
    std::map<void*, EmuV4l2*> mappings_;
};

} // namespace camhead::capture
