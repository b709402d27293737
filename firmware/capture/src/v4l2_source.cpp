// V4L2 capture: video node with MMAP buffers (exported as dmabufs), sensor
// controls on the sub-device. Written against include/uapi/linux/videodev2.h.
#include "camhead/capture/v4l2_source.hpp"

#include <linux/v4l2-controls.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fcntl.h>

namespace camhead::capture {

namespace {

std::string errnoText(int negativeErrno) { return std::strerror(-negativeErrno); }

Errc errcOf(int negativeErrno)
{
    switch (-negativeErrno) {
    case ENODEV: return Errc::device_gone;
    case EBUSY: return Errc::busy;
    case EINVAL: return Errc::invalid_argument;
    case ENOTTY: return Errc::unsupported;
    case ENOMEM: return Errc::no_memory;
    case ETIMEDOUT: return Errc::timeout;
    default: return Errc::io;
    }
}

std::int64_t roundToStep(double value, std::int64_t min, std::int64_t max, std::int64_t step)
{
    step = std::max<std::int64_t>(step, 1);
    const double clamped = std::clamp(value, double(min), double(max));
    const auto steps = static_cast<std::int64_t>(std::llround((clamped - double(min)) / double(step)));
    return std::min(max, min + steps * step);
}

} // namespace

void DelayedValue::set(double value, std::uint64_t fromSequence)
{
    // A later write for the same or an earlier frame replaces what it overtakes.
    while (history_.size() > 1 && history_.back().from >= fromSequence)
        history_.pop_back();
    if (history_.size() == 1 && history_.back().from >= fromSequence)
        history_.back() = {fromSequence, value};
    else
        history_.push_back({fromSequence, value});
}

double DelayedValue::at(std::uint64_t sequence) const
{
    double value = history_.front().value;
    for (const auto& entry : history_) {
        if (entry.from > sequence)
            break;
        value = entry.value;
    }
    return value;
}

void DelayedValue::prune(std::uint64_t sequence)
{
    while (history_.size() > 1 && history_[1].from <= sequence)
        history_.pop_front();
}

V4l2Source::V4l2Source(V4l2Io& io, V4l2SourceConfig config) : io_(io), config_(std::move(config)) {}

V4l2Source::~V4l2Source()
{
    if (streaming_)
        (void)stop();
    freeBuffers();
    if (subdevFd_ >= 0)
        io_.close(subdevFd_);
    if (videoFd_ >= 0)
        io_.close(videoFd_);
}

std::string V4l2Source::describe() const
{
    return "v4l2 " + config_.video + (config_.subdev.empty() ? "" : " + " + config_.subdev);
}

std::string V4l2Source::where(const std::string& what) const { return config_.video + ": " + what; }

Status V4l2Source::openNodes()
{
    if (videoFd_ >= 0)
        return ok();
    auto video = io_.open(config_.video);
    if (!video)
        return fail(video.error());
    videoFd_ = *video;
    v4l2_capability cap{};
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_QUERYCAP, &cap); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_QUERYCAP: " + errnoText(rc) + " (not a V4L2 device?)"));
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (caps & V4L2_CAP_VIDEO_CAPTURE)
        bufferType_ = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    else if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
        bufferType_ = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
    else
        return fail(Errc::unsupported, where("not a video capture device (" +
                                             std::string(reinterpret_cast<const char*>(cap.driver)) + ")"));
    if (!(caps & V4L2_CAP_STREAMING))
        return fail(Errc::unsupported, where("no streaming I/O (V4L2_CAP_STREAMING)"));
    if (!config_.subdev.empty()) {
        auto subdev = io_.open(config_.subdev);
        if (!subdev)
            return fail(subdev.error());
        subdevFd_ = *subdev;
    }
    return ok();
}

