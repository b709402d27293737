// The generated LUT layout (camhead/regs/lut_format.hpp) against its JSON source,
// re-read at test time, and the bytes serializeLut writes read back through it.
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/lut_mesh.hpp"
#include "camhead/regs/lut_format.hpp"
#include "camhead/regs/panohead_manifest.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

using namespace camhead;
using nlohmann::json;

namespace {

const json& source()
{
    static const json spec = [] {
        std::ifstream in(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "fpga-bitstreams/panohead/lut-header.json");
        REQUIRE(in.good());
        return json::parse(in);
    }();
    return spec;
}

std::uint64_t number(const json& value)
{
    return value.is_string() ? std::stoull(value.get<std::string>(), nullptr, 0) : value.get<std::uint64_t>();
}

// name -> {offset, size in bytes} of one section of the JSON.
std::map<std::string, std::pair<std::size_t, std::size_t>> layout(const char* section)
{
    static const std::map<std::string, std::size_t> sizes = {
        {"u8", 1}, {"u16", 2}, {"u32", 4}, {"u64", 8}, {"f64", 8}, {"char", 1}};
    std::map<std::string, std::pair<std::size_t, std::size_t>> fields;
    for (const auto& f : source()[section]["fields"])
        fields[f["name"].get<std::string>()] = {f["offset"].get<std::size_t>(),
                                                sizes.at(f["type"].get<std::string>()) * f.value("count", 1u)};
    return fields;
}

template <typename F>
void checkField(const std::map<std::string, std::pair<std::size_t, std::size_t>>& fields, const char* name,
                std::size_t base = 0)
{
    INFO(name);
    REQUIRE(fields.count(name) == 1);
    CHECK(F::offset == base + fields.at(name).first);
    if constexpr (requires { F::count; })
        CHECK(F::size * F::count == fields.at(name).second);
    else
        CHECK(F::size == fields.at(name).second);
}

} // namespace

TEST_CASE("the generated LUT constants equal lut-header.json and the design's capabilities", "[lut][format]")
{
    const auto& spec = source();
    CHECK(lutfmt::MAGIC == number(spec["magic"]));
    CHECK(lutfmt::VERSION == spec["version"].get<unsigned>());
    CHECK(lutfmt::ALIGNMENT == spec["alignment"].get<std::size_t>());
    CHECK(lutfmt::FIXED_HEADER_BYTES == spec["header"]["bytes"].get<std::size_t>());
    CHECK(lutfmt::CAMERA_RECORD_BYTES == spec["camera"]["bytes"].get<std::size_t>());
    CHECK(lutfmt::ENTRY_BYTES == spec["entry"]["bytes"].get<std::size_t>());
    CHECK(lutfmt::MAX_K == spec["max_k"].get<unsigned>());
    CHECK(lutfmt::MAX_CAMERAS == spec["max_cameras"].get<std::size_t>());
    CHECK(lutfmt::VERSION == regs::panohead::capability::lut_format_version);
    CHECK(lutfmt::MAX_K == regs::panohead::capability::max_contributions);
    // A v2 (mesh) LUT is at most one stitcher's output, as its reader refuses.
    CHECK(camhead::lut::MeshFormat::kMaxWidth == int(regs::panohead::capability::max_out_width));
    CHECK(camhead::lut::MeshFormat::kMaxHeight == int(regs::panohead::capability::max_out_height));
    CHECK(camhead::lut::MeshFormat::kMaxSourceSize - 1 <= int(lutfmt::entry::X::max >> 4));
}

TEST_CASE("the generated LUT header and camera fields sit at the offsets of lut-header.json", "[lut][format]")
{
    namespace h = lutfmt::header;
    namespace c = lutfmt::camera;
    const auto header = layout("header");
    CHECK(header.size() == 22);
    checkField<h::MAGIC>(header, "MAGIC");
    checkField<h::VERSION>(header, "VERSION");
    checkField<h::HEADER_BYTES>(header, "HEADER_BYTES");
    checkField<h::WIDTH>(header, "WIDTH");
    checkField<h::HEIGHT>(header, "HEIGHT");
    checkField<h::K>(header, "K");
    checkField<h::CAMERA_COUNT>(header, "CAMERA_COUNT");
    checkField<h::BLEND>(header, "BLEND");
    checkField<h::GRID_TYPE>(header, "GRID_TYPE");
    checkField<h::ENTRY_SIZE>(header, "ENTRY_SIZE");
    checkField<h::POSITION_FRAC_BITS>(header, "POSITION_FRAC_BITS");
    checkField<h::WEIGHT_FRAC_BITS>(header, "WEIGHT_FRAC_BITS");
    checkField<h::GAIN_FRAC_BITS>(header, "GAIN_FRAC_BITS");
    checkField<h::ENTRY_BYTES>(header, "ENTRY_BYTES");
    checkField<h::ENTRIES_CRC>(header, "ENTRIES_CRC");
    checkField<h::CALIBRATION_HASH>(header, "CALIBRATION_HASH");
    checkField<h::SIGMA_D>(header, "SIGMA_D");
    checkField<h::SIGMA_R>(header, "SIGMA_R");
    checkField<h::CONFIDENCE>(header, "CONFIDENCE");
    checkField<h::GRID>(header, "GRID");
    checkField<h::RESERVED>(header, "RESERVED");
    checkField<h::HEADER_CRC>(header, "HEADER_CRC");
    const auto camera = layout("camera");
    CHECK(camera.size() == 5);
    checkField<c::ID>(camera, "ID", lutfmt::FIXED_HEADER_BYTES);
    checkField<c::WIDTH>(camera, "WIDTH", lutfmt::FIXED_HEADER_BYTES);
    checkField<c::HEIGHT>(camera, "HEIGHT", lutfmt::FIXED_HEADER_BYTES);
    checkField<c::PIXELS>(camera, "PIXELS", lutfmt::FIXED_HEADER_BYTES);
    checkField<c::RESERVED>(camera, "RESERVED", lutfmt::FIXED_HEADER_BYTES);
    CHECK(c::WIDTH::at(2) == lutfmt::FIXED_HEADER_BYTES + 2 * lutfmt::CAMERA_RECORD_BYTES + 20);
}

