// The emulated head's register files (every panohead instance) served over the emulated USB link.
#pragma once

#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/usb/device_service.hpp"
#include "camhead/usb/emu_transport.hpp"
#include "camhead/usb/host_client.hpp"

#include <catch2/catch.hpp>

#include <map>
#include <memory>

namespace camhead::test {

// The PL as the emulated head models it at reset: one register file per design instance,
// sysid reporting the design's identity.
class EmuRegisters {
public:
    explicit EmuRegisters(const regs::Design& design) : design_(design)
    {
        for (const auto& instance : design.instances) {
            const std::string name(instance.name);
            auto model = std::make_unique<hal::emu::RegisterFileModel>(name, *instance.ip);
            windows_[name] = std::make_unique<hal::emu::EmuMmioWindow>(name, instance.size, instance.base, *model);
            models_[name] = std::move(model);
        }
        REQUIRE(model("sysid")->hwSet("DESIGN_ID", design.id));
        REQUIRE(model("sysid")->hwSet("VERSION", design.version));
    }

    const regs::Design& design() const { return design_; }
    hal::emu::RegisterFileModel* model(const std::string& name) { return models_.at(name).get(); }
    Result<hal::MmioWindow*> window(const std::string& name)
    {
        auto it = windows_.find(name);
        if (it == windows_.end())
            return fail(Errc::not_found, "no window " + name);
        return it->second.get();
    }

private:
    const regs::Design& design_;
    std::map<std::string, std::unique_ptr<hal::emu::RegisterFileModel>> models_;
    std::map<std::string, std::unique_ptr<hal::emu::EmuMmioWindow>> windows_;
};

struct UsbRig {
    std::unique_ptr<EmuRegisters> head;
    std::unique_ptr<usb::DeviceService> service;
    std::unique_ptr<usb::EmuTransport> link;
    std::unique_ptr<usb::HostClient> client;

    explicit UsbRig(usb::DfuTarget* dfu = nullptr)
    {
        const regs::Design* design = regs::findDesign("panohead");
        REQUIRE(design);
        head = std::make_unique<EmuRegisters>(*design);
        auto* h = head.get();
        service = std::make_unique<usb::DeviceService>(
            *design, [h](const std::string& name) { return h->window(name); },
            usb::DeviceIdentity{"emu-ring8", "1.0.0", "EMU0001"}, dfu);
        link = std::make_unique<usb::EmuTransport>(*service);
        client = std::make_unique<usb::HostClient>(*link);
    }
};

} // namespace camhead::test