Result<V4l2Source::IntControl> V4l2Source::queryControl(int fd, std::uint32_t id, const char* name)
{
    v4l2_queryctrl q{};
    q.id = id;
    if (const int rc = io_.ioctl(fd, VIDIOC_QUERYCTRL, &q); rc < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED))
        return fail(Errc::not_found, where(std::string("the sensor has no ") + name + " control"));
    v4l2_control c{};
    c.id = id;
    if (const int rc = io_.ioctl(fd, VIDIOC_G_CTRL, &c); rc < 0)
        return fail(errcOf(rc), where(std::string("VIDIOC_G_CTRL ") + name + ": " + errnoText(rc)));
    return IntControl{q.minimum, q.maximum, std::max<std::int64_t>(1, q.step), c.value};
}

Result<std::int64_t> V4l2Source::readControl64(int fd, std::uint32_t id, const char* name)
{
    v4l2_ext_control c{};
    c.id = id;
    v4l2_ext_controls list{};
    list.which = V4L2_CTRL_WHICH_CUR_VAL;
    list.count = 1;
    list.controls = &c;
    if (const int rc = io_.ioctl(fd, VIDIOC_G_EXT_CTRLS, &list); rc < 0)
        return fail(Errc::not_found, where(std::string("the sensor has no readable ") + name +
                                           " control (" + errnoText(rc) + ")"));
    const std::int64_t value = c.value64; // a packed field: copy it out
    return value;
}

Status V4l2Source::writeControl(int fd, std::uint32_t id, std::int64_t value, const char* name,
                                std::int64_t& readBack)
{
    v4l2_control c{};
    c.id = id;
    c.value = std::int32_t(value);
    if (const int rc = io_.ioctl(fd, VIDIOC_S_CTRL, &c); rc < 0)
        return fail(errcOf(rc), where(std::string("VIDIOC_S_CTRL ") + name + " = " +
                                      std::to_string(value) + ": " + errnoText(rc)));
    c = {};
    c.id = id;
    if (const int rc = io_.ioctl(fd, VIDIOC_G_CTRL, &c); rc < 0)
        return fail(errcOf(rc), where(std::string("VIDIOC_G_CTRL ") + name + ": " + errnoText(rc)));
    readBack = c.value;
    return ok();
}

Status V4l2Source::readControls(int width)
{
    const int fd = controlFd();
    auto exposure = queryControl(fd, V4L2_CID_EXPOSURE, "V4L2_CID_EXPOSURE");
    if (!exposure)
        return fail(exposure.error());
    auto gain = queryControl(fd, V4L2_CID_ANALOGUE_GAIN, "V4L2_CID_ANALOGUE_GAIN");
    if (!gain)
        return fail(gain.error());
    auto pixelRate = readControl64(fd, V4L2_CID_PIXEL_RATE, "V4L2_CID_PIXEL_RATE");
    if (!pixelRate)
        return fail(pixelRate.error());
    auto hblank = queryControl(fd, V4L2_CID_HBLANK, "V4L2_CID_HBLANK");
    if (!hblank)
        return fail(hblank.error());
    if (*pixelRate <= 0)
        return fail(Errc::mismatch, where("V4L2_CID_PIXEL_RATE is " + std::to_string(*pixelRate)));
    exposureLines_ = *exposure;
    gainCode_ = *gain;
    lineTimeUs_ = double(width + hblank->value) * 1e6 / double(*pixelRate);
    const auto& m = config_.controls;
    limits_ = {double(exposureLines_.min) * lineTimeUs_, double(exposureLines_.max) * lineTimeUs_,
               m.gainOfCode(double(gainCode_.min)), m.gainOfCode(double(gainCode_.max))};
    if (!(limits_.minGain > 0) || !(limits_.maxGain >= limits_.minGain) || !std::isfinite(limits_.maxGain))
        return fail(Errc::mismatch, where("V4L2_CID_ANALOGUE_GAIN range " + std::to_string(gainCode_.min) +
                                          ".." + std::to_string(gainCode_.max) +
                                          " does not fit the sensor's gain model"));
    exposureUs_ = DelayedValue(double(exposureLines_.value) * lineTimeUs_);
    gain_ = DelayedValue(m.gainOfCode(double(gainCode_.value)));
    return ok();
}

