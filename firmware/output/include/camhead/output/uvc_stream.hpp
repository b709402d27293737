// The V4L2 output side of the UVC gadget: events (probe/commit, stream on/off) and the buffer queue.
#pragma once

#include "camhead/output/uvc.hpp"

#include <array>
#include <deque>
#include <memory>
#include <optional>
#include <span>

namespace camhead::output {

// One UVC event from the gadget driver (linux/usb/g_uvc.h).
struct UvcEvent {
    enum class Kind : std::uint8_t { connect, disconnect, streamOn, streamOff, setup, data };
    Kind kind = Kind::connect;
    // setup: the USB control request
    std::uint8_t bRequestType = 0, bRequest = 0;
    std::uint16_t wValue = 0, wIndex = 0, wLength = 0;
    // data: the host's payload of the preceding SET_CUR
    std::vector<std::uint8_t> data;
};

// What uvc-gadget does with the gadget's video node, as an interface: a
// real one (ioctls on /dev/videoN) and an emulated one for tests.
class UvcEndpoint {
public:
    virtual ~UvcEndpoint() = default;
    virtual const std::string& name() const = 0;
    // VIDIOC_S_FMT on the output queue: fourcc "YUYV" or "MJPG".
    virtual Status setFormat(UvcFormat format, int width, int height, std::uint32_t sizeImage) = 0;
    // VIDIOC_REQBUFS (MMAP) + mmap; 0 frees them. Returns the count granted.
    virtual Result<unsigned> requestBuffers(unsigned count) = 0;
    virtual std::span<std::uint8_t> buffer(unsigned index) = 0;
    virtual Status queue(unsigned index, std::size_t bytesUsed) = 0; // VIDIOC_QBUF
    virtual Result<std::optional<unsigned>> dequeue() = 0;          // VIDIOC_DQBUF, non-blocking
    virtual Status streamOn() = 0;                                   // VIDIOC_STREAMON
    virtual Status streamOff() = 0;                                  // VIDIOC_STREAMOFF
    virtual Result<std::optional<UvcEvent>> nextEvent() = 0;        // VIDIOC_DQEVENT
    // UVCIOC_SEND_RESPONSE: data for a GET, the accepted length for a SET;
    // stall = refuse the request.
    virtual Status respond(std::span<const std::uint8_t> data, bool stall = false) = 0;
};

// /dev/videoN of a bound UVC function (subscribes to the UVC events).
Result<std::unique_ptr<UvcEndpoint>> openLinuxUvcEndpoint(const std::string& device);

// UVC 1.1 video probe and commit control (34 bytes, little-endian).
struct UvcStreamingControl {
    std::uint16_t bmHint = 0;
    std::uint8_t formatIndex = 0; // 1-based over UvcGadgetConfig::formats
    std::uint8_t frameIndex = 0;  // 1-based over that format's frames
    std::uint32_t frameInterval = 0;
    std::uint32_t maxVideoFrameSize = 0;
    std::uint32_t maxPayloadTransferSize = 0;

    std::array<std::uint8_t, 34> encode() const;
    static Result<UvcStreamingControl> decode(std::span<const std::uint8_t> bytes);
};

// The uvc-gadget flow: answers probe/commit on the streaming interface
// (interface 1) with what the configuration and the link bandwidth allow
// (a probe too fast for the link is downsized, noted), starts streaming on
// STREAMON with the committed format (S_FMT, REQBUFS, queue), stops on
// STREAMOFF/disconnect, and turns panoramas into YUYV or MJPEG buffers.
class UvcStreamer {
public:
    UvcStreamer(UvcEndpoint& endpoint, UvcGadgetConfig config);

    // Handles every pending event; errors name the request or call.
    Status handleEvents();
    // While streaming: scales nothing (the frame must have the committed
    // size), encodes into a free buffer and queues it; drops the frame when
    // every buffer is with the host. Not streaming: does nothing.
    Status pushFrame(const image::Image8& frame);

    bool streaming() const { return streaming_; }
    const UvcStreamingControl& committed() const { return commit_; }
    const UvcStreamingControl& probe() const { return probe_; }
    std::uint64_t framesQueued() const { return queued_; }
    std::uint64_t framesDropped() const { return dropped_; }
    const std::vector<std::string>& notes() const { return notes_; }

    static constexpr unsigned bufferCount = 4;

private:
    Status onSetup(const UvcEvent& event);
    Status onData(const UvcEvent& event);
    Status startStreaming();
    Status stopStreaming();
    UvcStreamingControl fill(UvcStreamingControl wanted);
    UvcStreamingControl defaults(bool maximum) const;

    UvcEndpoint& endpoint_;
    UvcGadgetConfig config_;
    UvcStreamingControl probe_;
    UvcStreamingControl commit_;
    std::optional<std::uint8_t> pendingSet_; // control selector awaiting its DATA
    bool streaming_ = false;
    std::vector<unsigned> free_;
    std::uint64_t queued_ = 0;
    std::uint64_t dropped_ = 0;
    std::vector<std::string> notes_;
};

// The emulated gadget video node: a scripted host. Events are pushed by
// the test; queued buffers are "sent" by hostReceive(). It enforces the
// V4L2 rules a real driver does (no QBUF before REQBUFS, no double queue,
// no S_FMT while streaming, bytesused within the buffer).
class EmuUvcEndpoint final : public UvcEndpoint {
public:
    const std::string& name() const override { return name_; }
    Status setFormat(UvcFormat format, int width, int height, std::uint32_t sizeImage) override;
    Result<unsigned> requestBuffers(unsigned count) override;
    std::span<std::uint8_t> buffer(unsigned index) override;
    Status queue(unsigned index, std::size_t bytesUsed) override;
    Result<std::optional<unsigned>> dequeue() override;
    Status streamOn() override;
    Status streamOff() override;
    Result<std::optional<UvcEvent>> nextEvent() override;
    Status respond(std::span<const std::uint8_t> data, bool stall) override;

    // Host side.
    void push(UvcEvent event) { events_.push_back(std::move(event)); }
    // The host's view of a control transfer: SETUP, then (SET) DATA.
    void hostGet(std::uint8_t request, std::uint8_t selector);
    void hostSet(std::uint8_t selector, const UvcStreamingControl& control);
    // Payloads of every queued buffer, which then become dequeueable.
    std::vector<std::vector<std::uint8_t>> hostReceive();
    const std::vector<std::vector<std::uint8_t>>& responses() const { return responses_; }
    const std::vector<bool>& stalls() const { return stalls_; }
    bool streaming() const { return streaming_; }
    UvcFormat format() const { return format_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    std::string name_ = "emu-uvc";
    std::deque<UvcEvent> events_;
    std::vector<std::vector<std::uint8_t>> buffers_;
    std::vector<std::size_t> used_;
    std::vector<int> state_; // 0 owned by the app, 1 queued, 2 done
    std::vector<std::vector<std::uint8_t>> responses_;
    std::vector<bool> stalls_;
    bool streaming_ = false;
    UvcFormat format_ = UvcFormat::yuyv;
    int width_ = 0, height_ = 0;
    std::uint32_t sizeImage_ = 0;
};

} // namespace camhead::output
