// JPEG decoding with libjpeg-turbo, errors returned instead of exit().
#include "camhead/image/image.hpp"
#include "image_internal.hpp"

#include <csetjmp>
#include <cstdio>
#include <jpeglib.h>

namespace camhead::image {

namespace {

struct ErrorManager {
    jpeg_error_mgr base;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void onJpegError(j_common_ptr info)
{
    // `base` is the first member of ErrorManager: its address is the manager's.
    void* raw = info->err;
    auto* manager = static_cast<ErrorManager*>(raw);
    (*info->err->format_message)(info, manager->message);
    std::longjmp(manager->jump, 1);
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

} // namespace

Result<Image8> readJpeg8(const std::filesystem::path& file, int heldBytesPerSample)
{
    if (auto regular = requireRegularFile(file.string()); !regular)
        return fail(regular.error()); // fopen() would block on a FIFO
    std::unique_ptr<std::FILE, FileCloser> in(std::fopen(file.c_str(), "rb"));
    if (!in)
        return fail(Errc::not_found, file.string() + ": cannot open");
    jpeg_decompress_struct info{};
    ErrorManager errors{};
    info.err = jpeg_std_error(&errors.base);
    errors.base.error_exit = onJpegError;
    Image8 image;
    // Everything the decoder touches after setjmp lives in `image`/`info`,
    // which are not modified between setjmp and a longjmp back here.
    if (setjmp(errors.jump)) {
        jpeg_destroy_decompress(&info);
        return fail(Errc::parse, file.string() + ": JPEG decode failed (" +
                                     std::string(errors.message) + ")");
    }
    jpeg_create_decompress(&info);
    jpeg_stdio_src(&info, in.get());
    jpeg_read_header(&info, TRUE);
    info.out_color_space = info.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    // Before jpeg_start_decompress, which allocates (whole-image buffers for a progressive
    // file): the header's size decides whether anything is allocated at all.
    if (auto size = checkDecodedSize(file, info.image_width, info.image_height,
                                     info.num_components == 1 ? 1 : 3, heldBytesPerSample);
        !size) {
        jpeg_destroy_decompress(&info);
        return fail(size.error());
    }
    jpeg_start_decompress(&info);
    image.width = static_cast<int>(info.output_width);
    image.height = static_cast<int>(info.output_height);
    image.channels = info.output_components;
    image.samples.resize(std::size_t(image.width) * image.height * image.channels);
    while (info.output_scanline < info.output_height) {
        JSAMPROW row = image.samples.data() +
                       std::size_t(info.output_scanline) * image.width * image.channels;
        jpeg_read_scanlines(&info, &row, 1);
    }
    jpeg_finish_decompress(&info);
    jpeg_destroy_decompress(&info);
    return image;
}

} // namespace camhead::image
