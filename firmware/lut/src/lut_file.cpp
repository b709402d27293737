// LUT file writer and verifying reader.
#include "camhead/lut/lut_file.hpp"

#include "camhead/base/crc32.hpp"
#include "camhead/base/file_io.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <span>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <unistd.h>

namespace camhead::lut {

namespace {

// The layout of lut-format.md, generated from fpga-bitstreams/panohead/lut-header.json.
namespace hdr = lutfmt::header;
namespace cam = lutfmt::camera;
namespace ent = lutfmt::entry;

// Contribution's word (lut.hpp) and the formats the header declares are the JSON's.
static_assert(Contribution::kPositionFracBits == hdr::POSITION_FRAC_BITS::value &&
              Contribution::kPositionFracBits == ent::X::fracBits);
static_assert(Contribution::kWeightFracBits == hdr::WEIGHT_FRAC_BITS::value &&
              Contribution::kWeightFracBits == ent::WEIGHT::fracBits);
static_assert(Contribution::kGainFracBits == hdr::GAIN_FRAC_BITS::value &&
              Contribution::kGainFracBits == ent::GAIN::fracBits);
static_assert(LutFormat::kEntryBytes == hdr::ENTRY_SIZE::value);
static_assert(Contribution::kEmptyCamera == ent::CAMERA::empty && Contribution::kMaxPosition == ent::X::max &&
              Contribution::kMaxGain == ent::GAIN::max);
static_assert(LutCamera::kMaxIdBytes + 1 == cam::ID::size);

std::uint32_t toFixed(double value, int fracBits, std::uint64_t max)
{
    const double scaled = std::round(value * double(std::uint64_t(1) << fracBits));
    if (!(scaled >= 0))
        return 0;
    return static_cast<std::uint32_t>(std::min<double>(scaled, double(max)));
}

double fromFixed(std::uint64_t value, int fracBits)
{
    return double(value) / double(std::uint64_t(1) << fracBits);
}

std::uint32_t headerCrc(std::span<const std::uint8_t> bytes, std::size_t headerBytes)
{
    const auto crc = crc32(bytes.subspan(0, hdr::HEADER_CRC::offset));
    return crc32(bytes.subspan(LutFormat::kFixedHeaderBytes, headerBytes - LutFormat::kFixedHeaderBytes), crc);
}

} // namespace

std::size_t LutFormat::headerBytes(std::size_t cameras)
{
    const std::size_t raw = kFixedHeaderBytes + kCameraRecordBytes * cameras;
    return (raw + kAlignment - 1) / kAlignment * kAlignment;
}

Result<std::vector<std::uint8_t>> serializeLut(const Lut& lut)
{
    if (lut.k < 1 || lut.k > LutFormat::kMaxK)
        return fail(Errc::invalid_argument, "LUT: K = " + std::to_string(lut.k) + " is not 1..4");
    if (lut.cameras.empty() || lut.cameras.size() > LutFormat::kMaxCameras)
        return fail(Errc::invalid_argument, "LUT: " + std::to_string(lut.cameras.size()) +
                                                " cameras is not 1..63");
    const std::size_t entryBytes = lut.pixelCount() * std::size_t(lut.k) * LutFormat::kEntryBytes;
    if (lut.entries.size() != lut.pixelCount() * std::size_t(lut.k))
        return fail(Errc::invalid_argument, "LUT: entry count does not match W x H x K");
    if (entryBytes > 0xffffffffu)
        return fail(Errc::invalid_argument, "LUT: entries exceed 4 GiB");
    const std::size_t headerBytes = LutFormat::headerBytes(lut.cameras.size());
    std::vector<std::uint8_t> bytes(headerBytes + entryBytes, 0);
    const std::span<std::uint8_t> w(bytes);
    hdr::MAGIC::write(w, hdr::MAGIC::value);
    hdr::VERSION::write(w, hdr::VERSION::value);
    hdr::HEADER_BYTES::write(w, static_cast<std::uint16_t>(headerBytes));
    hdr::WIDTH::write(w, static_cast<std::uint32_t>(lut.grid.width));
    hdr::HEIGHT::write(w, static_cast<std::uint32_t>(lut.grid.height));
    hdr::K::write(w, static_cast<std::uint8_t>(lut.k));
    hdr::CAMERA_COUNT::write(w, static_cast<std::uint8_t>(lut.cameras.size()));
    hdr::BLEND::write(w, static_cast<std::uint8_t>(lut.blend));
    hdr::GRID_TYPE::write(w, static_cast<std::uint8_t>(lut.grid.type));
    hdr::ENTRY_SIZE::write(w, hdr::ENTRY_SIZE::value);
    hdr::POSITION_FRAC_BITS::write(w, hdr::POSITION_FRAC_BITS::value);
    hdr::WEIGHT_FRAC_BITS::write(w, hdr::WEIGHT_FRAC_BITS::value);
    hdr::GAIN_FRAC_BITS::write(w, hdr::GAIN_FRAC_BITS::value);
    hdr::ENTRY_BYTES::write(w, static_cast<std::uint32_t>(entryBytes));
    hdr::CALIBRATION_HASH::write(w, lut.calibrationHash);
    hdr::SIGMA_D::write(w, toFixed(lut.sigmaD, hdr::SIGMA_D::fracBits, 0xffffffffu));
    hdr::SIGMA_R::write(w, static_cast<std::uint16_t>(toFixed(lut.sigmaR, hdr::SIGMA_R::fracBits, 0xffff)));
    hdr::CONFIDENCE::write(w, static_cast<std::uint16_t>(toFixed(lut.confidenceThreshold,
                                                                 hdr::CONFIDENCE::fracBits, 0xffff)));
    const double grid[hdr::GRID::count] = {lut.grid.lonMin, lut.grid.lonMax, lut.grid.latMin, lut.grid.latMax,
                                           lut.grid.yaw,    lut.grid.pitch,  lut.grid.roll,   lut.grid.hfov};
    for (std::size_t i = 0; i < hdr::GRID::count; ++i)
        hdr::GRID::write(w, grid[i], i);
    for (std::size_t i = 0; i < lut.cameras.size(); ++i) {
        const auto& camera = lut.cameras[i];
        if (camera.id.size() > LutCamera::kMaxIdBytes || camera.id.empty())
            return fail(Errc::invalid_argument, "LUT: camera id \"" + camera.id +
                                                    "\" is empty or longer than 19 bytes");
        std::memcpy(bytes.data() + cam::ID::at(i), camera.id.data(), camera.id.size());
        cam::WIDTH::write(w, camera.width, i);
        cam::HEIGHT::write(w, camera.height, i);
        cam::PIXELS::write(w, camera.pixels, i);
    }
    for (std::size_t i = 0; i < lut.entries.size(); ++i)
        lutfmt::storeLe(bytes.data() + headerBytes + i * LutFormat::kEntryBytes, lut.entries[i]);
    hdr::ENTRIES_CRC::write(w, crc32(std::span<const std::uint8_t>(bytes).subspan(headerBytes)));
    hdr::HEADER_CRC::write(w, headerCrc(bytes, headerBytes));
    return bytes;
}

namespace {

// The header of a v1 file: every field checked, its CRC, the camera records; `bytes` holds at
// least the header (the entries may be absent). Returns the header's size; the entries'
// size is in the header (ENTRY_BYTES), checked against W x H x K.
Result<std::size_t> parseLutHeader(std::span<const std::uint8_t> bytes, const std::string& source, Lut& lut)
{
    auto bad = [&](const std::string& what) { return fail(Errc::parse, source + ": " + what); };
    if (bytes.size() < LutFormat::kFixedHeaderBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the " +
                   "128-byte header");
    if (hdr::MAGIC::read(bytes) != LutFormat::kMagic)
        return bad("not a camhead LUT (magic " + hex(hdr::MAGIC::read(bytes), 8) + ", expected " +
                   hex(LutFormat::kMagic, 8) + " \"CLUT\")");
    if (hdr::VERSION::read(bytes) != LutFormat::kVersion)
        return bad("format version " + std::to_string(hdr::VERSION::read(bytes)) +
                   " is not the supported version 1");
    const auto headerBytes = static_cast<std::size_t>(hdr::HEADER_BYTES::read(bytes));
    const auto cameraCount = static_cast<std::size_t>(hdr::CAMERA_COUNT::read(bytes));
    if (cameraCount < 1 || cameraCount > LutFormat::kMaxCameras)
        return bad("camera count " + std::to_string(cameraCount) + " is not 1..63");
    if (headerBytes != LutFormat::headerBytes(cameraCount))
        return bad("header size " + std::to_string(headerBytes) + " does not match " +
                   std::to_string(cameraCount) + " cameras (" +
                   std::to_string(LutFormat::headerBytes(cameraCount)) + ")");
    if (bytes.size() < headerBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the " +
                   std::to_string(headerBytes) + "-byte header");
    const auto storedHeaderCrc = hdr::HEADER_CRC::read(bytes);
    if (headerCrc(bytes, headerBytes) != storedHeaderCrc)
        return bad("header CRC32 mismatch (stored " + hex(storedHeaderCrc, 8) + ", computed " +
                   hex(headerCrc(bytes, headerBytes), 8) + "): the header is corrupted");
    lut.grid.width = static_cast<int>(hdr::WIDTH::read(bytes));
    lut.grid.height = static_cast<int>(hdr::HEIGHT::read(bytes));
    lut.k = static_cast<int>(hdr::K::read(bytes));
    if (lut.k < 1 || lut.k > LutFormat::kMaxK)
        return bad("K = " + std::to_string(lut.k) + " is not 1..4");
    const auto blend = hdr::BLEND::read(bytes);
    if (blend > 2)
        return bad("blend mode " + std::to_string(blend) + " is not 0..2");
    lut.blend = static_cast<BlendMode>(blend);
    const auto gridType = hdr::GRID_TYPE::read(bytes);
    if (gridType > 3)
        return bad("grid type " + std::to_string(gridType) + " is not 0..3");
    lut.grid.type = static_cast<GridType>(gridType);
    if (hdr::ENTRY_SIZE::read(bytes) != hdr::ENTRY_SIZE::value ||
        hdr::POSITION_FRAC_BITS::read(bytes) != hdr::POSITION_FRAC_BITS::value ||
        hdr::WEIGHT_FRAC_BITS::read(bytes) != hdr::WEIGHT_FRAC_BITS::value ||
        hdr::GAIN_FRAC_BITS::read(bytes) != hdr::GAIN_FRAC_BITS::value)
        return bad("fixed-point formats (entry bytes, position, weight, gain fraction bits) are not 8, 4, 14, 8");
    double* grid[hdr::GRID::count] = {&lut.grid.lonMin, &lut.grid.lonMax, &lut.grid.latMin, &lut.grid.latMax,
                      &lut.grid.yaw,    &lut.grid.pitch,  &lut.grid.roll,   &lut.grid.hfov};
    for (std::size_t i = 0; i < hdr::GRID::count; ++i)
        *grid[i] = hdr::GRID::read(bytes, i);
    if (auto checked = PanoramaGrid::create(lut.grid); !checked)
        return bad(checked.error().message());
    const auto entryBytes = static_cast<std::size_t>(hdr::ENTRY_BYTES::read(bytes));
    const std::size_t expected = lut.pixelCount() * std::size_t(lut.k) * LutFormat::kEntryBytes;
    if (entryBytes != expected)
        return bad("entry size " + std::to_string(entryBytes) + " does not match " +
                   std::to_string(lut.grid.width) + "x" + std::to_string(lut.grid.height) +
                   "x K=" + std::to_string(lut.k) + " (" + std::to_string(expected) + ")");
    lut.calibrationHash = hdr::CALIBRATION_HASH::read(bytes);
    lut.sigmaD = fromFixed(hdr::SIGMA_D::read(bytes), hdr::SIGMA_D::fracBits);
    lut.sigmaR = fromFixed(hdr::SIGMA_R::read(bytes), hdr::SIGMA_R::fracBits);
    lut.confidenceThreshold = fromFixed(hdr::CONFIDENCE::read(bytes), hdr::CONFIDENCE::fracBits);
    for (std::size_t i = 0; i < cameraCount; ++i) {
        LutCamera camera;
        const char* id = reinterpret_cast<const char*>(bytes.data() + cam::ID::at(i));
        camera.id.assign(id, strnlen(id, LutCamera::kMaxIdBytes + 1));
        if (camera.id.empty() || camera.id.size() > LutCamera::kMaxIdBytes)
            return bad("camera " + std::to_string(i) + ": id is empty or not NUL-terminated");
        camera.width = cam::WIDTH::read(bytes, i);
        camera.height = cam::HEIGHT::read(bytes, i);
        camera.pixels = cam::PIXELS::read(bytes, i);
        lut.cameras.push_back(camera);
    }
    return headerBytes;
}

} // namespace

Result<Lut> parseLut(std::span<const std::uint8_t> bytes, const std::string& source)
{
    auto bad = [&](const std::string& what) { return fail(Errc::parse, source + ": " + what); };
    Lut lut;
    const auto parsedHeader = parseLutHeader(bytes, source, lut);
    if (!parsedHeader)
        return fail(parsedHeader.error());
    const std::size_t headerBytes = *parsedHeader;
    const std::size_t entryBytes = static_cast<std::size_t>(hdr::ENTRY_BYTES::read(bytes));
    const std::size_t cameraCount = lut.cameras.size();
    if (bytes.size() != headerBytes + entryBytes)
        return bad((bytes.size() < headerBytes + entryBytes ? "truncated: " : "trailing bytes: ") +
                   std::to_string(bytes.size()) + " bytes, expected " +
                   std::to_string(headerBytes + entryBytes));
    const auto storedCrc = hdr::ENTRIES_CRC::read(bytes);
    const auto computedCrc = crc32(bytes.subspan(headerBytes));
    if (storedCrc != computedCrc)
        return bad("entries CRC32 mismatch (stored " + hex(storedCrc, 8) + ", computed " +
                   hex(computedCrc, 8) + "): the entries are corrupted");
    lut.entries.resize(lut.pixelCount() * std::size_t(lut.k));
    for (std::size_t i = 0; i < lut.entries.size(); ++i)
        lut.entries[i] = lutfmt::loadLe<std::uint64_t>(bytes.data() + headerBytes + LutFormat::kEntryBytes * i);
    // Entries that passed the CRC can still be wrong if the writer was: check the contract.
    for (std::size_t pixel = 0; pixel < lut.pixelCount(); ++pixel) {
        std::uint32_t sum = 0;
        for (int slot = 0; slot < lut.k; ++slot) {
            const auto c = Contribution::unpack(lut.entries[pixel * std::size_t(lut.k) + std::size_t(slot)]);
            const auto where = [&] {
                return "pixel (" + std::to_string(pixel % std::size_t(lut.grid.width)) + ", " +
                       std::to_string(pixel / std::size_t(lut.grid.width)) + ") slot " +
                       std::to_string(slot) + ": ";
            };
            if (c.empty()) {
                if (c.weight != 0)
                    return bad(where() + "an empty slot has a weight");
                continue;
            }
            if (c.camera >= cameraCount)
                return bad(where() + "camera index " + std::to_string(c.camera) + " is beyond the " +
                           std::to_string(cameraCount) + " cameras");
            const auto& camera = lut.cameras[c.camera];
            if (c.sourceX() > camera.width - 1 || c.sourceY() > camera.height - 1)
                return bad(where() + "source position is outside camera \"" + camera.id + "\"");
            sum += c.weight;
        }
        if (sum != 0 && sum != Contribution::kWeightOne)
            return bad("pixel (" + std::to_string(pixel % std::size_t(lut.grid.width)) + ", " +
                       std::to_string(pixel / std::size_t(lut.grid.width)) + "): weights sum to " +
                       std::to_string(sum) + ", not 16384 (1.0 in u1.14)");
    }
    return lut;
}

namespace {

// The first `bytes` bytes of a LUT file (fewer if it is shorter).
Result<std::vector<std::uint8_t>> readHead(const std::filesystem::path& file, std::size_t bytes)
{
    // A FIFO would block the open below forever, a device is no LUT file.
    if (auto regular = requireRegularFile(file.string()); !regular)
        return fail(regular.error());
    std::ifstream in(file, std::ios::binary);
    if (!in)
        return fail(Errc::not_found, file.string() + ": cannot open the LUT file");
    std::vector<std::uint8_t> head(bytes);
    in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    return head;
}

} // namespace

Result<Lut> readLutFile(const std::filesystem::path& file)
{
    // The fixed header declares the file's size (header + entry bytes): read no more than
    // that, so /dev/zero or a file with trailing data is refused instead of read whole.
    const std::string source = file.string();
    auto read = readHead(file, LutFormat::kFixedHeaderBytes);
    if (!read)
        return fail(read.error());
    const std::vector<std::uint8_t>& head = *read;
    if (head.size() < LutFormat::kFixedHeaderBytes || hdr::MAGIC::read(head) != LutFormat::kMagic ||
        hdr::VERSION::read(head) != LutFormat::kVersion)
        return parseLut(head, source); // names what is wrong with the header
    const auto cameraCount = static_cast<std::size_t>(hdr::CAMERA_COUNT::read(head));
    const std::uint64_t declared =
        std::uint64_t(LutFormat::headerBytes(std::min(cameraCount, LutFormat::kMaxCameras))) +
        hdr::ENTRY_BYTES::read(head);
    if (declared > std::numeric_limits<std::size_t>::max())
        return fail(Errc::refused, source + ": its header declares " + std::to_string(declared) +
                                       " bytes, more than this system can hold");
    auto bytes = readFileLimited(source, static_cast<std::size_t>(declared));
    if (!bytes && bytes.error().code() == Errc::refused)
        return fail(Errc::parse, source + ": trailing bytes: the file is larger than the " +
                                     std::to_string(declared) + " bytes its header declares");
    if (!bytes)
        return fail(bytes.error());
    return parseLut(*bytes, source);
}

Result<Lut> readLutHeaderFile(const std::filesystem::path& file)
{
    const std::string source = file.string();
    auto read = readHead(file, LutFormat::headerBytes(LutFormat::kMaxCameras));
    if (!read)
        return fail(read.error());
    const std::vector<std::uint8_t>& head = *read;
    Lut lut;
    const auto headerBytes = parseLutHeader(head, source, lut);
    if (!headerBytes)
        return fail(headerBytes.error());
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(file, ec);
    const std::uint64_t declared = *headerBytes + hdr::ENTRY_BYTES::read(head);
    if (ec)
        return fail(Errc::io, source + ": " + ec.message());
    if (size != declared)
        return fail(Errc::parse, source + ": " + (size < declared ? "truncated: " : "trailing bytes: ") +
                                     std::to_string(size) + " bytes, expected " + std::to_string(declared));
    return lut;
}

} // namespace camhead::lut
