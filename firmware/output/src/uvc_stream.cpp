// UVC streaming control (probe/commit), stream on/off and buffer flow, plus the emulated gadget video node.
#include "camhead/output/uvc_stream.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace camhead::output {

namespace {

constexpr std::uint8_t setCur = 0x01, getCur = 0x81, getMin = 0x82, getMax = 0x83,
                       getRes = 0x84, getLen = 0x85, getInfo = 0x86, getDef = 0x87;
constexpr std::uint8_t probeControl = 0x01, commitControl = 0x02;
constexpr std::uint8_t streamingInterface = 1;

void put16(std::uint8_t* p, std::uint32_t v)
{
    p[0] = static_cast<std::uint8_t>(v);
    p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v)
{
    put16(p, v);
    put16(p + 2, v >> 16);
}
std::uint32_t get16(const std::uint8_t* p) { return p[0] | (p[1] << 8); }
std::uint32_t get32(const std::uint8_t* p) { return get16(p) | (get16(p + 2) << 16); }

} // namespace

std::array<std::uint8_t, 34> UvcStreamingControl::encode() const
{
    std::array<std::uint8_t, 34> b{};
    put16(&b[0], bmHint);
    b[2] = formatIndex;
    b[3] = frameIndex;
    put32(&b[4], frameInterval);
    put32(&b[18], maxVideoFrameSize);
    put32(&b[22], maxPayloadTransferSize);
    put32(&b[26], 48'000'000); // dwClockFrequency
    b[30] = 0x03;              // bmFramingInfo: FID and EOF in every payload header
    b[31] = b[32] = b[33] = 1; // payload format version 1
    return b;
}

Result<UvcStreamingControl> UvcStreamingControl::decode(std::span<const std::uint8_t> b)
{
    if (b.size() < 26)
        return fail(Errc::parse, "uvc: streaming control of " + std::to_string(b.size()) +
                                     " bytes, at least 26 expected");
    UvcStreamingControl c;
    c.bmHint = static_cast<std::uint16_t>(get16(&b[0]));
    c.formatIndex = b[2];
    c.frameIndex = b[3];
    c.frameInterval = get32(&b[4]);
    c.maxVideoFrameSize = get32(&b[18]);
    c.maxPayloadTransferSize = get32(&b[22]);
    return c;
}

UvcStreamer::UvcStreamer(UvcEndpoint& endpoint, UvcGadgetConfig config)
    : endpoint_(endpoint), config_(std::move(config))
{
    probe_ = fill(defaults(false));
    commit_ = probe_;
}

UvcStreamingControl UvcStreamer::defaults(bool maximum) const
{
    UvcStreamingControl c;
    if (config_.formats.empty())
        return c;
    const auto& format = maximum ? config_.formats.back() : config_.formats.front();
    c.formatIndex = static_cast<std::uint8_t>(maximum ? config_.formats.size() : 1);
    c.frameIndex = static_cast<std::uint8_t>(maximum ? format.frames.size() : 1);
    const auto& frame = maximum ? format.frames.back() : format.frames.front();
    c.frameInterval = frame.intervals.empty() ? 333333 : frame.intervals.front();
    return c;
}

