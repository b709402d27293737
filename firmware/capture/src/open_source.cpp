// Capture backend selection from the board file.
#include "camhead/capture/open_source.hpp"

#include "camhead/capture/libcamera_source.hpp"
#include "camhead/capture/v4l2_source.hpp"

namespace camhead::capture {

namespace {

// Owns the V4l2Source's configuration while borrowing the I/O layer.
class OwnedV4l2Source final : public Source {
public:
    OwnedV4l2Source(V4l2Io& io, V4l2SourceConfig config) : source_(io, std::move(config)) {}
    std::string describe() const override { return source_.describe(); }
    Status open() override { return source_.open(); }
    Result<StreamFormat> configure(const StreamRequest& r) override { return source_.configure(r); }
    Status start() override { return source_.start(); }
    Result<Frame> waitFrame(hal::Nanos timeout) override { return source_.waitFrame(timeout); }
    Status release(const Frame& frame) override { return source_.release(frame); }
    Status stop() override { return source_.stop(); }
    ExposureLimits limits() const override { return source_.limits(); }
    Result<Exposure> setExposure(const Exposure& request) override { return source_.setExposure(request); }

private:
    V4l2Source source_;
};

} // namespace

Result<std::unique_ptr<Source>> openSource(const board::SensorSlot& slot, V4l2Io& io)
{
    const std::string where = "camera slot " + std::to_string(slot.slot) + " (" + slot.part + ")";
    using Backend = board::CaptureDesc::Backend;
    switch (slot.capture.backend) {
    case Backend::fpga:
        return fail(Errc::invalid_argument, where + " is received by the PL (" + slot.receiver +
                                                "), not by a kernel capture backend");
    case Backend::libcamera: {
        auto source = makeLibcameraSource(slot.capture.camera);
        if (!source)
            return fail(Errc::unsupported, where + ": this build has no libcamera (libcamera-dev for the target)");
        return source;
    }
    case Backend::v4l2: {
        auto controls = SensorControlModel::forPart(slot.capture.controls.empty() ? slot.part : slot.capture.controls);
        if (!controls)
            return fail(controls.error().context(where));
        return std::unique_ptr<Source>(
            std::make_unique<OwnedV4l2Source>(io, V4l2SourceConfig{slot.capture.video, slot.capture.subdev, *controls}));
    }
    }
    return fail(Errc::invalid_argument, where + ": unknown capture backend");
}

} // namespace camhead::capture
