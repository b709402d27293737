// UVC payloads from RGB888 frames: packed YUYV (BT.601 limited range) and baseline JPEG via libjpeg-turbo.
#include "camhead/output/uvc.hpp"

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>

namespace camhead::output {

namespace {

Status checkFrame(const image::Image8& rgb, const char* what)
{
    if (rgb.width <= 0 || rgb.height <= 0 || rgb.channels != 3 ||
        rgb.samples.size() != static_cast<std::size_t>(rgb.width) * rgb.height * 3)
        return fail(Errc::invalid_argument, std::string(what) + ": expected an RGB888 frame, got " +
                                                std::to_string(rgb.width) + "x" +
                                                std::to_string(rgb.height) + "x" +
                                                std::to_string(rgb.channels));
    return ok();
}

std::uint8_t clip(double v) { return static_cast<std::uint8_t>(std::lround(std::fmin(255.0, std::fmax(0.0, v)))); }

} // namespace

Result<std::vector<std::uint8_t>> packYuyv(const image::Image8& rgb)
{
    if (auto s = checkFrame(rgb, "YUYV"); !s)
        return fail(s.error());
    if (rgb.width % 2 != 0)
        return fail(Errc::invalid_argument, "YUYV: width " + std::to_string(rgb.width) +
                                                " is odd; 4:2:2 pairs need an even width");
    std::vector<std::uint8_t> out(static_cast<std::size_t>(rgb.width) * rgb.height * 2);
    for (std::size_t i = 0, n = static_cast<std::size_t>(rgb.width) * rgb.height; i < n; i += 2) {
        double y[2], cb = 0, cr = 0;
        for (std::size_t k = 0; k < 2; ++k) {
            const double r = rgb.samples[(i + k) * 3], g = rgb.samples[(i + k) * 3 + 1],
                         b = rgb.samples[(i + k) * 3 + 2];
            y[k] = 16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255.0;
            cb += 128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255.0;
            cr += 128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255.0;
        }
        out[i * 2] = clip(y[0]);
        out[i * 2 + 1] = clip(cb / 2);
        out[i * 2 + 2] = clip(y[1]);
        out[i * 2 + 3] = clip(cr / 2);
    }
    return out;
}

namespace {

struct JpegError {
    jpeg_error_mgr manager;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void onJpegError(j_common_ptr info)
{
    void* raw = info->err;
    auto* error = static_cast<JpegError*>(raw);
    (*info->err->format_message)(info, error->message);
    std::longjmp(error->jump, 1);
}

} // namespace

Result<std::vector<std::uint8_t>> encodeMjpeg(const image::Image8& rgb, int quality)
{
    if (auto s = checkFrame(rgb, "MJPEG"); !s)
        return fail(s.error());
    jpeg_compress_struct info{};
    JpegError error{};
    info.err = jpeg_std_error(&error.manager);
    error.manager.error_exit = onJpegError;
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    if (setjmp(error.jump)) {
        jpeg_destroy_compress(&info);
        std::free(buffer);
        return fail(Errc::io, std::string("MJPEG: libjpeg: ") + error.message);
    }
    jpeg_create_compress(&info);
    jpeg_mem_dest(&info, &buffer, &size);
    info.image_width = static_cast<JDIMENSION>(rgb.width);
    info.image_height = static_cast<JDIMENSION>(rgb.height);
    info.input_components = 3;
    info.in_color_space = JCS_RGB;
    jpeg_set_defaults(&info);
    jpeg_set_quality(&info, quality, TRUE);
    jpeg_start_compress(&info, TRUE);
    while (info.next_scanline < info.image_height) {
        JSAMPROW row = const_cast<JSAMPROW>(
            &rgb.samples[static_cast<std::size_t>(info.next_scanline) * rgb.width * 3]);
        jpeg_write_scanlines(&info, &row, 1);
    }
    jpeg_finish_compress(&info);
    std::vector<std::uint8_t> out(buffer, buffer + size);
    jpeg_destroy_compress(&info);
    std::free(buffer);
    return out;
}

} // namespace camhead::output
