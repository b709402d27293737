// OpenEXR reading (RGB radiance) through the RGBA interface.
#include "image_internal.hpp"

#include <ImfArray.h>
#include <ImfHeader.h>
#include <ImfRgbaFile.h>

#include <cstdint>
#include <fstream>
#include <string>

namespace camhead::image {

namespace {

// Walks the attribute list of every header of an OpenEXR file (magic, version, then per
// header: name\0 type\0 int32 size, value, ... and an empty name) and refuses one whose
// declared value size runs past the end of the file. OpenEXR allocates a string attribute's
// declared size before reading it: 535 bytes could ask for 1.6 GB (tests/fuzz/crashes).
Status checkExrAttributeSizes(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::error_code ec;
    const auto fileSize = std::filesystem::file_size(file, ec);
    if (!in || ec)
        return fail(Errc::io, file.string() + ": cannot open");
    unsigned char head[8];
    if (!in.read(reinterpret_cast<char*>(head), 8) || head[0] != 0x76 || head[1] != 0x2f ||
        head[2] != 0x31 || head[3] != 0x01)
        return fail(Errc::parse, file.string() + ": not an OpenEXR file (no magic number)");
    const bool multipart = (head[5] & 0x10) != 0; // version flags, bit 12
    const std::size_t maxName = (head[5] & 0x04) ? 255 : 31; // bit 10: long names
    auto readName = [&](std::string& out) {
        out.clear();
        for (char c; in.get(c);) {
            if (c == '\0')
                return true;
            if (out.size() >= maxName)
                return false;
            out += c;
        }
        return false;
    };
    for (int header = 0; header < 1024; ++header) {
        std::string name, type;
        int attributes = 0;
        for (;; ++attributes) {
            if (!readName(name))
                return fail(Errc::parse, file.string() + ": OpenEXR header cut short or a name too long");
            if (name.empty())
                break;
            if (!readName(type))
                return fail(Errc::parse, file.string() + ": OpenEXR attribute " + name + ": bad type name");
            unsigned char sizeBytes[4];
            if (!in.read(reinterpret_cast<char*>(sizeBytes), 4))
                return fail(Errc::parse, file.string() + ": OpenEXR attribute " + name + ": cut short");
            const std::uint32_t size = std::uint32_t(sizeBytes[0]) | std::uint32_t(sizeBytes[1]) << 8 |
                                       std::uint32_t(sizeBytes[2]) << 16 | std::uint32_t(sizeBytes[3]) << 24;
            const auto at = static_cast<std::uint64_t>(in.tellg());
            if (size > 0x7fffffffu || at + size > fileSize)
                return fail(Errc::parse, file.string() + ": OpenEXR attribute " + name + " declares " +
                                             std::to_string(size) + " bytes, past the end of the " +
                                             std::to_string(fileSize) + "-byte file");
            in.seekg(static_cast<std::streamoff>(size), std::ios::cur);
        }
        // A single-part file has one header; a multipart one ends its list with an empty one.
        if (!multipart || attributes == 0)
            return ok();
    }
    return fail(Errc::parse, file.string() + ": more than 1024 OpenEXR part headers");
}

} // namespace

Result<ImageF> readExr(const std::filesystem::path& file)
{
    // A FIFO would block OpenEXR's open() forever.
    if (auto regular = requireRegularFile(file.string()); !regular)
        return fail(regular.error());
    if (auto sizes = checkExrAttributeSizes(file); !sizes)
        return fail(sizes.error());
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
