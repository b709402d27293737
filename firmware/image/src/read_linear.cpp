// Format detection by magic bytes and decoding to linear light.
#include "image_internal.hpp"

#include <array>
#include <fstream>

namespace camhead::image {

namespace {

enum class Format { png, jpeg, exr, unknown };

Format sniff(const std::filesystem::path& file, bool& opened)
{
    std::ifstream in(file, std::ios::binary);
    opened = static_cast<bool>(in);
    std::array<unsigned char, 4> magic{};
    in.read(reinterpret_cast<char*>(magic.data()), magic.size());
    if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
        return Format::png;
    if (magic[0] == 0xff && magic[1] == 0xd8)
        return Format::jpeg;
    if (magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01)
        return Format::exr;
    return Format::unknown;
}

ImageF fromSrgb8(const Image8& encoded)
{
    ImageF out{encoded.width, encoded.height, encoded.channels, {}};
    std::array<float, 256> table{};
    for (int i = 0; i < 256; ++i)
        table[std::size_t(i)] = srgbToLinear(static_cast<float>(i) / 255.0f);
    out.samples.reserve(encoded.samples.size());
    for (auto v : encoded.samples)
        out.samples.push_back(table[v]);
    return out;
}

bool isSixteenBitPng(const std::filesystem::path& file)
{
    // IHDR: 8 bytes signature, 4 length, 4 type, 4 width, 4 height, then bit depth.
    std::ifstream in(file, std::ios::binary);
    std::array<unsigned char, 25> header{};
    in.read(reinterpret_cast<char*>(header.data()), header.size());
    return in && header[24] == 16;
}

} // namespace

Status checkDecodedSize(const std::filesystem::path& file, std::int64_t width, std::int64_t height,
                        int channels, int bytesPerSample)
{
    if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
        return fail(Errc::refused, file.string() + ": " + std::to_string(width) + "x" +
                                       std::to_string(height) +
                                       " pixels is outside the decodable 1x1 to " +
                                       std::to_string(kMaxImageSide) + "x" +
                                       std::to_string(kMaxImageSide));
    // At most 2^14 * 2^14 * 3 * 20 < 2^35: no overflow in 64 bits.
    const auto bytes = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) *
                       static_cast<std::uint64_t>(channels) *
                       static_cast<std::uint64_t>(bytesPerSample);
    if (bytes > kMaxImageBytes)
        return fail(Errc::refused, file.string() + ": " + std::to_string(width) + "x" +
                                       std::to_string(height) + " pixels would take " +
                                       std::to_string(bytes >> 20) + " MiB decoded, more than the " +
                                       std::to_string(kMaxImageBytes >> 20) + " MiB maximum");
    return ok();
}

Result<ImageF> readLinear(const std::filesystem::path& file)
{
    // Sniffing opens the file: a FIFO would block it forever.
    if (auto regular = requireRegularFile(file.string()); !regular)
        return fail(regular.error());
    bool opened = false;
    switch (sniff(file, opened)) {
    case Format::png: {
        if (isSixteenBitPng(file)) {
            auto raw = readPng16(file, sizeof(float));
            if (!raw)
                return fail(raw.error());
            ImageF out{raw->width, raw->height, raw->channels, {}};
            out.samples.reserve(raw->samples.size());
            for (auto v : raw->samples)
                out.samples.push_back(static_cast<float>(v) / 65535.0f);
            return out;
        }
        auto encoded = readPng8(file, sizeof(float));
        if (!encoded)
            return fail(encoded.error());
        return fromSrgb8(*encoded);
    }
    case Format::jpeg: {
        auto encoded = readJpeg8(file, sizeof(float));
        if (!encoded)
            return fail(encoded.error());
        return fromSrgb8(*encoded);
    }
    case Format::exr:
        return readExr(file);
    case Format::unknown:
        break;
    }
    if (!opened)
        return fail(Errc::not_found, file.string() + ": cannot open");
    return fail(Errc::parse, file.string() + ": not a PNG, JPEG or OpenEXR file");
}

} // namespace camhead::image
