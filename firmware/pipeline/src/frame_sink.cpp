// Built-in frame sinks (PNG snapshots, raw camera frames, YUV4MPEG2 streams) and the registry of sink kinds.
#include "camhead/pipeline/frame_sink.hpp"

#include "named_registry.hpp"

#include "camhead/base/file_io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <optional>
#include <utility>

namespace camhead::pipeline {

namespace {

// A sink's directory (and its parents); a file in the way is an error naming the sink.
Status makeDirectory(const std::string& spec, const std::filesystem::path& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        return fail(Errc::io, spec + ": cannot create directory " + dir.string() + ": " +
                                  (ec ? ec.message() : "a file is in the way"));
    return ok();
}

// ---- png:DIR --------------------------------------------------------------

// Writes DIR/panorama-NNNN.png every snapshotEvery'th frame and the last
// frame at close() (so a run always leaves its final panorama).
class PngSink final : public FrameSink {
public:
    PngSink(std::string spec, std::filesystem::path dir, SinkOptions options)
        : spec_(std::move(spec)), dir_(std::move(dir)), options_(std::move(options))
    {
    }

    Status open(int, int, double) override { return makeDirectory(spec_, dir_); }

    Status write(const image::Image8& frame, std::uint64_t index) override
    {
        lastIndex_ = index;
        if (due(index)) {
            lastWritten_ = index;
            return save("panorama", frame, index);
        }
        last_ = frame;
        return ok();
    }

    // Each view next to its panorama: view-NAME-NNNN.png, at the panorama's cadence.
    Status writeViews(const std::vector<ViewFrame>& views, std::uint64_t index) override
    {
        if (!due(index)) {
            lastViews_ = views;
            return ok();
        }
        for (const auto& view : views)
            if (auto s = save("view-" + view.name, view.frame, index); !s)
                return s;
        return ok();
    }

    Status close() override
    {
        if (lastIndex_ == 0 || lastIndex_ == lastWritten_)
            return ok();
        const auto index = lastIndex_;
        lastWritten_ = index;
        if (auto s = save("panorama", last_, index); !s)
            return s;
        for (const auto& view : lastViews_)
            if (auto s = save("view-" + view.name, view.frame, index); !s)
                return s;
        return ok();
    }

    const std::string& spec() const override { return spec_; }

private:
    bool due(std::uint64_t index) const
    {
        return options_.snapshotEvery > 0 && index % std::uint64_t(options_.snapshotEvery) == 0;
    }

    Status save(const std::string& stem, const image::Image8& frame, std::uint64_t index)
    {
        char number[32];
        std::snprintf(number, sizeof number, "-%04llu.png", static_cast<unsigned long long>(index));
        const auto path = dir_ / (stem + number);
        if (auto s = savePng(path, frame); !s)
            return fail(Error(s.error()).context(spec_));
        if (options_.note)
            options_.note("wrote " + path.string());
        return ok();
    }

    std::string spec_;
    std::filesystem::path dir_;
    SinkOptions options_;
    image::Image8 last_;
    std::vector<ViewFrame> lastViews_;
    std::uint64_t lastIndex_ = 0;
    std::uint64_t lastWritten_ = 0;
};

// ---- raw:DIR ------------------------------------------------------------------

// Each camera's frame as the receiver delivered it, for calibration (camhead-calib reads what
// the stitcher reads): DIR/frame-NNNNNN/cam<slot>.png, 16-bit RGB PNGs holding the receiver's
// codes shifted to the top of the sample (code << (16 - bits): exact, and a viewer shows the
// picture), and DIR/frame-NNNNNN/frame.json with the depth, the shift, the black level and each
// camera's exposure, gain and receiver frame number. Every frame, or every
// --snapshot-every'th. The panorama itself is not written.
class RawSink final : public FrameSink {
public:
    RawSink(std::string spec, std::filesystem::path dir, SinkOptions options)
        : spec_(std::move(spec)), dir_(std::move(dir)), options_(std::move(options))
    {
    }