Result<StreamFormat> V4l2Source::configure(const StreamRequest& request)
{
    if (streaming_)
        return fail(Errc::busy, where("configure while streaming"));
    if (request.width <= 0 || request.height <= 0 || request.buffers < 1 || request.buffers > 32)
        return fail(Errc::invalid_argument, where("request " + std::to_string(request.width) + "x" +
                                                  std::to_string(request.height) + " with " +
                                                  std::to_string(request.buffers) + " buffers"));
    if (auto status = openNodes(); !status)
        return fail(status.error());
    freeBuffers();

    v4l2_format f{};
    f.type = bufferType_;
    const std::uint32_t fourcc = pixelFormatFourcc(request.format);
    if (bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE) {
        f.fmt.pix.width = std::uint32_t(request.width);
        f.fmt.pix.height = std::uint32_t(request.height);
        f.fmt.pix.pixelformat = fourcc;
        f.fmt.pix.field = V4L2_FIELD_NONE;
    } else {
        f.fmt.pix_mp.width = std::uint32_t(request.width);
        f.fmt.pix_mp.height = std::uint32_t(request.height);
        f.fmt.pix_mp.pixelformat = fourcc;
        f.fmt.pix_mp.field = V4L2_FIELD_NONE;
        f.fmt.pix_mp.num_planes = 1;
    }
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_S_FMT, &f); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_S_FMT: " + errnoText(rc)));
    StreamFormat out;
    out.format = request.format;
    std::uint32_t gotFourcc = 0, stride = 0, sizeImage = 0;
    if (bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE) {
        out.width = int(f.fmt.pix.width);
        out.height = int(f.fmt.pix.height);
        gotFourcc = f.fmt.pix.pixelformat;
        stride = f.fmt.pix.bytesperline;
        sizeImage = f.fmt.pix.sizeimage;
    } else {
        if (f.fmt.pix_mp.num_planes != 1)
            return fail(Errc::unsupported, where("the driver wants " + std::to_string(f.fmt.pix_mp.num_planes) +
                                                 " planes; only single-buffer formats are supported"));
        out.width = int(f.fmt.pix_mp.width);
        out.height = int(f.fmt.pix_mp.height);
        gotFourcc = f.fmt.pix_mp.pixelformat;
        stride = f.fmt.pix_mp.plane_fmt[0].bytesperline;
        sizeImage = f.fmt.pix_mp.plane_fmt[0].sizeimage;
    }
    if (gotFourcc != fourcc)
        return fail(Errc::unsupported, where("the driver does not deliver " +
                                             std::string(pixelFormatName(request.format))));
    out.stride = int(stride);
    out.frameBytes = sizeImage;
    if (std::size_t(out.stride) < minimumStride(out.format, out.width) ||
        out.frameBytes < frameBytes(out.format, out.stride, out.height))
        return fail(Errc::mismatch, where("driver format " + std::to_string(out.width) + "x" +
                                          std::to_string(out.height) + " stride " + std::to_string(stride) +
                                          " size " + std::to_string(sizeImage) + " is too small for its pixels"));

    v4l2_requestbuffers rb{};
    rb.count = std::uint32_t(request.buffers);
    rb.type = bufferType_;
    rb.memory = V4L2_MEMORY_MMAP;
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_REQBUFS, &rb); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_REQBUFS: " + errnoText(rc)));
    if (rb.count == 0)
        return fail(Errc::no_memory, where("the driver granted no buffers"));
    buffers_.resize(rb.count);
    for (std::uint32_t i = 0; i < rb.count; ++i) {
        v4l2_buffer b{};
        v4l2_plane planes[VIDEO_MAX_PLANES]{};
        b.type = bufferType_;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE) {
            b.m.planes = planes;
            b.length = 1;
        }
        if (const int rc = io_.ioctl(videoFd_, VIDIOC_QUERYBUF, &b); rc < 0)
            return fail(errcOf(rc), where("VIDIOC_QUERYBUF " + std::to_string(i) + ": " + errnoText(rc)));
        const bool single = bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE;
        const std::size_t length = single ? b.length : planes[0].length;
        const std::int64_t offset = single ? b.m.offset : planes[0].m.mem_offset;
        if (length < out.frameBytes)
            return fail(Errc::mismatch, where("buffer " + std::to_string(i) + " holds " + std::to_string(length) +
                                              " bytes, a frame needs " + std::to_string(out.frameBytes)));
        auto cpu = io_.mmap(videoFd_, length, offset);
        if (!cpu)
            return fail(cpu.error().context(where("")));
        buffers_[i].cpu = *cpu;
        buffers_[i].length = length;
        v4l2_exportbuffer e{};
        e.type = bufferType_;
        e.index = i;
        e.plane = 0;
        e.flags = O_CLOEXEC | O_RDONLY;
        // Drivers without VB2 dmabuf export answer ENOTTY/EINVAL: frames then carry no fd.
        if (io_.ioctl(videoFd_, VIDIOC_EXPBUF, &e) == 0)
            buffers_[i].dmabuf = e.fd;
    }
    out.buffers = int(rb.count);
    if (auto status = readControls(out.width); !status)
        return fail(status.error());
    format_ = out;
    return out;
}

