// OpenEXR reading (RGB radiance) through the RGBA interface.
#include "image_internal.hpp"

#include <ImfArray.h>
#include <ImfHeader.h>
#include <ImfRgbaFile.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

namespace camhead::image {

namespace {

// How far from (0, 0) a data window may start (OpenEXR's own checks allow any int).
constexpr std::int64_t kMaxWindowOrigin = 1 << 20;

std::uint64_t le64(const unsigned char* b)
{
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i)
        v = v << 8 | b[i];
    return v;
}

// A single-part scanline file after its header: the line offset table (one 64-bit offset per
// chunk), and at each offset the chunk's int32 y and int32 data size. OpenEXR allocates a
// chunk's declared size before reading it: 629 bytes asked for 1.8 GB (fuzz_exr). Each chunk
// must lie inside the file. Unknown compressions are left to OpenEXR to refuse.
Status checkExrChunkSizes(std::ifstream& in, const std::filesystem::path& file, std::uint64_t fileSize,
                          const std::int32_t window[4], int compression)
{
    static constexpr int kLinesPerChunk[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256}; // NONE..DWAB
    if (compression < 0 || compression >= int(std::size(kLinesPerChunk)))
        return ok();
    const std::int64_t height = std::int64_t(window[3]) - window[1] + 1;
    if (height <= 0 || height > 4 * std::int64_t(kMaxImageSide))
        return ok(); // OpenEXR's own checks and checkDecodedSize refuse it with their messages
    const std::int64_t chunks = (height + kLinesPerChunk[compression] - 1) / kLinesPerChunk[compression];
    const auto tableAt = static_cast<std::uint64_t>(in.tellg());
    if (tableAt + std::uint64_t(chunks) * 8 > fileSize)
        return fail(Errc::parse, file.string() + ": OpenEXR line offset table (" + std::to_string(chunks) +
                                     " chunks) runs past the end of the file");
    std::vector<unsigned char> table(std::size_t(chunks) * 8);
    in.read(reinterpret_cast<char*>(table.data()), std::streamsize(table.size()));
    for (std::int64_t c = 0; c < chunks; ++c) {
        const std::uint64_t at = le64(table.data() + 8 * c);
        unsigned char chunk[8];
        if (at > fileSize || at + 8 > fileSize || !in.seekg(std::streamoff(at)) ||
            !in.read(reinterpret_cast<char*>(chunk), 8))
            return fail(Errc::parse, file.string() + ": OpenEXR chunk " + std::to_string(c) + " at " +
                                         std::to_string(at) + " lies outside the " + std::to_string(fileSize) +
                                         "-byte file");
        const std::uint32_t size = std::uint32_t(chunk[4]) | std::uint32_t(chunk[5]) << 8 |
                                   std::uint32_t(chunk[6]) << 16 | std::uint32_t(chunk[7]) << 24;
        if (size > 0x7fffffffu || at + 8 + size > fileSize)
            return fail(Errc::parse, file.string() + ": OpenEXR chunk " + std::to_string(c) + " declares " +
                                         std::to_string(size) + " bytes, past the end of the " +
                                         std::to_string(fileSize) + "-byte file");
    }
    return ok();
}

// The value size of the attribute types OpenEXR reads by a fixed layout.
std::optional<std::uint32_t> fixedExrValueSize(const std::string& type)
{
    static const std::pair<const char*, std::uint32_t> kSizes[] = {
        {"box2i", 16}, {"box2f", 16}, {"v2i", 8}, {"v2f", 8}, {"v2d", 16}, {"v3i", 12}, {"v3f", 12},
        {"v3d", 24}, {"int", 4}, {"float", 4}, {"double", 8}, {"compression", 1}, {"lineOrder", 1},
        {"envmap", 1}, {"deepImageState", 1}, {"chromaticities", 32}, {"keycode", 28}, {"timecode", 8},
        {"rational", 8}, {"tiledesc", 9}, {"m33f", 36}, {"m44f", 64}, {"m33d", 72}, {"m44d", 128}};
    for (const auto& [name, size] : kSizes)
        if (type == name)
            return size;
    return std::nullopt;
}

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
    const bool plainScanlines = (head[5] & (0x02 | 0x08 | 0x10)) == 0; // not tiled (9), deep (11), multipart
    std::int32_t window[4] = {0, 0, -1, -1}; // dataWindow: xMin yMin xMax yMax
    int compression = -1;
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
            // OpenEXR reads the value of a known type by that type's layout, whatever size the
            // file declares: a declared size that differs puts its reading out of step with this
            // walk (a box2i declared 144 bytes long had it allocate 1.7 GB for the next one).
            if (const auto fixed = fixedExrValueSize(type); fixed && *fixed != size)
                return fail(Errc::parse, file.string() + ": OpenEXR attribute " + name + " of type " + type +
                                             " declares " + std::to_string(size) + " bytes, not " +
                                             std::to_string(*fixed));
            if (type == "preview") {
                unsigned char wh[8];
                if (size < 8 || !in.read(reinterpret_cast<char*>(wh), 8))
                    return fail(Errc::parse, file.string() + ": OpenEXR preview cut short");
                const std::uint64_t w = std::uint32_t(wh[0]) | std::uint32_t(wh[1]) << 8 | std::uint32_t(wh[2]) << 16 |
                                        std::uint32_t(wh[3]) << 24;
                const std::uint64_t h = std::uint32_t(wh[4]) | std::uint32_t(wh[5]) << 8 | std::uint32_t(wh[6]) << 16 |
                                        std::uint32_t(wh[7]) << 24;
                if (8 + 4 * w * h != size)
                    return fail(Errc::parse, file.string() + ": OpenEXR preview of " + std::to_string(w) + "x" +
                                                 std::to_string(h) + " does not fill its " + std::to_string(size) +
                                                 " bytes");
                in.seekg(static_cast<std::streamoff>(size - 8), std::ios::cur);
                continue;
            }
            if (type == "chlist") {
                // OpenEXR reads a channel list by its own structure, not by its declared size: a
                // list that does not end exactly there puts OpenEXR's reading elsewhere than this
                // walk (a 629-byte file then had it allocate 1.8 GB for a later attribute).
                std::vector<char> list(size);
                if (!in.read(list.data(), std::streamsize(size)))
                    return fail(Errc::parse, file.string() + ": OpenEXR channel list cut short");
                std::size_t pos = 0;
                for (;;) {
                    const auto nul = std::find(list.begin() + std::ptrdiff_t(pos), list.end(), '\0');
                    if (nul == list.end())
                        return fail(Errc::parse, file.string() + ": OpenEXR channel list runs past its " +
                                                     std::to_string(size) + " bytes");
                    const std::size_t length = std::size_t(nul - list.begin()) - pos;
                    pos += length + 1;
                    if (length == 0)
                        break;
                    if (length > maxName || pos + 16 > size)
                        return fail(Errc::parse, file.string() + ": OpenEXR channel list runs past its " +
                                                     std::to_string(size) + " bytes");
                    pos += 16; // pixel type, pLinear and reserved, x and y sampling
                }
                if (pos != size)
                    return fail(Errc::parse, file.string() + ": OpenEXR channel list ends " +
                                                 std::to_string(size - pos) + " bytes before its declared size");
                continue;
            }
            if (name == "dataWindow" && type == "box2i" && size == 16) {
                unsigned char box[16];
                if (!in.read(reinterpret_cast<char*>(box), 16))
                    return fail(Errc::parse, file.string() + ": OpenEXR dataWindow cut short");
                for (int i = 0; i < 4; ++i)
                    window[i] = std::int32_t(std::uint32_t(box[4 * i]) | std::uint32_t(box[4 * i + 1]) << 8 |
                                             std::uint32_t(box[4 * i + 2]) << 16 | std::uint32_t(box[4 * i + 3]) << 24);
                continue;
            }
            if (name == "compression" && type == "compression" && size == 1) {
                char c = 0;
                if (!in.get(c))
                    return fail(Errc::parse, file.string() + ": OpenEXR compression cut short");
                compression = static_cast<unsigned char>(c);
                continue;
            }
            in.seekg(static_cast<std::streamoff>(size), std::ios::cur);
        }
        if (plainScanlines && attributes > 0)
            return checkExrChunkSizes(in, file, fileSize, window, compression);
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
        // OpenEXR addresses the frame buffer from the data window's origin: the base pointer is
        // the buffer minus (min.y * width + min.x) pixels. An origin millions of pixels away
        // (218959117 * 14 overflowed int: fuzz_exr) would put it outside any address space.
        if (std::abs(std::int64_t(window.min.x)) > kMaxWindowOrigin || std::abs(std::int64_t(window.min.y)) > kMaxWindowOrigin)
            return fail(Errc::parse, file.string() + ": OpenEXR data window origin (" + std::to_string(window.min.x) +
                                         ", " + std::to_string(window.min.y) + ") is more than " +
                                         std::to_string(kMaxWindowOrigin) + " pixels from (0, 0)");
        const int width = static_cast<int>(wide);
        const int height = static_cast<int>(high);
        Imf::Array2D<Imf::Rgba> pixels(height, width);
        const std::ptrdiff_t origin = std::ptrdiff_t(window.min.y) * width + window.min.x;
        in.setFrameBuffer(&pixels[0][0] - origin, 1, static_cast<std::size_t>(width));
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