UvcStreamingControl UvcStreamer::fill(UvcStreamingControl wanted)
{
    // Clamp the indices, pick the supported interval nearest the request,
    // then let the bandwidth check downsize what the link cannot carry.
    if (config_.formats.empty())
        return wanted;
    const std::size_t fi = std::clamp<std::size_t>(wanted.formatIndex, 1, config_.formats.size());
    const auto& format = config_.formats[fi - 1];
    const std::size_t ri = std::clamp<std::size_t>(wanted.frameIndex, 1, format.frames.size());
    const auto& frame = format.frames[ri - 1];
    std::uint32_t interval = frame.intervals.empty() ? 333333 : frame.intervals.front();
    for (auto candidate : frame.intervals)
        if (std::llabs(static_cast<long long>(candidate) - wanted.frameInterval) <
            std::llabs(static_cast<long long>(interval) - wanted.frameInterval))
            interval = candidate;
    UvcStreamingControl c = wanted;
    c.formatIndex = static_cast<std::uint8_t>(fi);
    c.frameIndex = static_cast<std::uint8_t>(ri);
    c.frameInterval = interval;
    auto choice = checkUvcBandwidth(config_, format.format, frame.width, frame.height, interval, true);
    if (choice) {
        if (!choice->note.empty()) {
            notes_.push_back(choice->note);
            for (std::size_t i = 0; i < format.frames.size(); ++i)
                if (format.frames[i].width == choice->width && format.frames[i].height == choice->height)
                    c.frameIndex = static_cast<std::uint8_t>(i + 1);
            c.frameInterval = choice->interval;
        }
    } else {
        notes_.push_back(choice.error().message());
    }
    const auto& chosen = format.frames[c.frameIndex - 1];
    c.maxVideoFrameSize =
        static_cast<std::uint32_t>(uvcFrameBytes(format.format, chosen.width, chosen.height));
    c.maxPayloadTransferSize = config_.maxPacket;
    return c;
}

Status UvcStreamer::handleEvents()
{
    for (;;) {
        auto event = endpoint_.nextEvent();
        if (!event)
            return fail(event.error().context(endpoint_.name() + ": "));
        if (!*event)
            return ok();
        Status status = ok();
        switch ((*event)->kind) {
        case UvcEvent::Kind::connect: break;
        case UvcEvent::Kind::disconnect:
        case UvcEvent::Kind::streamOff: status = stopStreaming(); break;
        case UvcEvent::Kind::streamOn: status = startStreaming(); break;
        case UvcEvent::Kind::setup: status = onSetup(**event); break;
        case UvcEvent::Kind::data: status = onData(**event); break;
        }
        if (!status)
            return status;
    }
}

Status UvcStreamer::onSetup(const UvcEvent& e)
{
    const std::uint8_t selector = static_cast<std::uint8_t>(e.wValue >> 8);
    const bool streamingIf = (e.wIndex & 0xff) == streamingInterface;
    if (!streamingIf || (selector != probeControl && selector != commitControl))
        return endpoint_.respond({}, true); // no controls on the control interface: stall
    std::vector<std::uint8_t> reply;
    switch (e.bRequest) {
    case setCur:
        pendingSet_ = selector;
        reply.resize(std::min<std::size_t>(e.wLength, 34)); // length accepted; DATA follows
        break;
    case getCur: {
        const auto b = (selector == probeControl ? probe_ : commit_).encode();
        reply.assign(b.begin(), b.end());
        break;
    }
    case getMin:
    case getDef: {
        const auto b = fill(defaults(false)).encode();
        reply.assign(b.begin(), b.end());
        break;
    }
    case getMax: {
        const auto b = fill(defaults(true)).encode();
        reply.assign(b.begin(), b.end());
        break;
    }
    case getRes: reply.assign(34, 0); break;
    case getLen: reply = {34, 0}; break;
    case getInfo: reply = {0x03}; break; // GET and SET supported
    default: return endpoint_.respond({}, true);
    }
    reply.resize(std::min<std::size_t>(reply.size(), e.wLength));
    return endpoint_.respond(reply);
}

Status UvcStreamer::onData(const UvcEvent& e)
{
    if (!pendingSet_)
        return fail(Errc::refused, endpoint_.name() + ": UVC DATA event without a SET_CUR before it");
    const std::uint8_t selector = *pendingSet_;
    pendingSet_.reset();
    auto control = UvcStreamingControl::decode(e.data);
    if (!control)
        return fail(control.error().context(endpoint_.name() + ": "));
    if (selector == probeControl)
        probe_ = fill(*control);
    else
        commit_ = fill(*control);
    return ok();
}

