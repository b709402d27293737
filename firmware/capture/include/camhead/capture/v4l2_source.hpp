// A camera through plain V4L2: a capture video node (frames, MMAP buffers
// exported as dmabufs) and the sensor's sub-device (exposure and gain
// controls), for boards where libcamera has no pipeline handler.
#pragma once

#include "camhead/capture/sensor_controls.hpp"
#include "camhead/capture/source.hpp"
#include "camhead/capture/v4l2_io.hpp"

#include <deque>
#include <vector>

namespace camhead::capture {

// A value written now that reaches the pixels some frames later: which value
// a given frame was exposed with.
class DelayedValue {
public:
    explicit DelayedValue(double initial = 0) { history_.push_back({0, initial}); }
    void set(double value, std::uint64_t fromSequence);
    double at(std::uint64_t sequence) const;
    // Forget what no frame at or after `sequence` can need.
    void prune(std::uint64_t sequence);

private:
    struct Entry {
        std::uint64_t from;
        double value;
    };
    std::deque<Entry> history_;
};

struct V4l2SourceConfig {
    std::string video;   // "/dev/video0"
    std::string subdev;  // "/dev/v4l-subdev0"; empty: controls on the video node
    SensorControlModel controls;
};

class V4l2Source final : public Source {
public:
    V4l2Source(V4l2Io& io, V4l2SourceConfig config);
    ~V4l2Source() override;

    std::string describe() const override;
    Status open() override { return openNodes(); }
    Result<StreamFormat> configure(const StreamRequest& request) override;
    Status start() override;
    Result<Frame> waitFrame(hal::Nanos timeout) override;
    Status release(const Frame& frame) override;
    Status stop() override;
    ExposureLimits limits() const override { return limits_; }
    Result<Exposure> setExposure(const Exposure& request) override;

    double lineTimeUs() const { return lineTimeUs_; }

private:
    struct Buffer {
        void* cpu = nullptr;
        std::size_t length = 0;
        int dmabuf = -1;
        bool queued = false;
    };
    struct IntControl {
        std::int64_t min = 0, max = 0, step = 1, value = 0;
    };

    Status openNodes();
    Status readControls(int width);
    Result<IntControl> queryControl(int fd, std::uint32_t id, const char* name);
    Result<std::int64_t> readControl64(int fd, std::uint32_t id, const char* name);
    Status writeControl(int fd, std::uint32_t id, std::int64_t value, const char* name, std::int64_t& readBack);
    Status queue(int index);
    void freeBuffers();
    int controlFd() const { return subdevFd_ >= 0 ? subdevFd_ : videoFd_; }
    std::string where(const std::string& what) const;

    V4l2Io& io_;
    V4l2SourceConfig config_;
    int videoFd_ = -1;
    int subdevFd_ = -1;
    std::uint32_t bufferType_ = 0; // V4L2_BUF_TYPE_VIDEO_CAPTURE or _MPLANE
    StreamFormat format_;
    std::vector<Buffer> buffers_;
    bool streaming_ = false;
    IntControl exposureLines_, gainCode_;
    double lineTimeUs_ = 0;
    ExposureLimits limits_;
    DelayedValue exposureUs_, gain_;
    std::uint64_t nextSequence_ = 0; // the frame the sensor exposes next, as far as we know
};

} // namespace camhead::capture
