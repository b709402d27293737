// Outputs of the streaming loop: every panorama goes to each FrameSink made from an --output spec.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/image/image.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace camhead::pipeline {

// Settings some sinks use (from the command line / config file).
struct SinkOptions {
    int snapshotEvery = 0; // png: write every Nth frame (0: only the last one)
    // Where a sink reports what it wrote ("wrote out/panorama-0010.png"); may be empty.
    std::function<void(const std::string&)> note;
};

// One camera's frame as its receiver wrote it to the ring (RGB48: three little-endian 16-bit
// codes a pixel, `stride` bytes a line), with the setting it was taken with.
struct SourceFrame {
    int slot = 0; // the board's sensor slot
    int width = 0;
    int height = 0;
    std::size_t stride = 0;
    std::span<const std::uint8_t> rgb48; // stride x height bytes, valid until the next frame
    double exposureUs = 0;
    double gain = 0;                     // analog x digital
    std::uint32_t receiverFrame = 0;     // the receiver's FRAME_COUNT (kernel cameras: the frame sequence)
};

// The sources of one panorama: every camera in the LUT, in slot order.
struct SourceFrames {
    std::uint64_t index = 0; // the panorama's, from 1
    unsigned bits = 10;      // code depth
    unsigned black = 64;     // black level in codes
    std::vector<SourceFrame> cameras;
};

// A view's frame (--view): its name and picture (RGB888 sRGB, the view's own size).
struct ViewFrame {
    std::string name;
    image::Image8 frame;
};

// One output. The loop calls open() once, write() for every frame (index
// counts from 1) and close() at the end, also after an error or a stop
// signal. Frames are RGB888 sRGB of the size given to open().
class FrameSink {
public:
    virtual ~FrameSink() = default;
    virtual Status open(int width, int height, double fps) = 0;
    virtual Status write(const image::Image8& frame, std::uint64_t index) = 0;
    virtual Status close() = 0;
    // The spec it was made from ("png:out"), for logs and errors.
    virtual const std::string& spec() const = 0;
    // True when the sink writes to standard output (text output then goes to stderr).
    virtual bool usesStdout() const { return false; }
    // True when the sink also wants frame `index`'s camera frames (writeSources() after write()).
    virtual bool wantsSources(std::uint64_t /*index*/) const { return false; }
    virtual Status writeSources(const SourceFrames& /*sources*/) { return ok(); }
    // The views of frame `index` (--view order), after write(); sinks without views ignore them.
    virtual Status writeViews(const std::vector<ViewFrame>& /*views*/, std::uint64_t /*index*/) { return ok(); }
};

// Makes a sink of one kind from the text after "KIND:" of a spec.
using SinkFactory =
    std::function<Result<std::unique_ptr<FrameSink>>(const std::string& argument, const SinkOptions& options)>;

// Adds a kind of output ("hdmi", "uvc"); `usage` is one line for --help
// ("hdmi:CONNECTOR  scan-out through the VTC"). Refused when the kind exists.
// png, y4m and y4m444 are built in.
Status registerSink(const std::string& kind, const std::string& usage, SinkFactory factory);

// "png:DIR", "y4m:PATH", "y4m:-", ...: errors name the spec and the problem.
Result<std::unique_ptr<FrameSink>> makeSink(std::string_view spec, const SinkOptions& options);

// One usage line per registered kind, in registration order.
std::vector<std::string> sinkUsage();

// image::writePng (grey or RGB, 8 bits; replaces `file` atomically through writeFileAtomic),
// kept as the sinks' name for it.
Status savePng(const std::filesystem::path& file, const image::Image8& image);

// Full-range BT.601 (JFIF) conversion of one RGB pixel to Y'CbCr, rounded and clipped.
struct Ycbcr {
    std::uint8_t y, cb, cr;
};
Ycbcr rgbToYcbcr601Full(int r, int g, int b);

} // namespace camhead::pipeline