    // A calibration capture is not overwritten: DIR must hold no frame-* of an earlier run.
    Status open(int, int, double) override
    {
        if (auto s = makeDirectory(spec_, dir_); !s)
            return s;
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(dir_, ec))
            if (entry.path().filename().string().starts_with("frame-"))
                return fail(Errc::refused, spec_ + ": " + dir_.string() + " already holds " +
                                               entry.path().filename().string() +
                                               " of an earlier capture; give a new or empty directory");
        if (ec)
            return fail(Errc::io, spec_ + ": cannot list " + dir_.string() + ": " + ec.message());
        return ok();
    }
    Status write(const image::Image8&, std::uint64_t) override { return ok(); }
    Status close() override { return ok(); }
    const std::string& spec() const override { return spec_; }
    bool wantsSources(std::uint64_t index) const override
    {
        return options_.snapshotEvery <= 0 || index % std::uint64_t(options_.snapshotEvery) == 0;
    }

    Status writeSources(const SourceFrames& sources) override
    {
        char name[32];
        std::snprintf(name, sizeof name, "frame-%06llu", static_cast<unsigned long long>(sources.index));
        const auto dir = dir_ / name;
        if (auto s = makeDirectory(spec_, dir); !s)
            return s;
        nlohmann::json cameras = nlohmann::json::array();
        for (const SourceFrame& camera : sources.cameras) {
            if (camera.width <= 0 || camera.height <= 0 || camera.stride < std::size_t(camera.width) * 6 ||
                camera.rgb48.size() < camera.stride * std::size_t(camera.height - 1) + std::size_t(camera.width) * 6)
                return fail(Errc::invalid_argument, spec_ + ": camera " + std::to_string(camera.slot) +
                                                        ": frame " + std::to_string(camera.width) + "x" +
                                                        std::to_string(camera.height) + " does not fit its buffer");
            image::Image16 image;
            image.width = camera.width;
            image.height = camera.height;
            image.channels = 3;
            image.samples.resize(std::size_t(camera.width) * std::size_t(camera.height) * 3);
            const unsigned shift = 16 - std::min(sources.bits, 16u);
            for (int y = 0; y < camera.height; ++y) {
                const std::uint8_t* line = camera.rgb48.data() + std::size_t(y) * camera.stride;
                std::uint16_t* to = image.samples.data() + std::size_t(y) * std::size_t(camera.width) * 3;
                for (int i = 0; i < camera.width * 3; ++i)
                    to[i] = static_cast<std::uint16_t>((line[2 * i] | line[2 * i + 1] << 8) << shift);
            }
            const std::string file = "cam" + std::to_string(camera.slot) + ".png";
            if (auto s = image::writePng(dir / file, image); !s)
                return fail(Error(s.error()).context(spec_));
            cameras.push_back({{"slot", camera.slot}, {"file", file}, {"width", camera.width},
                               {"height", camera.height}, {"exposure_us", camera.exposureUs},
                               {"gain", camera.gain}, {"receiver_frame", camera.receiverFrame}});
        }
        const nlohmann::json doc = {{"format", "camhead-raw-frames"}, {"version", 1}, {"frame", sources.index},
                                    {"bits", sources.bits}, {"sample_shift", 16 - std::min(sources.bits, 16u)},
                                    {"black", sources.black},
                                    {"layout", "RGB 16-bit PNG per camera; code = sample >> sample_shift"},
                                    {"cameras", cameras}};
        if (auto s = writeFileAtomic((dir / "frame.json").string(), doc.dump(1) + "\n"); !s)
            return fail(Error(s.error()).context(spec_));
        if (options_.note)
            options_.note("wrote " + dir.string() + " (" + std::to_string(sources.cameras.size()) + " cameras)");
        return ok();
    }

private:
    std::string spec_;
    std::filesystem::path dir_;
    SinkOptions options_;
};

// ---- y4m:PATH, y4m:-, y4m444:PATH ---------------------------------------------

// The frame rate as the fraction it is, numerator and denominator below 2^31 (y4m readers
// take ints). camheadd gives 1e9 / its frame-sync period in ns: a whole number of ns is
// 1e9:period reduced (33336880 ns, 29.9968 fps: 12500000:416711, not 29997:1000). Other
// rates are the simplest fraction whose quotient is `fps` as a double (30 -> 30:1,
// 29.97 -> 2997:100, 30000/1001.0 -> 30000:1001): the continued fraction of the double's
// exact binary value. nullopt when neither works (or fps is not in [0.001, 1e6]).
std::optional<std::pair<std::uint64_t, std::uint64_t>> frameRateFraction(double fps)
{
    if (!(fps >= 1e-3 && fps <= 1e6))
        return std::nullopt;
    constexpr std::uint64_t limit = 0x7fffffff;
    if (const double ns = 1e9 / fps; ns < double(limit) && std::abs(ns - std::round(ns)) < 1e-6) {
        const auto period = std::uint64_t(std::llround(ns));
        const std::uint64_t g = std::gcd(std::uint64_t(1'000'000'000), period);
        return std::pair{1'000'000'000 / g, period / g};
    }
    int exponent = 0;
    const double mantissa = std::frexp(fps, &exponent); // fps = mantissa 2^exponent, mantissa in [0.5, 1)
    std::uint64_t num = std::uint64_t(std::ldexp(mantissa, 53));
    std::uint64_t den = std::uint64_t(1) << (53 - exponent); // exponent in [-9, 20]: a shift of 33..62
    std::uint64_t h0 = 0, h1 = 1, k0 = 1, k1 = 0; // the two previous convergents h/k
    while (den != 0) {
        const std::uint64_t a = num / den;
        if ((h1 != 0 && a > (limit - h0) / h1) || (k1 != 0 && a > (limit - k0) / k1))
            return std::nullopt;
        const std::uint64_t h2 = a * h1 + h0, k2 = a * k1 + k0;
        if (h2 != 0 && double(h2) / double(k2) == fps)
            return std::pair{h2, k2};
        h0 = std::exchange(h1, h2);
        k0 = std::exchange(k1, k2);
        num = std::exchange(den, num % den);
    }
    return std::nullopt;
}

// YUV4MPEG2, progressive, square pixels, full-range BT.601 (JFIF) Y'CbCr
// computed from the sRGB-encoded RGB888 panorama (no linearisation). 4:2:0
// ("C420jpeg", chroma centred between the luma samples) averages the RGB of
// each 2x2 block before converting; odd sizes round the chroma planes up.
// "XCOLORRANGE=FULL" tells ffmpeg the range.
class Y4mSink final : public FrameSink {
public:
    Y4mSink(std::string spec, std::string path, bool chroma444)
        : spec_(std::move(spec)), path_(std::move(path)), chroma444_(chroma444)
    {
    }
    ~Y4mSink() override { (void)close(); }

    Status open(int width, int height, double fps) override
    {
        if (width <= 0 || height <= 0)
            return fail(Errc::invalid_argument, spec_ + ": frame size " + std::to_string(width) + "x" +
                                                    std::to_string(height) + " is empty");
        width_ = width;
        height_ = height;
        fps_ = fps;
        if (path_ == "-") {
            file_ = stdout;
        } else {
            file_ = std::fopen(path_.c_str(), "wb");
            if (!file_)
                return fail(Errc::io, spec_ + ": cannot open " + path_ + ": " + std::strerror(errno));
        }
        // The frame rate as the fraction it is (1e9 / the frame-sync period in ns, reduced),
        // else with millihertz resolution.
        auto [num, den] = frameRateFraction(fps).value_or(std::pair<std::uint64_t, std::uint64_t>{0, 1000});
        if (num == 0) {
            num = fps > 0 && std::isfinite(fps) && fps < 1e9 ? std::uint64_t(std::llround(fps * 1000)) : 30000;
            if (num == 0)
                num = 30000;
            const auto g = std::gcd(num, den);
            num /= g;
            den /= g;
        }
        char header[160];
        std::snprintf(header, sizeof header, "YUV4MPEG2 W%d H%d F%llu:%llu Ip A1:1 %s XCOLORRANGE=FULL\n", width,
                      height, static_cast<unsigned long long>(num), static_cast<unsigned long long>(den),
                      chroma444_ ? "C444 XYSCSS=444" : "C420jpeg XYSCSS=420JPEG");
        return put(header, std::strlen(header));
    }

    Status write(const image::Image8& frame, std::uint64_t index) override
    {
        if (!file_)
            return fail(Errc::refused, spec_ + ": write before open");
        if (frame.width != width_ || frame.height != height_ || frame.channels != 3)
            return fail(Errc::invalid_argument,
                        spec_ + ": frame " + std::to_string(index) + " is " + std::to_string(frame.width) + "x" +
                            std::to_string(frame.height) + "x" + std::to_string(frame.channels) +
                            ", the stream is " + std::to_string(width_) + "x" + std::to_string(height_) + "x3");
        const std::size_t w = std::size_t(width_), h = std::size_t(height_);
        const std::size_t cw = chroma444_ ? w : (w + 1) / 2, ch = chroma444_ ? h : (h + 1) / 2;
        buffer_.resize(6 + w * h + 2 * cw * ch);
        std::memcpy(buffer_.data(), "FRAME\n", 6);
        std::uint8_t* yPlane = buffer_.data() + 6;
        std::uint8_t* cbPlane = yPlane + w * h;
        std::uint8_t* crPlane = cbPlane + cw * ch;
        const std::uint8_t* px = frame.samples.data();
        for (std::size_t y = 0; y < h; ++y)
            for (std::size_t x = 0; x < w; ++x) {
                const std::uint8_t* p = px + (y * w + x) * 3;
                const auto c = rgbToYcbcr601Full(p[0], p[1], p[2]);
                yPlane[y * w + x] = c.y;
                if (chroma444_) {
                    cbPlane[y * w + x] = c.cb;
                    crPlane[y * w + x] = c.cr;
                }
            }
        if (!chroma444_)
            for (std::size_t cy = 0; cy < ch; ++cy)
                for (std::size_t cx = 0; cx < cw; ++cx) {
                    int sum[3] = {0, 0, 0};
                    int n = 0;
                    for (std::size_t dy = 0; dy < 2; ++dy)
                        for (std::size_t dx = 0; dx < 2; ++dx) {
                            const std::size_t x = cx * 2 + dx, y = cy * 2 + dy;
                            if (x >= w || y >= h)
                                continue;
                            const std::uint8_t* p = px + (y * w + x) * 3;
                            sum[0] += p[0];
                            sum[1] += p[1];
                            sum[2] += p[2];
                            ++n;
                        }
                    const auto c = rgbToYcbcr601Full((sum[0] + n / 2) / n, (sum[1] + n / 2) / n, (sum[2] + n / 2) / n);
                    cbPlane[cy * cw + cx] = c.cb;
                    crPlane[cy * cw + cx] = c.cr;
                }
        if (auto s = put(buffer_.data(), buffer_.size()); !s)
            return fail(Error(s.error()).context("frame " + std::to_string(index)));
        return ok();
    }

    // Each view into a stream of its own next to PATH (out.y4m: out-NAME.y4m), opened at its
    // first frame with the view's size; not with y4m:- (one stream on standard output).
    Status writeViews(const std::vector<ViewFrame>& views, std::uint64_t index) override
    {
        if (path_ == "-")
            return ok();
        for (const auto& view : views) {
            auto& sink = views_[view.name];
            if (!sink) {
                const std::filesystem::path path = path_;
                const auto file = path.parent_path() / (path.stem().string() + "-" + view.name +
                                                        (path.has_extension() ? path.extension().string() : ".y4m"));
                sink = std::make_unique<Y4mSink>(spec_ + " (view " + view.name + ")", file.string(), chroma444_);
                if (auto s = sink->open(view.frame.width, view.frame.height, fps_); !s)
                    return s;
            }
            if (auto s = sink->write(view.frame, index); !s)
                return s;
        }
        return ok();
    }

    Status close() override
    {
        Status views = ok();
        for (auto& [name, sink] : views_)
            if (auto s = sink->close(); !s && views)
                views = s;
        views_.clear();
        if (!views)
            return views;
        if (!file_)
            return ok();
        FILE* f = file_;
        file_ = nullptr;
        if (f == stdout) {
            if (std::fflush(f) != 0)
                return fail(Errc::io, spec_ + ": flushing standard output: " + std::strerror(errno));
            return ok();
        }
        if (std::fclose(f) != 0)
            return fail(Errc::io, spec_ + ": closing " + path_ + ": " + std::strerror(errno));
        return ok();
    }

    const std::string& spec() const override { return spec_; }
    bool usesStdout() const override { return path_ == "-"; }

private:
    // Written through and flushed: a frame counted as written has reached the file or pipe (a
    // small frame left in stdio's buffer failed only at close, after it was counted: y4m:/dev/full),
    // and a reader on a pipe gets every frame whole as it is made.
    Status put(const void* data, std::size_t size)
    {
        if (std::fwrite(data, 1, size, file_) != size || std::fflush(file_) != 0)
            return fail(Errc::io, spec_ + ": writing " + (path_ == "-" ? "standard output" : path_) + ": " +
                                      std::strerror(errno));
        return ok();
    }

    std::string spec_;
    std::string path_;
    bool chroma444_;
    FILE* file_ = nullptr;
    int width_ = 0;
    int height_ = 0;
    double fps_ = 0;
    std::vector<std::uint8_t> buffer_;
    std::map<std::string, std::unique_ptr<Y4mSink>> views_; // --view NAME: its own stream
};

// ---- registry ---------------------------------------------------------------

using Registry = detail::NamedRegistry<SinkFactory>;

Registry& registry()
{
    static Registry r{
        "sink kind",
        {{"png", "png:DIR         PNG files DIR/panorama-NNNN.png (every --snapshot-every'th and the last)",
          [](const std::string& arg, const SinkOptions& o) -> Result<std::unique_ptr<FrameSink>> {
              return std::make_unique<PngSink>("png:" + arg, arg, o);
          }},
         {"raw", "raw:DIR         camera frames as received, DIR/frame-NNNNNN/cam<slot>.png (16-bit) and frame.json",
          [](const std::string& arg, const SinkOptions& o) -> Result<std::unique_ptr<FrameSink>> {
              return std::make_unique<RawSink>("raw:" + arg, arg, o);
          }},
         {"y4m", "y4m:PATH|-      YUV4MPEG2 4:2:0 (C420jpeg, full-range BT.601) to a file or stdout",
          [](const std::string& arg, const SinkOptions&) -> Result<std::unique_ptr<FrameSink>> {
              return std::make_unique<Y4mSink>("y4m:" + arg, arg, false);
          }},
         {"y4m444", "y4m444:PATH|-   YUV4MPEG2 4:4:4 (C444, full-range BT.601) to a file or stdout",
          [](const std::string& arg, const SinkOptions&) -> Result<std::unique_ptr<FrameSink>> {
              return std::make_unique<Y4mSink>("y4m444:" + arg, arg, true);
          }}}};
    return r;
}

} // namespace

Status savePng(const std::filesystem::path& file, const image::Image8& image)
{
    return image::writePng(file, image);
}

Ycbcr rgbToYcbcr601Full(int r, int g, int b)
{
    auto clip = [](double v) { return std::uint8_t(std::clamp(std::lround(v), 0L, 255L)); };
    return {clip(0.299 * r + 0.587 * g + 0.114 * b), clip(128.0 - 0.168736 * r - 0.331264 * g + 0.5 * b),
            clip(128.0 + 0.5 * r - 0.418688 * g - 0.081312 * b)};
}

Status registerSink(const std::string& kind, const std::string& usage, SinkFactory factory)
{
    return registry().add(kind, usage, std::move(factory));
}

Result<std::unique_ptr<FrameSink>> makeSink(std::string_view spec, const SinkOptions& options)
{
    const auto colon = spec.find(':');
    std::string kinds;
    auto factory = registry().find(spec.substr(0, colon), kinds);
    if (!factory)
        return fail(Errc::invalid_argument, "output '" + std::string(spec) + "': unknown kind (known: " + kinds +
                                                "; written KIND:ARGUMENT)");
    // A kind alone (hdmi, uvc: their arguments are optional) gets an empty argument; the
    // factory of a kind that needs one refuses it. "KIND:" with nothing after it is an error.
    if (colon == std::string_view::npos) {
        // Only a kind whose usage line marks its argument optional ("hdmi[:...]").
        const std::string optional = std::string(spec) + "[:";
        for (const auto& line : registry().usage())
            if (line.starts_with(optional))
                return (*factory)("", options);
        return fail(Errc::invalid_argument, "output '" + std::string(spec) + "': needs an argument (written " +
                                                std::string(spec) + ":ARGUMENT)");
    }
    const std::string argument(spec.substr(colon + 1));
    if (argument.empty())
        return fail(Errc::invalid_argument, "output '" + std::string(spec) + "': nothing after the ':'");
    return (*factory)(argument, options);
}

std::vector<std::string> sinkUsage() { return registry().usage(); }

} // namespace camhead::pipeline
