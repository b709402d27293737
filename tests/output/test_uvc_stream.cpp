// The UVC gadget's V4L2 side against the emulated endpoint: probe/commit, stream on/off, buffer flow.
#include "camhead/output/uvc_stream.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::output;

namespace {

constexpr std::uint8_t getCur = 0x81, getMax = 0x83, getDef = 0x87;
constexpr std::uint8_t probe = 0x01, commit = 0x02;

UvcGadgetConfig gadget()
{
    UvcGadgetConfig config;
    config.formats = {
        {UvcFormat::yuyv, {{640, 360, {333333, 666666}}, {1280, 720, {333333, 1000000}}}},
        {UvcFormat::mjpeg, {{640, 360, {333333}}, {1280, 720, {333333}}}}};
    return config;
}

image::Image8 flat(int w, int h, std::uint8_t v)
{
    return {w, h, 3, std::vector<std::uint8_t>(std::size_t(w) * h * 3, v)};
}

UvcEvent event(UvcEvent::Kind kind)
{
    UvcEvent e;
    e.kind = kind;
    return e;
}

UvcStreamingControl control(std::uint8_t format, std::uint8_t frame, std::uint32_t interval)
{
    UvcStreamingControl c;
    c.formatIndex = format;
    c.frameIndex = frame;
    c.frameInterval = interval;
    return c;
}

void negotiate(EmuUvcEndpoint& host, UvcStreamer& streamer, const UvcStreamingControl& wanted)
{
    host.hostSet(probe, wanted);
    host.hostGet(getCur, probe);
    REQUIRE(streamer.handleEvents());
    const auto agreed = UvcStreamingControl::decode(host.responses().back()).value();
    host.hostSet(commit, agreed);
    REQUIRE(streamer.handleEvents());
}

} // namespace

TEST_CASE("GET_DEF and GET_MAX of the probe span the configured formats", "[uvc]")
{
    EmuUvcEndpoint host;
    UvcStreamer streamer(host, gadget());
    host.hostGet(getDef, probe);
    host.hostGet(getMax, probe);
    REQUIRE(streamer.handleEvents());
    REQUIRE(host.responses().size() == 2);
    auto def = UvcStreamingControl::decode(host.responses()[0]).value();
    CHECK(def.formatIndex == 1);
    CHECK(def.frameIndex == 1);
    CHECK(def.frameInterval == 333333);
    CHECK(def.maxVideoFrameSize == 640u * 360u * 2u);
    CHECK(def.maxPayloadTransferSize == 3072);
    auto max = UvcStreamingControl::decode(host.responses()[1]).value();
    CHECK(max.formatIndex == 2);
    CHECK(max.frameIndex == 2);
}

TEST_CASE("a probe too fast for high-speed USB comes back downsized", "[uvc]")
{
    EmuUvcEndpoint host;
    UvcStreamer streamer(host, gadget());
    host.hostSet(probe, control(1, 2, 333333)); // YUYV 720p30: 55 MB/s
    host.hostGet(getCur, probe);
    REQUIRE(streamer.handleEvents());
    auto agreed = UvcStreamingControl::decode(host.responses().back()).value();
    CHECK(agreed.frameIndex == 2);
    CHECK(agreed.frameInterval == 1000000); // 720p10 fits
    REQUIRE_FALSE(streamer.notes().empty());
    CHECK(streamer.notes().back().find("instead") != std::string::npos);
}

