// The gadget's V4L2 video node on Linux: S_FMT, REQBUFS/mmap, QBUF/DQBUF, STREAMON/OFF, UVC events.
#include "camhead/output/uvc_stream.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/g_uvc.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace camhead::output {

namespace {

class LinuxUvcEndpoint final : public UvcEndpoint {
public:
    LinuxUvcEndpoint(std::string device, int fd) : device_(std::move(device)), fd_(fd) {}
    ~LinuxUvcEndpoint() override
    {
        unmapAll();
        ::close(fd_);
    }
    LinuxUvcEndpoint(const LinuxUvcEndpoint&) = delete;
    LinuxUvcEndpoint& operator=(const LinuxUvcEndpoint&) = delete;

    const std::string& name() const override { return device_; }

    Status setFormat(UvcFormat format, int width, int height, std::uint32_t sizeImage) override
    {
        v4l2_format fmt{};
        fmt.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        fmt.fmt.pix.width = static_cast<std::uint32_t>(width);
        fmt.fmt.pix.height = static_cast<std::uint32_t>(height);
        fmt.fmt.pix.pixelformat = format == UvcFormat::yuyv ? V4L2_PIX_FMT_YUYV : V4L2_PIX_FMT_MJPEG;
        fmt.fmt.pix.field = V4L2_FIELD_NONE;
        fmt.fmt.pix.sizeimage = sizeImage;
        return call(VIDIOC_S_FMT, &fmt, "VIDIOC_S_FMT");
    }

    Result<unsigned> requestBuffers(unsigned count) override
    {
        unmapAll();
        v4l2_requestbuffers req{};
        req.count = count;
        req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        req.memory = V4L2_MEMORY_MMAP;
        if (auto s = call(VIDIOC_REQBUFS, &req, "VIDIOC_REQBUFS"); !s)
            return fail(s.error());
        for (unsigned i = 0; i < req.count; ++i) {
            v4l2_buffer buf{};
            buf.index = i;
            buf.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
            buf.memory = V4L2_MEMORY_MMAP;
            if (auto s = call(VIDIOC_QUERYBUF, &buf, "VIDIOC_QUERYBUF"); !s)
                return fail(s.error());
            void* mem = ::mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_,
                               buf.m.offset);
            if (mem == MAP_FAILED)
                return fail(Errc::io, device_ + ": mmap of buffer " + std::to_string(i) + ": " +
                                          std::strerror(errno));
            maps_.push_back({static_cast<std::uint8_t*>(mem), buf.length});
        }
        return req.count;
    }

    std::span<std::uint8_t> buffer(unsigned index) override
    {
        if (index >= maps_.size())
            return {};
        return maps_[index];
    }

    Status queue(unsigned index, std::size_t bytesUsed) override
    {
        v4l2_buffer buf{};
        buf.index = index;
        buf.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        buf.memory = V4L2_MEMORY_MMAP;
        buf.bytesused = static_cast<std::uint32_t>(bytesUsed);
        return call(VIDIOC_QBUF, &buf, "VIDIOC_QBUF");
    }

    Result<std::optional<unsigned>> dequeue() override
    {
        v4l2_buffer buf{};
        buf.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        buf.memory = V4L2_MEMORY_MMAP;
        if (::ioctl(fd_, VIDIOC_DQBUF, &buf) < 0) {
            if (errno == EAGAIN)
                return std::optional<unsigned>();
            return fail(Errc::io, device_ + ": VIDIOC_DQBUF: " + std::strerror(errno));
        }
        return std::optional<unsigned>(buf.index);
    }

