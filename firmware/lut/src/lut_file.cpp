// LUT file writer and verifying reader.
#include "camhead/lut/lut_file.hpp"

#include "camhead/hal/crc32.hpp"
#include "camhead/hal/file_io.hpp"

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

constexpr std::size_t kHeaderCrcOffset = 124;
constexpr std::size_t kGridParamsOffset = 48;

class ByteWriter {
public:
    explicit ByteWriter(std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
    void put(std::size_t offset, std::uint64_t value, int size)
    {
        for (int i = 0; i < size; ++i)
            bytes_[offset + std::size_t(i)] = static_cast<std::uint8_t>(value >> (8 * i));
    }
    void putDouble(std::size_t offset, double value) { put(offset, std::bit_cast<std::uint64_t>(value), 8); }

private:
    std::vector<std::uint8_t>& bytes_;
};

std::uint64_t get(std::span<const std::uint8_t> bytes, std::size_t offset, int size)
{
    std::uint64_t value = 0;
    for (int i = 0; i < size; ++i)
        value |= std::uint64_t(bytes[offset + std::size_t(i)]) << (8 * i);
    return value;
}

double getDouble(std::span<const std::uint8_t> bytes, std::size_t offset)
{
    return std::bit_cast<double>(get(bytes, offset, 8));
}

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
    const auto crc = crc32(bytes.subspan(0, kHeaderCrcOffset));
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
    ByteWriter w(bytes);
    w.put(0, LutFormat::kMagic, 4);
    w.put(4, LutFormat::kVersion, 2);
    w.put(6, headerBytes, 2);
    w.put(8, std::uint64_t(lut.grid.width), 4);
    w.put(12, std::uint64_t(lut.grid.height), 4);
    w.put(16, std::uint64_t(lut.k), 1);
    w.put(17, lut.cameras.size(), 1);
    w.put(18, static_cast<std::uint8_t>(lut.blend), 1);
    w.put(19, static_cast<std::uint8_t>(lut.grid.type), 1);
    w.put(20, LutFormat::kEntryBytes, 1);
    w.put(21, Contribution::kPositionFracBits, 1);
    w.put(22, Contribution::kWeightFracBits, 1);
    w.put(23, Contribution::kGainFracBits, 1);
    w.put(24, entryBytes, 4);
    w.put(32, lut.calibrationHash, 8);
    w.put(40, toFixed(lut.sigmaD, 16, 0xffffffffu), 4);
    w.put(44, toFixed(lut.sigmaR, 16, 0xffff), 2);
    w.put(46, toFixed(lut.confidenceThreshold, 16, 0xffff), 2);
    const double grid[] = {lut.grid.lonMin, lut.grid.lonMax, lut.grid.latMin, lut.grid.latMax,
                           lut.grid.yaw,    lut.grid.pitch,  lut.grid.roll,   lut.grid.hfov};
    for (std::size_t i = 0; i < 8; ++i)
        w.putDouble(kGridParamsOffset + 8 * i, grid[i]);
    for (std::size_t i = 0; i < lut.cameras.size(); ++i) {
        const auto& camera = lut.cameras[i];
        if (camera.id.size() > LutCamera::kMaxIdBytes || camera.id.empty())
            return fail(Errc::invalid_argument, "LUT: camera id \"" + camera.id +
                                                    "\" is empty or longer than 19 bytes");
        const std::size_t record = LutFormat::kFixedHeaderBytes + i * LutFormat::kCameraRecordBytes;
        std::memcpy(bytes.data() + record, camera.id.data(), camera.id.size());
        w.put(record + 20, camera.width, 2);
        w.put(record + 22, camera.height, 2);
        w.put(record + 24, camera.pixels, 4);
    }
    for (std::size_t i = 0; i < lut.entries.size(); ++i)
        w.put(headerBytes + i * 8, lut.entries[i], 8);
    w.put(28, crc32(std::span<const std::uint8_t>(bytes).subspan(headerBytes)), 4);
    w.put(kHeaderCrcOffset, headerCrc(bytes, headerBytes), 4);
    return bytes;
}

