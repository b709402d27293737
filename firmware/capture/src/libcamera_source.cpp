// libcamera backend. Written against libcamera 0.0.3 (Debian 12): CameraManager,
// Camera::generateConfiguration/configure/createRequest/queueRequest/start/stop,
// FrameBufferAllocator, Request::reuse, ControlList get() returning std::optional.
#include "camhead/capture/libcamera_source.hpp"

#include <libcamera/libcamera.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <sys/mman.h>

namespace camhead::capture {

namespace {

using namespace libcamera;

std::optional<libcamera::PixelFormat> libcameraFormat(PixelFormat format)
{
    switch (format) {
    case PixelFormat::srggb10: return formats::SRGGB10;
    case PixelFormat::yuyv: return formats::YUYV;
    case PixelFormat::nv12: return formats::NV12;
    case PixelFormat::rgb888: return formats::BGR888; // bytes R, G, B: V4L2's RGB24
    }
    return std::nullopt;
}

// libcamera allows one CameraManager per process: every slot's source shares
// it (a board with several libcamera slots opens them all at bring-up).
Result<std::shared_ptr<CameraManager>> sharedManager()
{
    static std::weak_ptr<CameraManager> shared;
    if (auto manager = shared.lock())
        return manager;
    auto started = std::make_unique<CameraManager>();
    if (const int rc = started->start(); rc < 0)
        return fail(Errc::io, "libcamera: camera manager: " + std::string(std::strerror(-rc)));
    std::shared_ptr<CameraManager> manager(started.release(), [](CameraManager* m) {
        m->stop();
        delete m;
    });
    shared = manager;
    return manager;
}

class LibcameraSource final : public Source {
public:
    explicit LibcameraSource(std::string id) : id_(std::move(id)) {}

    ~LibcameraSource() override
    {
        (void)stop();
        if (camera_) {
            camera_->requestCompleted.disconnect(this);
            requests_.clear();
            for (auto& [address, length] : mappings_)
                ::munmap(address, length);
            allocator_.reset();
            camera_->release();
            camera_.reset();
        }
        manager_.reset(); // the last source of the process stops the manager
    }

    std::string describe() const override { return "libcamera " + id_; }
    Status open() override { return openCamera(); }

    Result<StreamFormat> configure(const StreamRequest& request) override
    {
        if (started_)
            return fail(Errc::busy, describe() + ": configure while streaming");
        if (auto status = openCamera(); !status)
            return fail(status.error());
        const auto wanted = libcameraFormat(request.format);
        const StreamRole role = request.format == PixelFormat::srggb10 ? StreamRole::Raw : StreamRole::VideoRecording;
        config_ = camera_->generateConfiguration({role});
        if (!config_ || config_->size() != 1)
            return fail(Errc::unsupported, describe() + ": no configuration for the stream role");
        StreamConfiguration& stream = config_->at(0);
        stream.pixelFormat = *wanted;
        stream.size = Size(unsigned(request.width), unsigned(request.height));
        stream.bufferCount = unsigned(request.buffers);
        if (config_->validate() == CameraConfiguration::Invalid)
            return fail(Errc::unsupported, describe() + ": " + stream.toString() + " is not possible");
        if (stream.pixelFormat != *wanted)
            return fail(Errc::unsupported, describe() + ": delivers " + stream.pixelFormat.toString() +
                                               ", not " + std::string(pixelFormatName(request.format)));
        if (const int rc = camera_->configure(config_.get()); rc < 0)
            return fail(Errc::io, describe() + ": configure: " + std::strerror(-rc));
        stream_ = stream.stream();
        allocator_ = std::make_unique<FrameBufferAllocator>(camera_);
        if (const int rc = allocator_->allocate(stream_); rc <= 0)
            return fail(Errc::no_memory, describe() + ": buffer allocation failed");
        const auto& buffers = allocator_->buffers(stream_);
        requests_.clear();
        pixels_.clear();
        for (std::size_t i = 0; i < buffers.size(); ++i) {
            FrameBuffer* buffer = buffers[i].get();
            const auto& planes = buffer->planes();
            const auto& last = planes.back();
            const std::size_t length = last.offset + last.length;
            void* address = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, planes.front().fd.get(), 0);
            if (address == MAP_FAILED)
                return fail(Errc::io, describe() + ": mmap of buffer " + std::to_string(i) + ": " + std::strerror(errno));
            mappings_.emplace_back(address, length);
            pixels_.push_back({static_cast<const std::uint8_t*>(address) + planes.front().offset, length - planes.front().offset});
            auto captureRequest = camera_->createRequest(i);
            if (!captureRequest || captureRequest->addBuffer(stream_, buffer) < 0)
                return fail(Errc::io, describe() + ": cannot create request " + std::to_string(i));
            requests_.push_back(std::move(captureRequest));
        }
        readLimits();
        format_ = {int(stream.size.width), int(stream.size.height), request.format, int(stream.stride),
                   stream.frameSize, int(buffers.size())};
        return format_;
    }

    Status start() override
    {
        if (requests_.empty())
            return fail(Errc::invalid_argument, describe() + ": start before configure");
        ControlList controls(controls::controls);
        controls.set(controls::AeEnable, false);
        if (const int rc = camera_->start(&controls); rc < 0)
            return fail(Errc::io, describe() + ": start: " + std::strerror(-rc));
        started_ = true;
        for (auto& request : requests_)
            if (auto status = queue(request.get()); !status)
                return status;
        return ok();
    }