    Status streamOn() override
    {
        int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        return call(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON");
    }

    Status streamOff() override
    {
        int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        return call(VIDIOC_STREAMOFF, &type, "VIDIOC_STREAMOFF");
    }

    Result<std::optional<UvcEvent>> nextEvent() override
    {
        v4l2_event raw{};
        if (::ioctl(fd_, VIDIOC_DQEVENT, &raw) < 0) {
            if (errno == ENOENT || errno == EAGAIN)
                return std::optional<UvcEvent>();
            return fail(Errc::io, device_ + ": VIDIOC_DQEVENT: " + std::strerror(errno));
        }
        uvc_event uvc{};
        static_assert(sizeof(uvc) <= sizeof(raw.u.data));
        std::memcpy(&uvc, raw.u.data, sizeof(uvc));
        UvcEvent e;
        switch (raw.type) {
        case UVC_EVENT_CONNECT: e.kind = UvcEvent::Kind::connect; break;
        case UVC_EVENT_DISCONNECT: e.kind = UvcEvent::Kind::disconnect; break;
        case UVC_EVENT_STREAMON: e.kind = UvcEvent::Kind::streamOn; break;
        case UVC_EVENT_STREAMOFF: e.kind = UvcEvent::Kind::streamOff; break;
        case UVC_EVENT_SETUP:
            e.kind = UvcEvent::Kind::setup;
            e.bRequestType = uvc.req.bRequestType;
            e.bRequest = uvc.req.bRequest;
            e.wValue = uvc.req.wValue;
            e.wIndex = uvc.req.wIndex;
            e.wLength = uvc.req.wLength;
            break;
        case UVC_EVENT_DATA: {
            e.kind = UvcEvent::Kind::data;
            const auto length = std::clamp(uvc.data.length, 0, 60);
            e.data.assign(uvc.data.data, uvc.data.data + length);
            break;
        }
        default:
            return fail(Errc::unsupported, device_ + ": unexpected V4L2 event type " +
                                               std::to_string(raw.type));
        }
        return std::optional<UvcEvent>(std::move(e));
    }

    Status respond(std::span<const std::uint8_t> data, bool stall) override
    {
        uvc_request_data response{};
        if (stall) {
            response.length = -EL2HLT; // what uvc-gadget sends to stall the request
        } else {
            response.length = static_cast<std::int32_t>(std::min<std::size_t>(data.size(), 60));
            std::memcpy(response.data, data.data(), static_cast<std::size_t>(response.length));
        }
        return call(UVCIOC_SEND_RESPONSE, &response, "UVCIOC_SEND_RESPONSE");
    }

    Status subscribe()
    {
        for (unsigned type : {UVC_EVENT_CONNECT, UVC_EVENT_DISCONNECT, UVC_EVENT_SETUP,
                              UVC_EVENT_DATA, UVC_EVENT_STREAMON, UVC_EVENT_STREAMOFF}) {
            v4l2_event_subscription sub{};
            sub.type = type;
            if (auto s = call(VIDIOC_SUBSCRIBE_EVENT, &sub, "VIDIOC_SUBSCRIBE_EVENT"); !s)
                return s;
        }
        return ok();
    }

private:
    Status call(unsigned long request, void* arg, const char* what)
    {
        if (::ioctl(fd_, request, arg) < 0)
            return fail(Errc::io, device_ + ": " + what + ": " + std::strerror(errno));
        return ok();
    }

    void unmapAll()
    {
        for (auto& map : maps_)
            ::munmap(map.data(), map.size());
        maps_.clear();
    }

    std::string device_;
    int fd_;
    std::vector<std::span<std::uint8_t>> maps_;
};

} // namespace

Result<std::unique_ptr<UvcEndpoint>> openLinuxUvcEndpoint(const std::string& device)
{
    const int fd = ::open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                    device + ": cannot open the UVC gadget video node: " + std::strerror(errno));
    v4l2_capability cap{};
    if (::ioctl(fd, VIDIOC_QUERYCAP, &cap) < 0 || !(cap.capabilities & V4L2_CAP_VIDEO_OUTPUT)) {
        ::close(fd);
        return fail(Errc::unsupported, device + ": not a V4L2 video output (is it the uvc function's node?)");
    }
    auto endpoint = std::make_unique<LinuxUvcEndpoint>(device, fd);
    if (auto s = endpoint->subscribe(); !s)
        return fail(s.error());
    return std::unique_ptr<UvcEndpoint>(std::move(endpoint));
}

} // namespace camhead::output