TEST_CASE("commit, stream on, frames queued as YUYV, the host takes them, stream off", "[uvc]")
{
    EmuUvcEndpoint host;
    UvcStreamer streamer(host, gadget());
    negotiate(host, streamer, control(1, 1, 333333));
    CHECK(streamer.committed().frameIndex == 1);
    host.push(event(UvcEvent::Kind::streamOn));
    REQUIRE(streamer.handleEvents());
    REQUIRE(streamer.streaming());
    CHECK(host.streaming());
    CHECK(host.format() == UvcFormat::yuyv);
    CHECK(host.width() == 640);
    for (int i = 0; i < 6; ++i)
        REQUIRE(streamer.pushFrame(flat(640, 360, 255)));
    CHECK(streamer.framesQueued() == UvcStreamer::bufferCount);
    CHECK(streamer.framesDropped() == 2); // all four buffers with the host
    auto sent = host.hostReceive();
    REQUIRE(sent.size() == UvcStreamer::bufferCount);
    CHECK(sent[0].size() == 640u * 360u * 2u);
    CHECK(sent[0][0] == 235); // white, limited range
    REQUIRE(streamer.pushFrame(flat(640, 360, 0)));
    CHECK(streamer.framesQueued() == UvcStreamer::bufferCount + 1);
    auto frameOfWrongSize = streamer.pushFrame(flat(320, 180, 0));
    REQUIRE_FALSE(frameOfWrongSize);
    CHECK(frameOfWrongSize.error().message().find("committed 640x360") != std::string::npos);
    host.push(event(UvcEvent::Kind::streamOff));
    REQUIRE(streamer.handleEvents());
    CHECK_FALSE(streamer.streaming());
    CHECK_FALSE(host.streaming());
    REQUIRE(streamer.pushFrame(flat(640, 360, 0))); // ignored while stopped
}

TEST_CASE("an MJPEG commit streams JPEG payloads", "[uvc]")
{
    EmuUvcEndpoint host;
    UvcStreamer streamer(host, gadget());
    negotiate(host, streamer, control(2, 2, 333333));
    host.push(event(UvcEvent::Kind::streamOn));
    REQUIRE(streamer.handleEvents());
    CHECK(host.format() == UvcFormat::mjpeg);
    REQUIRE(streamer.pushFrame(flat(1280, 720, 90)));
    auto sent = host.hostReceive();
    REQUIRE(sent.size() == 1);
    REQUIRE(sent[0].size() > 4);
    CHECK(sent[0][0] == 0xff);
    CHECK(sent[0][1] == 0xd8);
    CHECK(sent[0][sent[0].size() - 1] == 0xd9);
}

TEST_CASE("requests on the control interface are stalled; DATA without SET is refused", "[uvc]")
{
    EmuUvcEndpoint host;
    UvcStreamer streamer(host, gadget());
    UvcEvent setup;
    setup.kind = UvcEvent::Kind::setup;
    setup.bRequest = getCur;
    setup.wValue = 0x0200;
    setup.wIndex = 0; // control interface
    setup.wLength = 2;
    host.push(setup);
    REQUIRE(streamer.handleEvents());
    REQUIRE(host.stalls().size() == 1);
    CHECK(host.stalls()[0]);
    host.push({UvcEvent::Kind::data, 0, 0, 0, 0, 0, std::vector<std::uint8_t>(34)});
    auto orphan = streamer.handleEvents();
    REQUIRE_FALSE(orphan);
    CHECK(orphan.error().message().find("without a SET_CUR") != std::string::npos);
}

TEST_CASE("the emulated endpoint enforces the V4L2 call order", "[uvc]")
{
    EmuUvcEndpoint node;
    CHECK(node.requestBuffers(2).error().message().find("before VIDIOC_S_FMT") != std::string::npos);
    REQUIRE(node.setFormat(UvcFormat::yuyv, 64, 32, 4096));
    CHECK(node.streamOn().error().message().find("without buffers") != std::string::npos);
    REQUIRE(node.requestBuffers(2));
    REQUIRE(node.queue(0, 100));
    CHECK(node.queue(0, 100).error().code() == Errc::busy);
    CHECK(node.queue(1, 5000).error().code() == Errc::invalid_argument);
    CHECK(node.setFormat(UvcFormat::yuyv, 64, 32, 4096).error().code() == Errc::busy);
}
