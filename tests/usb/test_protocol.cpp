// Protocol frames: layouts, CRCs and the decoders' refusals.
#include "camhead/usb/protocol.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::usb;

TEST_CASE("a request frame has the documented header, payload and crc32", "[usb][protocol]")
{
    const Bytes frame = encodeRequest({0x10, 7, toBytes("sysid.SCRATCH")});
    REQUIRE(frame.size() == 8 + 13 + 4);
    CHECK(frame[0] == 0x43);
    CHECK(frame[1] == 1);
    CHECK(frame[2] == 0x10);
    CHECK(frame[3] == 7);
    CHECK(getLe16(frame, 4) == 13);
    auto decoded = decodeRequest(frame);
    REQUIRE(decoded);
    CHECK(decoded->selector == 0x10);
    CHECK(decoded->sequence == 7);
    CHECK(toText(decoded->payload) == "sysid.SCRATCH");
}

TEST_CASE("a frame with a flipped bit, a wrong magic or a wrong length is refused", "[usb][protocol]")
{
    Bytes frame = encodeRequest({0x01, 1, toBytes("abc")});
    Bytes flipped = frame;
    flipped[9] ^= 0x01;
    auto bad = decodeRequest(flipped);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().code() == Errc::parse);
    CHECK_THAT(bad.error().message(), Catch::Contains("request frame: crc32"));

    auto reply = decodeReply(frame); // a request is not a reply
    REQUIRE_FALSE(reply);
    CHECK(reply.error().message() == "reply frame: magic 0x43, expected 0x63");

    frame.pop_back();
    CHECK_THAT(decodeRequest(frame).error().message(), Catch::Contains("payload length 3 does not match"));
    CHECK_THAT(decodeRequest(Bytes(5)).error().message(), Catch::Contains("shorter than the 12-byte minimum"));
}

TEST_CASE("a reply frame carries its code and an unknown code is refused", "[usb][protocol]")
{
    Bytes frame = encodeReply({0x11, 3, Code::readOnly, toBytes("no")});
    auto decoded = decodeReply(frame);
    REQUIRE(decoded);
    CHECK(decoded->code == Code::readOnly);
    frame = encodeReply({0x11, 3, static_cast<Code>(99), {}});
    CHECK(decodeReply(frame).error().message() == "reply frame: unknown reply code 99");
}

TEST_CASE("a DFU block frame checks its data crc and its length", "[usb][protocol]")
{
    const Bytes data = toBytes("0123456789");
    Bytes frame = encodeBlock(5, data);
    REQUIRE(frame.size() == 16 + 10);
    CHECK(getLe32(frame, 0) == blockMagic);
    auto block = decodeBlock(frame);
    REQUIRE(block);
    CHECK(block->block == 5);
    CHECK(block->crcOk);
    frame.back() ^= 0xff;
    CHECK_FALSE(decodeBlock(frame)->crcOk);
    frame.push_back(0);
    CHECK_THAT(decodeBlock(frame).error().message(), Catch::Contains("DFU block 5: length 10 does not match"));
}

TEST_CASE("register replies and DFU status round-trip", "[usb][protocol]")
{
    RegisterReply r{0xdeadbeef, 0x43c00014, 0, 4, 3};
    auto back = decodeRegisterReply(encodeRegisterReply(r));
    REQUIRE(back);
    CHECK(back->value == 0xdeadbeef);
    CHECK(back->address == 0x43c00014);
    CHECK(back->lsb == 4);
    CHECK(back->width == 3);
    DfuStatus s{DfuState::error, Code::dfuCrc, 3, 3072, 0, "block 3 bad"};
    auto st = decodeDfuStatus(encodeDfuStatus(s));
    REQUIRE(st);
    CHECK(st->state == DfuState::error);
    CHECK(st->code == Code::dfuCrc);
    CHECK(st->nextBlock == 3);
    CHECK(st->received == 3072);
    CHECK(st->message == "block 3 bad");
    Bytes raw = encodeDfuStatus(s);
    raw[0] = 3;
    CHECK(decodeDfuStatus(raw).error().message() == "DFU status: unknown state 3");
}
