// LUT file (fpga-bitstreams/panohead/lut-format.md): camhead::lut::parseLut (v1) and
// parseMeshLut (v2, the mesh) on the input as it is; then, so that the fuzzer gets past the
// CRCs to the v2 directory, records and nodes, the input with its v2 CRCs rewritten; on a v2
// file that parses, the datapath's decoder.
#include "fuzz_common.hpp"

#include "camhead/base/crc32.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/lut_mesh.hpp"

#include <vector>

namespace {

void decodeSmall(std::span<const std::uint8_t> input)
{
    if (auto mesh = camhead::lut::parseMeshLut(input, "fuzz.lut");
        mesh && std::size_t(mesh->grid.width) * std::size_t(mesh->grid.height) <= (std::size_t(1) << 16))
        (void)camhead::lut::decodeMeshLut(*mesh); // a panorama of at most 64 Ki pixels: bounded memory
}

void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        b[at + std::size_t(i)] = std::uint8_t(v >> (8 * i));
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const auto input = camhead::fuzz::bytes(data, size);
    (void)camhead::lut::parseLut(input, "fuzz.lut");
    decodeSmall(input);
    if (camhead::lut::lutFileVersion(input) != 2 || size < 128)
        return 0;
    std::vector<std::uint8_t> sealed(input.begin(), input.end());
    const std::size_t header = std::size_t(sealed[6]) | std::size_t(sealed[7]) << 8;
    if (header < 128 || header > size)
        return 0;
    const std::span<const std::uint8_t> all(sealed);
    put32(sealed, 28, camhead::crc32(all.subspan(header)));
    put32(sealed, 124, camhead::crc32(all.subspan(128, header - 128), camhead::crc32(all.subspan(0, 124))));
    decodeSmall(sealed);
    return 0;
}
