// Outputs of the streaming loop: every panorama goes to each FrameSink made from an --output spec.
#pragma once

#include "camhead/hal/result.hpp"
#include "camhead/image/image.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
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