TEST_CASE("Contribution's word has the bit fields of lut-header.json", "[lut][format]")
{
    namespace e = lutfmt::entry;
    std::map<std::string, std::pair<unsigned, unsigned>> bits;
    for (const auto& f : source()["entry"]["fields"])
        bits[f["name"].get<std::string>()] = {f["lsb"].get<unsigned>(), f["width"].get<unsigned>()};
    CHECK(bits.at("X") == std::pair{e::X::lsb, e::X::width});
    CHECK(bits.at("Y") == std::pair{e::Y::lsb, e::Y::width});
    CHECK(bits.at("CAMERA") == std::pair{e::CAMERA::lsb, e::CAMERA::width});
    CHECK(bits.at("RANGE") == std::pair{e::RANGE::lsb, e::RANGE::width});
    CHECK(bits.at("WEIGHT") == std::pair{e::WEIGHT::lsb, e::WEIGHT::width});
    CHECK(bits.at("GAIN") == std::pair{e::GAIN::lsb, e::GAIN::width});

    const lut::Contribution c{.x = 0x1234, .y = 0xfedc, .camera = 5, .rangeTerm = true, .weight = 0x5a5a, .gain = 0x2a5};
    const std::uint64_t word = c.pack();
    CHECK(word == (e::X::make(0x1234) | e::Y::make(0xfedc) | e::CAMERA::make(5) | e::RANGE::make(1) |
                   e::WEIGHT::make(0x5a5a) | e::GAIN::make(0x2a5)));
    CHECK(e::GAIN::get(word) == 0x2a5);
    CHECK(lut::Contribution().pack() == e::CAMERA::make(e::CAMERA::empty)); // 0x0000003F00000000
    const auto back = lut::Contribution::unpack(word);
    CHECK((back.x == c.x && back.y == c.y && back.camera == c.camera && back.rangeTerm && back.weight == c.weight &&
           back.gain == c.gain));
}

TEST_CASE("serializeLut's bytes read back through the generated accessors", "[lut][format]")
{
    namespace h = lutfmt::header;
    namespace c = lutfmt::camera;
    lut::Lut l;
    l.grid = lut::PanoramaGrid::defaults(lut::GridType::cylinder, 4, 2);
    l.k = 2;
    l.blend = lut::BlendMode::gaussian;
    l.sigmaD = 2.5;
    l.sigmaR = 0.25;
    l.confidenceThreshold = 0.5;
    l.calibrationHash = 0x0123456789abcdefull;
    l.cameras = {{"cam0", 640, 480, 3}, {"right", 320, 240, 1}};
    l.entries.resize(l.pixelCount() * 2);
    for (auto& word : l.entries)
        word = lut::Contribution().pack();
    auto bytes = lut::serializeLut(l);
    REQUIRE(bytes);
    const std::span<const std::uint8_t> b(*bytes);
    CHECK(h::MAGIC::read(b) == h::MAGIC::value);
    CHECK(b[0] == 'C');
    CHECK(b[3] == 'T');
    CHECK(h::VERSION::read(b) == h::VERSION::value);
    CHECK(h::HEADER_BYTES::read(b) == 192);
    CHECK(h::WIDTH::read(b) == 4);
    CHECK(h::HEIGHT::read(b) == 2);
    CHECK(h::K::read(b) == 2);
    CHECK(h::CAMERA_COUNT::read(b) == 2);
    CHECK(h::BLEND::read(b) == 2);
    CHECK(h::GRID_TYPE::read(b) == 2);
    CHECK(h::ENTRY_BYTES::read(b) == 4 * 2 * 2 * 8);
    CHECK(h::CALIBRATION_HASH::read(b) == 0x0123456789abcdefull);
    CHECK(h::SIGMA_D::read(b) == std::uint32_t(2.5 * 65536));
    CHECK(h::SIGMA_R::read(b) == 16384);
    CHECK(h::CONFIDENCE::read(b) == 32768);
    CHECK(h::GRID::read(b, 0) == l.grid.lonMin);
    CHECK(h::GRID::read(b, 7) == l.grid.hfov);
    CHECK(std::string(reinterpret_cast<const char*>(b.data() + c::ID::at(1))) == "right");
    CHECK(c::WIDTH::read(b, 1) == 320);
    CHECK(c::HEIGHT::read(b, 0) == 480);
    CHECK(c::PIXELS::read(b, 0) == 3);
    CHECK(b.size() == 192 + 128);
}