Status V4l2Source::queue(int index)
{
    v4l2_buffer b{};
    v4l2_plane planes[VIDEO_MAX_PLANES]{};
    b.type = bufferType_;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = std::uint32_t(index);
    if (bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE) {
        b.m.planes = planes;
        b.length = 1;
    }
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_QBUF, &b); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_QBUF " + std::to_string(index) + ": " + errnoText(rc)));
    buffers_[std::size_t(index)].queued = true;
    return ok();
}

Status V4l2Source::start()
{
    if (buffers_.empty())
        return fail(Errc::invalid_argument, where("start before configure"));
    if (streaming_)
        return ok();
    for (std::size_t i = 0; i < buffers_.size(); ++i)
        if (!buffers_[i].queued)
            if (auto status = queue(int(i)); !status)
                return status;
    int type = int(bufferType_);
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_STREAMON, &type); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_STREAMON: " + errnoText(rc)));
    streaming_ = true;
    return ok();
}

Result<Frame> V4l2Source::waitFrame(hal::Nanos timeout)
{
    if (!streaming_)
        return fail(Errc::invalid_argument, where("waitFrame while not streaming"));
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
        v4l2_buffer b{};
        v4l2_plane planes[VIDEO_MAX_PLANES]{};
        b.type = bufferType_;
        b.memory = V4L2_MEMORY_MMAP;
        if (bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE) {
            b.m.planes = planes;
            b.length = 1;
        }
        const int rc = io_.ioctl(videoFd_, VIDIOC_DQBUF, &b);
        if (rc == 0) {
            if (b.index >= buffers_.size())
                return fail(Errc::mismatch, where("VIDIOC_DQBUF returned buffer " + std::to_string(b.index) +
                                                  " of " + std::to_string(buffers_.size())));
            auto& buffer = buffers_[b.index];
            buffer.queued = false;
            if (b.flags & V4L2_BUF_FLAG_ERROR) { // a corrupted frame: recycle it, wait for the next
                if (auto status = queue(int(b.index)); !status)
                    return fail(status.error());
                continue;
            }
            Frame frame;
            frame.buffer = int(b.index);
            frame.sequence = b.sequence;
            frame.timestamp = hal::Nanos(std::int64_t(b.timestamp.tv_sec) * 1'000'000'000 +
                                         std::int64_t(b.timestamp.tv_usec) * 1'000);
            const std::size_t used = bufferType_ == V4L2_BUF_TYPE_VIDEO_CAPTURE ? b.bytesused : planes[0].bytesused;
            frame.pixels = {static_cast<const std::uint8_t*>(buffer.cpu), std::min(used, buffer.length)};
            frame.dmabufFd = buffer.dmabuf;
            frame.exposure = {exposureUs_.at(frame.sequence), gain_.at(frame.sequence)};
            nextSequence_ = frame.sequence + 1;
            exposureUs_.prune(frame.sequence);
            gain_.prune(frame.sequence);
            return frame;
        }
        if (rc != -EAGAIN)
            return fail(errcOf(rc), where("VIDIOC_DQBUF: " + errnoText(rc)));
        const auto left = std::chrono::duration_cast<hal::Nanos>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0)
            return fail(Errc::timeout, where("no frame within " + std::to_string(timeout.count() / 1'000'000) + " ms"));
        auto readable = io_.pollReadable(videoFd_, left);
        if (!readable)
            return fail(readable.error().context(where("")));
        if (!*readable)
            return fail(Errc::timeout, where("no frame within " + std::to_string(timeout.count() / 1'000'000) + " ms"));
    }
}