    Result<Frame> waitFrame(hal::Nanos timeout) override
    {
        std::unique_lock lock(mutex_);
        for (;;) {
            if (!completedCv_.wait_for(lock, timeout, [&] { return !completed_.empty(); }))
                return fail(Errc::timeout, describe() + ": no frame within " +
                                               std::to_string(timeout.count() / 1'000'000) + " ms");
            Request* request = completed_.front();
            completed_.pop_front();
            const FrameBuffer* buffer = request->buffers().begin()->second;
            if (buffer->metadata().status != FrameMetadata::FrameSuccess) {
                lock.unlock();
                if (auto status = queue(request); !status)
                    return fail(status.error());
                lock.lock();
                continue;
            }
            Frame frame;
            frame.buffer = int(request->cookie());
            frame.sequence = buffer->metadata().sequence;
            frame.timestamp = hal::Nanos(std::int64_t(buffer->metadata().timestamp));
            frame.pixels = pixels_[std::size_t(frame.buffer)];
            frame.dmabufFd = buffer->planes().front().fd.get();
            const auto& metadata = request->metadata();
            frame.exposure.exposureUs = metadata.get(controls::ExposureTime).value_or(int32_t(applied_.exposureUs));
            frame.exposure.analogueGain = metadata.get(controls::AnalogueGain).value_or(float(applied_.analogueGain));
            return frame;
        }
    }

    Status release(const Frame& frame) override
    {
        if (frame.buffer < 0 || std::size_t(frame.buffer) >= requests_.size())
            return fail(Errc::invalid_argument, describe() + ": release of an unknown buffer");
        return queue(requests_[std::size_t(frame.buffer)].get());
    }

    Status stop() override
    {
        if (!started_)
            return ok();
        started_ = false;
        const int rc = camera_->stop(); // completes every queued request as cancelled
        std::lock_guard lock(mutex_);
        completed_.clear();
        if (rc < 0)
            return fail(Errc::io, describe() + ": stop: " + std::strerror(-rc));
        return ok();
    }

    ExposureLimits limits() const override { return limits_; }

    Result<Exposure> setExposure(const Exposure& request) override
    {
        if (!(request.exposureUs > 0) || !(request.analogueGain > 0))
            return fail(Errc::invalid_argument, describe() + ": exposure and gain must be positive");
        applied_ = {std::round(std::clamp(request.exposureUs, limits_.minExposureUs, limits_.maxExposureUs)),
                    std::clamp(request.analogueGain, limits_.minGain, limits_.maxGain)};
        pending_ = true;
        return applied_;
    }

private:
    Status openCamera()
    {
        if (camera_)
            return ok();
        auto manager = sharedManager();
        if (!manager)
            return fail(manager.error());
        manager_ = std::move(*manager);
        camera_ = manager_->get(id_);
        if (!camera_) {
            std::string known;
            for (const auto& camera : manager_->cameras())
                known += (known.empty() ? "" : ", ") + camera->id();
            return fail(Errc::not_found, "libcamera: no camera \"" + id_ + "\" (present: " +
                                             (known.empty() ? "none" : known) + ")");
        }
        if (camera_->acquire() < 0) {
            camera_.reset();
            return fail(Errc::busy, describe() + ": in use by another process");
        }
        camera_->requestCompleted.connect(this, &LibcameraSource::onCompleted);
        return ok();
    }

    void readLimits()
    {
        const auto& info = camera_->controls();
        limits_ = {1, 1e6, 1, 1};
        if (const auto it = info.find(&controls::ExposureTime); it != info.end()) {
            limits_.minExposureUs = it->second.min().get<int32_t>();
            limits_.maxExposureUs = it->second.max().get<int32_t>();
        }
        if (const auto it = info.find(&controls::AnalogueGain); it != info.end()) {
            limits_.minGain = it->second.min().get<float>();
            limits_.maxGain = it->second.max().get<float>();
        }
        applied_ = {std::clamp(10'000.0, limits_.minExposureUs, limits_.maxExposureUs), limits_.minGain};
    }

    Status queue(Request* request)
    {
        request->reuse(Request::ReuseBuffers);
        if (pending_) {
            request->controls().set(controls::ExposureTime, int32_t(applied_.exposureUs));
            request->controls().set(controls::AnalogueGain, float(applied_.analogueGain));
        }
        if (const int rc = camera_->queueRequest(request); rc < 0)
            return fail(Errc::io, describe() + ": queueRequest: " + std::strerror(-rc));
        return ok();
    }

    // libcamera's thread: hand completed requests to waitFrame().
    void onCompleted(Request* request)
    {
        if (request->status() == Request::RequestCancelled)
            return;
        {
            std::lock_guard lock(mutex_);
            completed_.push_back(request);
        }
        completedCv_.notify_one();
    }

    std::string id_;
    std::shared_ptr<CameraManager> manager_;
    std::shared_ptr<Camera> camera_;
    std::unique_ptr<CameraConfiguration> config_;
    Stream* stream_ = nullptr;
    std::unique_ptr<FrameBufferAllocator> allocator_;
    std::vector<std::unique_ptr<Request>> requests_;
    std::vector<std::pair<void*, std::size_t>> mappings_;
    std::vector<std::span<const std::uint8_t>> pixels_;
    StreamFormat format_;
    ExposureLimits limits_;
    Exposure applied_;
    bool pending_ = false;
    bool started_ = false;
    std::mutex mutex_;
    std::condition_variable completedCv_;
    std::deque<Request*> completed_;
};

} // namespace

std::unique_ptr<Source> makeLibcameraSource(const std::string& cameraId)
{
    return std::make_unique<LibcameraSource>(cameraId);
}

bool libcameraAvailable() { return true; }

} // namespace camhead::capture
