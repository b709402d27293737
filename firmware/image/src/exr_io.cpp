// OpenEXR reading (RGB radiance) through the RGBA interface.
#include "image_internal.hpp"

#include <ImfArray.h>
#include <ImfHeader.h>
#include <ImfRgbaFile.h>

#include <cstdint>

namespace camhead::image {

Result<ImageF> readExr(const std::filesystem::path& file)
{
    // A FIFO would block OpenEXR's open() forever.
    if (auto regular = requireRegularFile(file.string()); !regular)
        return fail(regular.error());
    // OpenEXR reports errors by exception; none leaves this function.
    try {
        // OpenEXR sizes its line offset table from the header before we can look at it:
        // its own sanity check bounds that (4 x our limit, so that checkDecodedSize below
        // gives the message for anything in between).
        Imf::Header::setMaxImageSize(4 * kMaxImageSide, 4 * kMaxImageSide);
        Imf::Header::setMaxTileSize(4 * kMaxImageSide, 4 * kMaxImageSide);
        Imf::RgbaInputFile in(file.c_str());
        const Imath::Box2i window = in.dataWindow();
        const std::int64_t wide = std::int64_t(window.max.x) - window.min.x + 1;
        const std::int64_t high = std::int64_t(window.max.y) - window.min.y + 1;
        // The RGBA buffer (8 bytes a pixel) and the float image (12) are held together.
        if (auto size = checkDecodedSize(file, wide, high, 1, 20); !size)
            return fail(size.error());
        const int width = static_cast<int>(wide);
        const int height = static_cast<int>(high);
        Imf::Array2D<Imf::Rgba> pixels(height, width);
        in.setFrameBuffer(&pixels[0][0] - window.min.x - window.min.y * width, 1,
                          static_cast<std::size_t>(width));
        in.readPixels(window.min.y, window.max.y);
        ImageF image{width, height, 3, {}};
        image.samples.resize(std::size_t(width) * height * 3);
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const Imf::Rgba& p = pixels[y][x];
                image.at(x, y, 0) = p.r;
                image.at(x, y, 1) = p.g;
                image.at(x, y, 2) = p.b;
            }
        return image;
    } catch (const std::exception& e) {
        return fail(Errc::parse, file.string() + ": OpenEXR read failed (" + e.what() + ")");
    }
}

} // namespace camhead::image