Status V4l2Source::release(const Frame& frame)
{
    if (frame.buffer < 0 || std::size_t(frame.buffer) >= buffers_.size() || buffers_[std::size_t(frame.buffer)].queued)
        return fail(Errc::invalid_argument, where("release of buffer " + std::to_string(frame.buffer) +
                                                  ", which is not a delivered frame"));
    return queue(frame.buffer);
}

Status V4l2Source::stop()
{
    if (!streaming_)
        return ok();
    int type = int(bufferType_);
    streaming_ = false;
    for (auto& buffer : buffers_) // STREAMOFF returns every buffer to userspace
        buffer.queued = false;
    if (const int rc = io_.ioctl(videoFd_, VIDIOC_STREAMOFF, &type); rc < 0)
        return fail(errcOf(rc), where("VIDIOC_STREAMOFF: " + errnoText(rc)));
    return ok();
}

void V4l2Source::freeBuffers()
{
    for (auto& buffer : buffers_) {
        if (buffer.cpu)
            io_.munmap(buffer.cpu, buffer.length);
        if (buffer.dmabuf >= 0)
            io_.close(buffer.dmabuf);
    }
    if (!buffers_.empty() && videoFd_ >= 0) {
        v4l2_requestbuffers rb{};
        rb.count = 0;
        rb.type = bufferType_;
        rb.memory = V4L2_MEMORY_MMAP;
        (void)io_.ioctl(videoFd_, VIDIOC_REQBUFS, &rb);
    }
    buffers_.clear();
}

Result<Exposure> V4l2Source::setExposure(const Exposure& request)
{
    if (lineTimeUs_ <= 0)
        return fail(Errc::invalid_argument, where("setExposure before configure"));
    if (!(request.exposureUs > 0) || !(request.analogueGain > 0) || !std::isfinite(request.exposureUs) ||
        !std::isfinite(request.analogueGain))
        return fail(Errc::invalid_argument, where("exposure " + std::to_string(request.exposureUs) + " us, gain " +
                                                  std::to_string(request.analogueGain)));
    const auto& m = config_.controls;
    const auto lines = roundToStep(request.exposureUs / lineTimeUs_, exposureLines_.min, exposureLines_.max,
                                   exposureLines_.step);
    const double gain = std::clamp(request.analogueGain, limits_.minGain, limits_.maxGain);
    const auto code = roundToStep(m.codeOfGain(gain), gainCode_.min, gainCode_.max, gainCode_.step);
    std::int64_t linesSet = 0, codeSet = 0;
    if (auto status = writeControl(controlFd(), V4L2_CID_EXPOSURE, lines, "V4L2_CID_EXPOSURE", linesSet); !status)
        return fail(status.error());
    if (auto status = writeControl(controlFd(), V4L2_CID_ANALOGUE_GAIN, code, "V4L2_CID_ANALOGUE_GAIN", codeSet); !status)
        return fail(status.error());
    exposureLines_.value = linesSet;
    gainCode_.value = codeSet;
    const Exposure applied{double(linesSet) * lineTimeUs_, m.gainOfCode(double(codeSet))};
    // Before streaming the first frame is exposed with it; while streaming the
    // sensor is already exposing nextSequence_ and latches at its next frame start.
    const std::uint64_t base = streaming_ ? nextSequence_ + 1 : 0;
    exposureUs_.set(applied.exposureUs, streaming_ ? base + std::uint64_t(m.exposureDelay) - 1 : 0);
    gain_.set(applied.analogueGain, streaming_ ? base + std::uint64_t(m.gainDelay) - 1 : 0);
    return applied;
}

} // namespace camhead::capture