Status UvcStreamer::startStreaming()
{
    if (streaming_)
        return ok();
    const auto& format = config_.formats.at(commit_.formatIndex - 1);
    const auto& frame = format.frames.at(commit_.frameIndex - 1);
    const std::string what = endpoint_.name() + " stream on: ";
    if (auto s = endpoint_.setFormat(format.format, frame.width, frame.height,
                                     commit_.maxVideoFrameSize); !s)
        return fail(s.error().context(what));
    auto count = endpoint_.requestBuffers(bufferCount);
    if (!count)
        return fail(count.error().context(what));
    free_.clear();
    for (unsigned i = 0; i < *count; ++i)
        free_.push_back(i);
    if (auto s = endpoint_.streamOn(); !s)
        return fail(s.error().context(what));
    streaming_ = true;
    return ok();
}

Status UvcStreamer::stopStreaming()
{
    if (!streaming_)
        return ok();
    streaming_ = false;
    free_.clear();
    if (auto s = endpoint_.streamOff(); !s)
        return fail(s.error().context(endpoint_.name() + " stream off: "));
    if (auto s = endpoint_.requestBuffers(0); !s)
        return fail(s.error().context(endpoint_.name() + " stream off: "));
    return ok();
}

Status UvcStreamer::pushFrame(const image::Image8& frame)
{
    if (!streaming_)
        return ok();
    const auto& format = config_.formats.at(commit_.formatIndex - 1);
    const auto& size = format.frames.at(commit_.frameIndex - 1);
    if (frame.width != size.width || frame.height != size.height)
        return fail(Errc::invalid_argument,
                    endpoint_.name() + ": frame " + std::to_string(frame.width) + "x" +
                        std::to_string(frame.height) + " but the host committed " +
                        std::to_string(size.width) + "x" + std::to_string(size.height));
    for (;;) { // take back what the host has sent
        auto done = endpoint_.dequeue();
        if (!done)
            return fail(done.error().context(endpoint_.name() + ": "));
        if (!*done)
            break;
        free_.push_back(**done);
    }
    if (free_.empty()) {
        ++dropped_;
        return ok();
    }
    auto payload = format.format == UvcFormat::yuyv ? packYuyv(frame) : encodeMjpeg(frame);
    if (!payload)
        return fail(payload.error());
    const unsigned index = free_.back();
    auto target = endpoint_.buffer(index);
    if (payload->size() > target.size())
        return fail(Errc::no_memory, endpoint_.name() + ": " + std::to_string(payload->size()) +
                                         "-byte payload exceeds buffer " + std::to_string(index) +
                                         " (" + std::to_string(target.size()) + " bytes)");
    std::copy(payload->begin(), payload->end(), target.begin());
    if (auto s = endpoint_.queue(index, payload->size()); !s)
        return fail(s.error().context(endpoint_.name() + ": "));
    free_.pop_back();
    ++queued_;
    return ok();
}

// Emulated endpoint ------------------------------------------------------------

Status EmuUvcEndpoint::setFormat(UvcFormat format, int width, int height, std::uint32_t sizeImage)
{
    if (streaming_)
        return fail(Errc::busy, name_ + ": VIDIOC_S_FMT while streaming (EBUSY)");
    if (!buffers_.empty())
        return fail(Errc::busy, name_ + ": VIDIOC_S_FMT with buffers allocated (EBUSY)");
    format_ = format;
    width_ = width;
    height_ = height;
    sizeImage_ = sizeImage;
    return ok();
}

Result<unsigned> EmuUvcEndpoint::requestBuffers(unsigned count)
{
    if (streaming_)
        return fail(Errc::busy, name_ + ": VIDIOC_REQBUFS while streaming (EBUSY)");
    if (count > 0 && sizeImage_ == 0)
        return fail(Errc::refused, name_ + ": VIDIOC_REQBUFS before VIDIOC_S_FMT");
    buffers_.assign(count, std::vector<std::uint8_t>(sizeImage_));
    used_.assign(count, 0);
    state_.assign(count, 0);
    return count;
}

