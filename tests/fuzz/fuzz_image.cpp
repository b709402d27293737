// Image files (PNG, JPEG, OpenEXR; the decoder is chosen by the magic bytes): the input as a
// file, read by camhead::image::readLinear and, for 8- and 16-bit PNG, readPng8/readPng16.
// One source for the fuzz_png, fuzz_jpeg and fuzz_exr targets, which differ in their seeds.
#include "fuzz_common.hpp"

#include "camhead/image/image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const camhead::fuzz::MemFile file(data, size);
    (void)camhead::image::readLinear(file.path());
    if (size >= 8 && data[0] == 0x89 && data[1] == 'P') {
        (void)camhead::image::readPng8(file.path());
        (void)camhead::image::readPng16(file.path());
    }
    return 0;
}
