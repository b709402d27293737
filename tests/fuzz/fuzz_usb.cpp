// USB control protocol (firmware/usb/PROTOCOL.md): the head's side (camhead::usb::DeviceService
// with a DfuTarget, on the emulated register files of the panohead design) fed a sequence of
// control transfers, bulk DFU blocks and link changes; and the host's decoders of what a head
// sends back.
//
// Input: records [op][length LE16][length bytes]. op & 3: 0 a COMMAND control OUT then
// the REPLY control IN, 1 a bulk OUT block, 2 link down (op & 4: up), 3 the bytes through
// every decoder. With op & 4 on a COMMAND or block, the bytes are framed with a right CRC
// (COMMAND: selector, sequence, payload; block: block number LE32, data), so the fuzzer
// reaches what lies behind the CRC check.
#include "fuzz_common.hpp"

#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/update/signing_key.hpp"
#include "camhead/usb/device_service.hpp"
#include "camhead/usb/dfu_target.hpp"
#include "camhead/usb/protocol.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

using namespace camhead;
using namespace camhead::usb;

namespace {

const regs::Design& design()
{
    static const regs::Design* d = regs::findDesign("panohead");
    if (!d)
        std::abort();
    return *d;
}

// A slot store root nobody else uses; nothing is installed into it unless a bundle
// signed by this run's key arrives, which the fuzzer cannot make.
const std::filesystem::path& root()
{
    static const std::filesystem::path r = [] {
        char templ[] = "/tmp/camhead-fuzz-usb-XXXXXX";
        if (!mkdtemp(templ))
            std::abort();
        return std::filesystem::path(templ);
    }();
    return r;
}

const update::VerifyKey& verifyKey()
{
    static const update::VerifyKey k = [] {
        auto s = update::SigningKey::generate();
        if (!s)
            std::abort();
        auto v = update::VerifyKey::fromRaw(s->publicKey());
        if (!v)
            std::abort();
        return std::move(*v);
    }();
    return k;
}

// The PL at reset, as tests/usb/usb_fixture.hpp models it: one register file per instance.
struct Registers {
    std::map<std::string, std::unique_ptr<hal::emu::RegisterFileModel>> models;
    std::map<std::string, std::unique_ptr<hal::emu::EmuMmioWindow>> windows;

    Registers()
    {
        for (const auto& instance : design().instances) {
            const std::string name(instance.name);
            auto model = std::make_unique<hal::emu::RegisterFileModel>(name, *instance.ip);
            windows[name] = std::make_unique<hal::emu::EmuMmioWindow>(name, instance.size, instance.base, *model);
            models[name] = std::move(model);
        }
        if (!models.at("sysid")->hwSet("DESIGN_ID", design().id) || !models.at("sysid")->hwSet("VERSION", design().version))
            std::abort();
    }
    Result<hal::MmioWindow*> window(const std::string& name)
    {
        auto it = windows.find(name);
        if (it == windows.end())
            return fail(Errc::not_found, "no window " + name);
        return it->second.get();
    }
};

void decodeAll(std::span<const std::uint8_t> b)
{
    (void)decodeRequest(b);
    (void)decodeReply(b);
    (void)decodeBlock(b);
    (void)decodeRegisterReply(b);
    (void)decodeDfuStatus(b);
    (void)toText(b);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    Registers head;
    DfuTarget dfu(DfuConfig{.root = root(),
                            .key = verifyKey(),
                            .board = "emu-ring8",
                            .allowDowngrade = false,
                            .bootLimit = 3,
                            .freeBytes = 64u << 20,
                            .maxImageBytes = 1u << 20});
    DeviceService service(
        design(), [&head](const std::string& name) { return head.window(name); },
        DeviceIdentity{"emu-ring8", "1.0.0", "FUZZ0001"}, &dfu);

    std::size_t at = 0;
    while (at + 3 <= size) {
        const std::uint8_t op = data[at];
        const std::size_t length = std::min<std::size_t>(data[at + 1] | (std::size_t(data[at + 2]) << 8), size - at - 3);
        const std::span<const std::uint8_t> chunk(data + at + 3, length);
        at += 3 + length;
        const bool framed = (op & 4) != 0;
        switch (op & 3) {
        case 0: {
            Bytes frame(chunk.begin(), chunk.end());
            if (framed && chunk.size() >= 2) {
                RequestFrame request;
                request.selector = chunk[0];
                request.sequence = chunk[1];
                request.payload.assign(chunk.begin() + 2, chunk.begin() + 2 + std::min(chunk.size() - 2, maxPayloadSize));
                frame = encodeRequest(request);
            }
            const Setup out{requestTypeOut, static_cast<std::uint8_t>(Request::command), 0, 0,
                            static_cast<std::uint16_t>(std::min<std::size_t>(frame.size(), 0xffff))};
            (void)service.controlOut(out, frame);
            const Setup in{requestTypeIn, static_cast<std::uint8_t>(Request::reply), 0, 0,
                           static_cast<std::uint16_t>(maxFrameSize)};
            auto reply = service.controlIn(in);
            // Whatever the head answers, the host can decode.
            if (reply && !decodeReply(*reply))
                std::abort();
            break;
        }
        case 1: {
            if (framed && chunk.size() >= 4) {
                const std::uint32_t block = getLe32(chunk, 0);
                const auto body = chunk.subspan(4, std::min(chunk.size() - 4, maxBlockSize));
                service.bulkOut(encodeBlock(block, body));
            } else {
                service.bulkOut(chunk);
            }
            break;
        }
        case 2:
            service.link(framed);
            break;
        default:
            decodeAll(chunk);
            break;
        }
    }
    return 0;
}