std::span<std::uint8_t> EmuUvcEndpoint::buffer(unsigned index)
{
    if (index >= buffers_.size())
        return {};
    return buffers_[index];
}

Status EmuUvcEndpoint::queue(unsigned index, std::size_t bytesUsed)
{
    if (index >= buffers_.size())
        return fail(Errc::invalid_argument, name_ + ": VIDIOC_QBUF index " + std::to_string(index) +
                                                " of " + std::to_string(buffers_.size()) + " (EINVAL)");
    if (state_[index] != 0)
        return fail(Errc::busy, name_ + ": VIDIOC_QBUF of buffer " + std::to_string(index) +
                                    ", already queued (EINVAL)");
    if (bytesUsed == 0 || bytesUsed > buffers_[index].size())
        return fail(Errc::invalid_argument, name_ + ": VIDIOC_QBUF bytesused " +
                                                std::to_string(bytesUsed) + " outside 1.." +
                                                std::to_string(buffers_[index].size()));
    state_[index] = 1;
    used_[index] = bytesUsed;
    return ok();
}

Result<std::optional<unsigned>> EmuUvcEndpoint::dequeue()
{
    for (unsigned i = 0; i < state_.size(); ++i)
        if (state_[i] == 2) {
            state_[i] = 0;
            return std::optional<unsigned>(i);
        }
    return std::optional<unsigned>();
}

Status EmuUvcEndpoint::streamOn()
{
    if (buffers_.empty())
        return fail(Errc::refused, name_ + ": VIDIOC_STREAMON without buffers");
    streaming_ = true;
    return ok();
}

Status EmuUvcEndpoint::streamOff()
{
    streaming_ = false;
    std::fill(state_.begin(), state_.end(), 0);
    return ok();
}

Result<std::optional<UvcEvent>> EmuUvcEndpoint::nextEvent()
{
    if (events_.empty())
        return std::optional<UvcEvent>();
    UvcEvent e = std::move(events_.front());
    events_.pop_front();
    return std::optional<UvcEvent>(std::move(e));
}

Status EmuUvcEndpoint::respond(std::span<const std::uint8_t> data, bool stall)
{
    responses_.emplace_back(data.begin(), data.end());
    stalls_.push_back(stall);
    return ok();
}

void EmuUvcEndpoint::hostGet(std::uint8_t request, std::uint8_t selector)
{
    UvcEvent e;
    e.kind = UvcEvent::Kind::setup;
    e.bRequestType = 0xa1; // class, interface, device-to-host
    e.bRequest = request;
    e.wValue = static_cast<std::uint16_t>(selector << 8);
    e.wIndex = streamingInterface;
    e.wLength = 34;
    push(e);
}

void EmuUvcEndpoint::hostSet(std::uint8_t selector, const UvcStreamingControl& control)
{
    UvcEvent e;
    e.kind = UvcEvent::Kind::setup;
    e.bRequestType = 0x21;
    e.bRequest = setCur;
    e.wValue = static_cast<std::uint16_t>(selector << 8);
    e.wIndex = streamingInterface;
    e.wLength = 34;
    push(e);
    UvcEvent data;
    data.kind = UvcEvent::Kind::data;
    const auto bytes = control.encode();
    data.data.assign(bytes.begin(), bytes.end());
    push(data);
}

std::vector<std::vector<std::uint8_t>> EmuUvcEndpoint::hostReceive()
{
    std::vector<std::vector<std::uint8_t>> out;
    if (!streaming_)
        return out;
    for (unsigned i = 0; i < state_.size(); ++i)
        if (state_[i] == 1) {
            out.emplace_back(buffers_[i].begin(), buffers_[i].begin() + std::ptrdiff_t(used_[i]));
            state_[i] = 2;
        }
    return out;
}

} // namespace camhead::output