Result<Lut> parseLut(std::span<const std::uint8_t> bytes, const std::string& source)
{
    auto bad = [&](const std::string& what) { return fail(Errc::parse, source + ": " + what); };
    if (bytes.size() < LutFormat::kFixedHeaderBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the " +
                   "128-byte header");
    if (get(bytes, 0, 4) != LutFormat::kMagic)
        return bad("not a camhead LUT (magic " + hex(get(bytes, 0, 4), 8) + ", expected " +
                   hex(LutFormat::kMagic, 8) + " \"CLUT\")");
    if (get(bytes, 4, 2) != LutFormat::kVersion)
        return bad("format version " + std::to_string(get(bytes, 4, 2)) +
                   " is not the supported version 1");
    Lut lut;
    const auto headerBytes = static_cast<std::size_t>(get(bytes, 6, 2));
    const auto cameraCount = static_cast<std::size_t>(get(bytes, 17, 1));
    if (cameraCount < 1 || cameraCount > LutFormat::kMaxCameras)
        return bad("camera count " + std::to_string(cameraCount) + " is not 1..63");
    if (headerBytes != LutFormat::headerBytes(cameraCount))
        return bad("header size " + std::to_string(headerBytes) + " does not match " +
                   std::to_string(cameraCount) + " cameras (" +
                   std::to_string(LutFormat::headerBytes(cameraCount)) + ")");
    if (bytes.size() < headerBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the " +
                   std::to_string(headerBytes) + "-byte header");
    const auto storedHeaderCrc = static_cast<std::uint32_t>(get(bytes, kHeaderCrcOffset, 4));
    if (headerCrc(bytes, headerBytes) != storedHeaderCrc)
        return bad("header CRC32 mismatch (stored " + hex(storedHeaderCrc, 8) + ", computed " +
                   hex(headerCrc(bytes, headerBytes), 8) + "): the header is corrupted");
    lut.grid.width = static_cast<int>(get(bytes, 8, 4));
    lut.grid.height = static_cast<int>(get(bytes, 12, 4));
    lut.k = static_cast<int>(get(bytes, 16, 1));
    if (lut.k < 1 || lut.k > LutFormat::kMaxK)
        return bad("K = " + std::to_string(lut.k) + " is not 1..4");
    const auto blend = get(bytes, 18, 1);
    if (blend > 2)
        return bad("blend mode " + std::to_string(blend) + " is not 0..2");
    lut.blend = static_cast<BlendMode>(blend);
    const auto gridType = get(bytes, 19, 1);
    if (gridType > 3)
        return bad("grid type " + std::to_string(gridType) + " is not 0..3");
    lut.grid.type = static_cast<GridType>(gridType);
    if (get(bytes, 20, 1) != LutFormat::kEntryBytes || get(bytes, 21, 1) != Contribution::kPositionFracBits ||
        get(bytes, 22, 1) != Contribution::kWeightFracBits || get(bytes, 23, 1) != Contribution::kGainFracBits)
        return bad("fixed-point formats (entry bytes, position, weight, gain fraction bits) are not 8, 4, 14, 8");
    double* grid[] = {&lut.grid.lonMin, &lut.grid.lonMax, &lut.grid.latMin, &lut.grid.latMax,
                      &lut.grid.yaw,    &lut.grid.pitch,  &lut.grid.roll,   &lut.grid.hfov};
    for (std::size_t i = 0; i < 8; ++i)
        *grid[i] = getDouble(bytes, kGridParamsOffset + 8 * i);
    if (auto checked = PanoramaGrid::create(lut.grid); !checked)
        return bad(checked.error().message());
    const auto entryBytes = static_cast<std::size_t>(get(bytes, 24, 4));
    const std::size_t expected = lut.pixelCount() * std::size_t(lut.k) * LutFormat::kEntryBytes;
    if (entryBytes != expected)
        return bad("entry size " + std::to_string(entryBytes) + " does not match " +
                   std::to_string(lut.grid.width) + "x" + std::to_string(lut.grid.height) +
                   "x K=" + std::to_string(lut.k) + " (" + std::to_string(expected) + ")");
    if (bytes.size() != headerBytes + entryBytes)
        return bad((bytes.size() < headerBytes + entryBytes ? "truncated: " : "trailing bytes: ") +
                   std::to_string(bytes.size()) + " bytes, expected " +
                   std::to_string(headerBytes + entryBytes));
    const auto storedCrc = static_cast<std::uint32_t>(get(bytes, 28, 4));
    const auto computedCrc = crc32(bytes.subspan(headerBytes));
    if (storedCrc != computedCrc)
        return bad("entries CRC32 mismatch (stored " + hex(storedCrc, 8) + ", computed " +
                   hex(computedCrc, 8) + "): the entries are corrupted");
    lut.calibrationHash = get(bytes, 32, 8);
    lut.sigmaD = fromFixed(get(bytes, 40, 4), 16);
    lut.sigmaR = fromFixed(get(bytes, 44, 2), 16);
    lut.confidenceThreshold = fromFixed(get(bytes, 46, 2), 16);
    for (std::size_t i = 0; i < cameraCount; ++i) {
        const std::size_t record = LutFormat::kFixedHeaderBytes + i * LutFormat::kCameraRecordBytes;
        LutCamera camera;
        const char* id = reinterpret_cast<const char*>(bytes.data() + record);
        camera.id.assign(id, strnlen(id, LutCamera::kMaxIdBytes + 1));
        if (camera.id.empty() || camera.id.size() > LutCamera::kMaxIdBytes)
            return bad("camera " + std::to_string(i) + ": id is empty or not NUL-terminated");
        camera.width = static_cast<std::uint16_t>(get(bytes, record + 20, 2));
        camera.height = static_cast<std::uint16_t>(get(bytes, record + 22, 2));
        camera.pixels = static_cast<std::uint32_t>(get(bytes, record + 24, 4));
        lut.cameras.push_back(camera);
    }
    lut.entries.resize(lut.pixelCount() * std::size_t(lut.k));
    for (std::size_t i = 0; i < lut.entries.size(); ++i)
        lut.entries[i] = get(bytes, headerBytes + 8 * i, 8);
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

Result<Lut> readLutFile(const std::filesystem::path& file)
{
    // The fixed header declares the file's size (header + entry bytes): read no more than
    // that, so /dev/zero or a file with trailing data is refused instead of read whole.
    const std::string source = file.string();
    // A FIFO would block the open below forever, a device is no LUT file.
    if (auto regular = requireRegularFile(source); !regular)
        return fail(regular.error());
    std::ifstream in(file, std::ios::binary);
    if (!in)
        return fail(Errc::not_found, source + ": cannot open the LUT file");
    std::vector<std::uint8_t> head(LutFormat::kFixedHeaderBytes);
    in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    if (head.size() < LutFormat::kFixedHeaderBytes || get(head, 0, 4) != LutFormat::kMagic ||
        get(head, 4, 2) != LutFormat::kVersion)
        return parseLut(head, source); // names what is wrong with the header
    in.close();
    const auto cameraCount = static_cast<std::size_t>(get(head, 17, 1));
    const std::uint64_t declared =
        std::uint64_t(LutFormat::headerBytes(std::min(cameraCount, LutFormat::kMaxCameras))) +
        get(head, 24, 4);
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

Status writeFileAtomically(const std::filesystem::path& file, std::span<const std::uint8_t> bytes)
{
    const auto temporary = file.parent_path() /
                           ("." + file.filename().string() + ".tmp" + std::to_string(::getpid()));
    std::FILE* out = std::fopen(temporary.c_str(), "wb");
    if (!out)
        return fail(Errc::io, temporary.string() + ": cannot create: " + std::strerror(errno));
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), out) == bytes.size();
    const bool flushed = std::fflush(out) == 0 && ::fsync(fileno(out)) == 0;
    const int savedErrno = errno;
    const bool closed = std::fclose(out) == 0;
    if (!written || !flushed || !closed) {
        std::remove(temporary.c_str());
        return fail(Errc::io, file.string() + ": write failed: " + std::strerror(savedErrno));
    }
    if (std::rename(temporary.c_str(), file.c_str()) != 0) {
        const int renameErrno = errno;
        std::remove(temporary.c_str());
        return fail(Errc::io, file.string() + ": cannot rename the temporary file: " +
                                  std::strerror(renameErrno));
    }
    return ok();
}

} // namespace camhead::lut
