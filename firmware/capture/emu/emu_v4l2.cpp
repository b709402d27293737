// The emulated kernel camera: video node + sensor sub-device semantics.
#include "camhead/capture/emu_v4l2.hpp"

#include <linux/v4l2-controls.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

namespace camhead::capture {

namespace {

constexpr std::int64_t kOffsetStride = 1 << 24; // mmap offset of buffer i: i * 16 MiB

std::size_t bytesPerPixelTimes2(std::uint32_t fourcc)
{
    switch (fourcc) {
    case V4L2_PIX_FMT_SRGGB10: return 4;
    case V4L2_PIX_FMT_YUYV: return 4;
    case V4L2_PIX_FMT_NV12: return 2;
    case V4L2_PIX_FMT_RGB24: return 6;
    default: return 0;
    }
}

double latchedAt(const auto& history, std::uint64_t sequence, auto member)
{
    double value = history.front().*member;
    for (const auto& entry : history)
        if (entry.from <= sequence)
            value = entry.*member;
    return value;
}

} // namespace

EmuV4l2::EmuV4l2(EmuCameraSpec spec) : spec_(std::move(spec)), nextFd_(spec_.firstFd)
{
    if (spec_.fourccs.empty())
        spec_.fourccs = {V4L2_PIX_FMT_SRGGB10};
    controls_[V4L2_CID_EXPOSURE] = {spec_.exposureMin, spec_.exposureMax, 1, spec_.exposureDefault, false};
    controls_[V4L2_CID_ANALOGUE_GAIN] = {spec_.gainMin, spec_.gainMax, 1, spec_.gainDefault, false};
    controls_[V4L2_CID_HBLANK] = {spec_.hblank, spec_.hblank, 1, spec_.hblank, true};
    controls_[V4L2_CID_PIXEL_RATE] = {spec_.pixelRate, spec_.pixelRate, 1, spec_.pixelRate, true};
    const auto [w, h] = spec_.sizes.front();
    width_ = w;
    height_ = h;
    fourcc_ = spec_.fourccs.front();
    stride_ = int(std::size_t(w) * bytesPerPixelTimes2(fourcc_) / 2);
    sizeImage_ = std::size_t(stride_) * std::size_t(h);
}

std::uint16_t EmuV4l2::levelOf(double lines, double gain)
{
    return static_cast<std::uint16_t>(std::clamp(std::lround(lines * gain / 4), 0L, 1023L));
}

Result<int> EmuV4l2::open(const std::string& path)
{
    if (gone_)
        return fail(Errc::device_gone, path + ": No such device");
    Node node;
    if (path == spec_.video)
        node = Node::video;
    else if (!spec_.subdev.empty() && path == spec_.subdev)
        node = Node::subdev;
    else
        return fail(Errc::not_found, path + ": No such file or directory");
    const int fd = nextFd_++;
    handles_[fd] = node;
    return fd;
}

void EmuV4l2::close(int fd)
{
    handles_.erase(fd);
    if (handles_.empty()) { // the last close frees the queue, as vb2 does
        streaming_ = false;
        buffers_.clear();
    }
}

int EmuV4l2::ioctl(int fd, unsigned long request, void* argument)
{
    const auto it = handles_.find(fd);
    if (it == handles_.end())
        return -EBADF;
    if (gone_)
        return -ENODEV;
    return it->second == Node::video ? videoIoctl(request, argument) : subdevIoctl(request, argument);
}

int EmuV4l2::videoIoctl(unsigned long request, void* argument)
{
    const std::uint32_t type = spec_.multiplanar ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
    switch (request) {
    case VIDIOC_QUERYCAP: {
        auto& cap = *static_cast<v4l2_capability*>(argument);
        cap = {};
        std::strncpy(reinterpret_cast<char*>(cap.driver), "camhead-emu", sizeof cap.driver - 1);
        std::strncpy(reinterpret_cast<char*>(cap.card), "emulated CSI-2 camera", sizeof cap.card - 1);
        cap.device_caps = (spec_.multiplanar ? V4L2_CAP_VIDEO_CAPTURE_MPLANE : V4L2_CAP_VIDEO_CAPTURE) |
                          V4L2_CAP_STREAMING;
        cap.capabilities = cap.device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
    }
    case VIDIOC_S_FMT: case VIDIOC_G_FMT: {
        auto& f = *static_cast<v4l2_format*>(argument);
        if (f.type != type)
            return -EINVAL;
        if (request == VIDIOC_S_FMT) {
            if (streaming_ || !buffers_.empty())
                return -EBUSY;
            const std::uint32_t w = spec_.multiplanar ? f.fmt.pix_mp.width : f.fmt.pix.width;
            const std::uint32_t h = spec_.multiplanar ? f.fmt.pix_mp.height : f.fmt.pix.height;
            const std::uint32_t want = spec_.multiplanar ? f.fmt.pix_mp.pixelformat : f.fmt.pix.pixelformat;
            // Drivers adjust: the nearest mode, the requested format if offered, else the first.
            auto best = spec_.sizes.front();
            double bestDistance = 1e300;
            for (const auto& size : spec_.sizes) {
                const double d = std::abs(double(size.first) - w) + std::abs(double(size.second) - h);
                if (d < bestDistance) {
                    bestDistance = d;
                    best = size;
                }
            }
            width_ = best.first;
            height_ = best.second;
            fourcc_ = std::find(spec_.fourccs.begin(), spec_.fourccs.end(), want) != spec_.fourccs.end()
                          ? want : spec_.fourccs.front();
            stride_ = int((std::size_t(width_) * bytesPerPixelTimes2(fourcc_) / 2 + 63) / 64 * 64);
            sizeImage_ = std::size_t(stride_) * std::size_t(height_);
            if (fourcc_ == V4L2_PIX_FMT_NV12)
                sizeImage_ += sizeImage_ / 2;
        }
        if (spec_.multiplanar) {
            f.fmt.pix_mp = {};
            f.fmt.pix_mp.width = std::uint32_t(width_);
            f.fmt.pix_mp.height = std::uint32_t(height_);
            f.fmt.pix_mp.pixelformat = fourcc_;
            f.fmt.pix_mp.field = V4L2_FIELD_NONE;
            f.fmt.pix_mp.num_planes = 1;
            f.fmt.pix_mp.plane_fmt[0].bytesperline = std::uint32_t(stride_);
            f.fmt.pix_mp.plane_fmt[0].sizeimage = std::uint32_t(sizeImage_);
        } else {
            f.fmt.pix = {};
            f.fmt.pix.width = std::uint32_t(width_);
            f.fmt.pix.height = std::uint32_t(height_);
            f.fmt.pix.pixelformat = fourcc_;
            f.fmt.pix.field = V4L2_FIELD_NONE;
            f.fmt.pix.bytesperline = std::uint32_t(stride_);
            f.fmt.pix.sizeimage = std::uint32_t(sizeImage_);
        }
        return 0;
    }
    case VIDIOC_REQBUFS: {
        auto& rb = *static_cast<v4l2_requestbuffers*>(argument);
        if (rb.type != type || rb.memory != V4L2_MEMORY_MMAP)
            return -EINVAL;
        if (streaming_)
            return -EBUSY;
        if (rb.count > 0 && mapped_ > 0)
            return -EBUSY;
        buffers_.clear();
        if (rb.count == 0)
            return 0;
        rb.count = std::clamp<std::uint32_t>(rb.count, 2, 8);
        buffers_.resize(rb.count);
        for (auto& b : buffers_)
            b.memory.assign(sizeImage_, 0);
        return 0;
    }
    case VIDIOC_QUERYBUF: case VIDIOC_QBUF: case VIDIOC_DQBUF: {
        auto& b = *static_cast<v4l2_buffer*>(argument);
        if (b.type != type || b.memory != V4L2_MEMORY_MMAP || (spec_.multiplanar && (!b.m.planes || b.length < 1)))
            return -EINVAL;
        if (request == VIDIOC_DQBUF) {
            if (!streaming_)
                return -EINVAL;
            // The oldest completed buffer first.
            Buffer* done = nullptr;
            std::uint32_t index = 0;
            for (std::uint32_t i = 0; i < buffers_.size(); ++i)
                if (buffers_[i].done && (!done || buffers_[i].sequence < done->sequence)) {
                    done = &buffers_[i];
                    index = i;
                }
            if (!done)
                return -EAGAIN;
            done->done = false;
            b.index = index;
            b.sequence = done->sequence;
            b.flags = done->flags | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
            b.timestamp.tv_sec = done->timestampNs / 1'000'000'000;
            b.timestamp.tv_usec = (done->timestampNs % 1'000'000'000) / 1000;
            if (spec_.multiplanar)
                b.m.planes[0].bytesused = std::uint32_t(sizeImage_);
            else
                b.bytesused = std::uint32_t(sizeImage_);
            return 0;
        }
        if (b.index >= buffers_.size())
            return -EINVAL;
        auto& buffer = buffers_[b.index];
        if (request == VIDIOC_QBUF) {
            if (buffer.queued || buffer.done)
                return -EINVAL;
            buffer.queued = true;
            buffer.sequence = 0;
            return 0;
        }
        if (spec_.multiplanar) {
            b.m.planes[0].length = std::uint32_t(buffer.memory.size());
            b.m.planes[0].m.mem_offset = std::uint32_t(std::int64_t(b.index) * kOffsetStride);
        } else {
            b.length = std::uint32_t(buffer.memory.size());
            b.m.offset = std::uint32_t(std::int64_t(b.index) * kOffsetStride);
        }
        return 0;
    }
    case VIDIOC_EXPBUF: {
        auto& e = *static_cast<v4l2_exportbuffer*>(argument);
        if (!spec_.exportDmabuf)
            return -ENOTTY;
        if (e.type != type || e.index >= buffers_.size() || e.plane != 0)
            return -EINVAL;
        e.fd = nextFd_++;
        handles_[e.fd] = Node::subdev; // a plain handle: close() accepts it
        return 0;
    }
    case VIDIOC_STREAMON: case VIDIOC_STREAMOFF: {
        if (*static_cast<int*>(argument) != int(type))
            return -EINVAL;
        if (request == VIDIOC_STREAMON) {
            if (buffers_.empty())
                return -EINVAL;
            if (!streaming_) {
                streaming_ = true;
                started_ = 0;
                exposureHistory_ = {{0, double(controls_[V4L2_CID_EXPOSURE].value), 0}};
                gainHistory_ = {{0, 0, spec_.controls.gainOfCode(double(controls_[V4L2_CID_ANALOGUE_GAIN].value))}};
            }
            return 0;
        }
        streaming_ = false;
        for (auto& buffer : buffers_)
            buffer.queued = buffer.done = false;
        return 0;
    }
    default:
        return controlIoctl(request, argument); // video nodes may carry the controls too
    }
}

int EmuV4l2::subdevIoctl(unsigned long request, void* argument) { return controlIoctl(request, argument); }

int EmuV4l2::controlIoctl(unsigned long request, void* argument)
{
    switch (request) {
    case VIDIOC_QUERYCTRL: {
        auto& q = *static_cast<v4l2_queryctrl*>(argument);
        const auto it = controls_.find(q.id);
        if (it == controls_.end())
            return -EINVAL;
        const auto& c = it->second;
        const std::uint32_t id = q.id;
        q = {};
        q.id = id;
        q.type = id == V4L2_CID_PIXEL_RATE ? V4L2_CTRL_TYPE_INTEGER64 : V4L2_CTRL_TYPE_INTEGER;
        q.minimum = std::int32_t(std::min<std::int64_t>(c.min, INT32_MAX));
        q.maximum = std::int32_t(std::min<std::int64_t>(c.max, INT32_MAX));
        q.step = std::int32_t(c.step);
        q.default_value = std::int32_t(std::min<std::int64_t>(c.value, INT32_MAX));
        q.flags = c.readOnly ? V4L2_CTRL_FLAG_READ_ONLY : 0;
        return 0;
    }
    case VIDIOC_G_CTRL: case VIDIOC_S_CTRL: {
        auto& ctrl = *static_cast<v4l2_control*>(argument);
        const auto it = controls_.find(ctrl.id);
        if (it == controls_.end() || ctrl.id == V4L2_CID_PIXEL_RATE) // 64-bit: only through EXT_CTRLS
            return -EINVAL;
        auto& c = it->second;
        if (request == VIDIOC_S_CTRL) {
            if (c.readOnly)
                return -EACCES;
            // The kernel's integer validation: round to the step, clamp to the range.
            const std::int64_t stepped = c.min + (std::int64_t(ctrl.value) - c.min + c.step / 2) / c.step * c.step;
            c.value = std::clamp(stepped, c.min, c.max);
        }
        ctrl.value = std::int32_t(c.value);
        return 0;
    }
    case VIDIOC_G_EXT_CTRLS: {
        auto& list = *static_cast<v4l2_ext_controls*>(argument);
        for (std::uint32_t i = 0; i < list.count; ++i) {
            auto& c = list.controls[i];
            const auto it = controls_.find(c.id);
            if (it == controls_.end()) {
                list.error_idx = i;
                return -EINVAL;
            }
            if (c.id == V4L2_CID_PIXEL_RATE)
                c.value64 = it->second.value;
            else
                c.value = std::int32_t(it->second.value);
        }
        return 0;
    }
    default:
        return -ENOTTY;
    }
}

Result<void*> EmuV4l2::mmap(int fd, std::size_t length, std::int64_t offset)
{
    const auto it = handles_.find(fd);
    if (it == handles_.end() || it->second != Node::video)
        return fail(Errc::io, "mmap: Bad file descriptor");
    if (offset % kOffsetStride != 0 || offset / kOffsetStride >= std::int64_t(buffers_.size()))
        return fail(Errc::invalid_argument, "mmap: Invalid argument (offset " + std::to_string(offset) + ")");
    auto& buffer = buffers_[std::size_t(offset / kOffsetStride)];
    if (length > buffer.memory.size())
        return fail(Errc::invalid_argument, "mmap: Invalid argument (length " + std::to_string(length) + ")");
    ++mapped_;
    return static_cast<void*>(buffer.memory.data());
}

void EmuV4l2::munmap(void*, std::size_t) { mapped_ = std::max(0, mapped_ - 1); }

void EmuV4l2::fill(Buffer& buffer, double lines, double gain) const
{
    if (spec_.renderer && fourcc_ == V4L2_PIX_FMT_SRGGB10) {
        std::vector<std::uint16_t> codes(std::size_t(width_) * std::size_t(height_));
        const double lineTimeUs = double(width_ + spec_.hblank) / double(spec_.pixelRate) * 1e6;
        spec_.renderer(codes, width_, height_, lines * lineTimeUs, gain, started_ - 2);
        for (int y = 0; y < height_; ++y) {
            auto* line = buffer.memory.data() + std::size_t(y) * std::size_t(stride_);
            for (int x = 0; x < width_; ++x) {
                const std::uint16_t v = codes[std::size_t(y) * std::size_t(width_) + std::size_t(x)];
                line[2 * x] = std::uint8_t(v);
                line[2 * x + 1] = std::uint8_t(v >> 8);
            }
        }
        return;
    }
    const std::uint16_t level = levelOf(lines, gain);
    auto* words = reinterpret_cast<std::uint16_t*>(buffer.memory.data());
    std::fill(words, words + buffer.memory.size() / 2, level);
}

void EmuV4l2::startFrame()
{
    const std::uint64_t n = started_++;
    nowNs_ += spec_.framePeriodNs;
    // Latch what the controls hold now.
    exposureHistory_.push_back({n + std::uint64_t(std::max(1, spec_.controls.exposureDelay)) - 1,
                                double(controls_[V4L2_CID_EXPOSURE].value), 0});
    gainHistory_.push_back({n + std::uint64_t(std::max(1, spec_.controls.gainDelay)) - 1, 0,
                            spec_.controls.gainOfCode(double(controls_[V4L2_CID_ANALOGUE_GAIN].value))});
    if (n == 0)
        return;
    // Frame n - 1 is complete: into the oldest queued buffer, or dropped.
    const std::uint64_t sequence = n - 1;
    Buffer* target = nullptr;
    for (auto& buffer : buffers_)
        if (buffer.queued) {
            target = &buffer;
            break;
        }
    if (!target) {
        ++dropped_;
        return;
    }
    target->queued = false;
    target->done = true;
    target->sequence = std::uint32_t(sequence);
    target->timestampNs = nowNs_ - 2 * spec_.framePeriodNs;
    target->flags = std::find(corrupt_.begin(), corrupt_.end(), sequence) != corrupt_.end() ? V4L2_BUF_FLAG_ERROR : 0;
    fill(*target, latchedAt(exposureHistory_, sequence, &Latched::lines),
         latchedAt(gainHistory_, sequence, &Latched::gain));
}

Result<bool> EmuV4l2::pollReadable(int fd, hal::Nanos timeout)
{
    if (!handles_.contains(fd))
        return fail(Errc::io, "poll: Bad file descriptor");
    if (gone_)
        return fail(Errc::device_gone, "capture device reported an error or hang-up");
    auto ready = [&] { return std::any_of(buffers_.begin(), buffers_.end(), [](const Buffer& b) { return b.done; }); };
    if (std::exchange(stall_, false)) {
        nowNs_ += timeout.count(); // the wait runs out with no frame start
        return ready();
    }
    std::int64_t waited = 0;
    while (!ready()) {
        if (!streaming_ || waited + spec_.framePeriodNs > timeout.count())
            return false;
        startFrame();
        waited += spec_.framePeriodNs;
    }
    return true;
}

EmuV4l2& EmuV4l2Hub::add(EmuCameraSpec spec)
{
    spec.firstFd = fdsPerCamera * int(cameras_.size() + 1);
    cameras_.push_back(std::make_unique<EmuV4l2>(std::move(spec)));
    return *cameras_.back();
}

EmuV4l2* EmuV4l2Hub::camera(const std::string& path)
{
    for (auto& camera : cameras_)
        if (camera->hasNode(path))
            return camera.get();
    return nullptr;
}

EmuV4l2* EmuV4l2Hub::owner(int fd)
{
    const int index = fd / fdsPerCamera - 1;
    return index >= 0 && std::size_t(index) < cameras_.size() ? cameras_[std::size_t(index)].get() : nullptr;
}

Result<int> EmuV4l2Hub::open(const std::string& path)
{
    if (auto* c = camera(path))
        return c->open(path);
    return fail(Errc::not_found, path + ": No such file or directory");
}

void EmuV4l2Hub::close(int fd)
{
    if (auto* c = owner(fd))
        c->close(fd);
}

int EmuV4l2Hub::ioctl(int fd, unsigned long request, void* argument)
{
    auto* c = owner(fd);
    return c ? c->ioctl(fd, request, argument) : -EBADF;
}

Result<void*> EmuV4l2Hub::mmap(int fd, std::size_t length, std::int64_t offset)
{
    auto* c = owner(fd);
    if (!c)
        return fail(Errc::io, "mmap: Bad file descriptor");
    auto address = c->mmap(fd, length, offset);
    if (address)
        mappings_[*address] = c;
    return address;
}

void EmuV4l2Hub::munmap(void* address, std::size_t length)
{
    if (auto it = mappings_.find(address); it != mappings_.end()) {
        it->second->munmap(address, length);
        mappings_.erase(it);
    }
}

Result<bool> EmuV4l2Hub::pollReadable(int fd, hal::Nanos timeout)
{
    auto* c = owner(fd);
    if (!c)
        return fail(Errc::io, "poll: Bad file descriptor");
    return c->pollReadable(fd, timeout);
}

} // namespace camhead::capture
