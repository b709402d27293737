// The generated register maps against their JSON sources, re-read at test time.
#include "camhead/regs/panohead.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

using namespace camhead;
using nlohmann::json;

namespace {

const std::filesystem::path designDir = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "fpga-bitstreams/panohead";

json readJson(const std::filesystem::path& path)
{
    std::ifstream in(path);
    REQUIRE(in.good());
    return json::parse(in);
}

const json& designSource()
{
    static const json design = readJson(designDir / "design.json");
    return design;
}

// Every ip/<name>.json of the design, keyed by IP name.
const std::map<std::string, json>& ipSources()
{
    static const std::map<std::string, json> ips = [] {
        std::map<std::string, json> result;
        for (const auto& entry : std::filesystem::directory_iterator(designDir / "ip"))
            if (entry.path().extension() == ".json")
                result[entry.path().stem().string()] = readJson(entry.path());
        return result;
    }();
    return ips;
}

// A number of the sources: a JSON integer or a "0x..." string.
std::uint64_t number(const json& value)
{
    if (value.is_string())
        return std::stoull(value.get<std::string>(), nullptr, 16);
    return value.get<std::uint64_t>();
}

std::uint32_t number32(const json& value)
{
    std::uint64_t n = number(value);
    REQUIRE(n <= 0xffffffffu);
    return static_cast<std::uint32_t>(n);
}

std::uint32_t versionWord(const std::string& text)
{
    unsigned maj = 0, min = 0, patch = 0;
    REQUIRE(std::sscanf(text.c_str(), "%u.%u.%u", &maj, &min, &patch) == 3);
    return maj << 16 | min << 8 | patch;
}

std::uint32_t capabilityOf(const std::string& name)
{
    const json& caps = designSource().at("capabilities");
    REQUIRE(caps.contains(name));
    return caps.at(name).is_boolean() ? (caps.at(name).get<bool>() ? 1u : 0u) : number32(caps.at(name));
}

// Resolves the @references of a reset value as the generator documents them.
std::uint32_t resolveReset(const json& value)
{
    if (!value.is_string() || value.get<std::string>().rfind('@', 0) != 0)
        return number32(value);
    const std::string ref = value.get<std::string>();
    if (ref == "@design.id")
        return number32(designSource().at("id"));
    if (ref == "@design.version")
        return versionWord(designSource().at("version").get<std::string>());
    const std::string capPrefix = "@capabilities.";
    REQUIRE(ref.rfind(capPrefix, 0) == 0);
    return capabilityOf(ref.substr(capPrefix.size()));
}

std::uint32_t fieldMask(const json& field)
{
    unsigned width = field.at("width").get<unsigned>();
    std::uint32_t low = width >= 32 ? 0xffffffffu : (1u << width) - 1u;
    return low << field.at("lsb").get<unsigned>();
}

std::uint32_t registerReset(const json& reg)
{
    const json& reset = reg.at("reset");
    if (reset != "@fields")
        return resolveReset(reset);
    std::uint32_t value = 0;
    for (const json& field : reg.at("fields"))
        if (field.contains("reset"))
            value |= (resolveReset(field.at("reset")) << field.at("lsb").get<unsigned>()) & fieldMask(field);
    return value;
}

const json& registerSource(const std::string& ip, const std::string& name)
{
    for (const json& reg : ipSources().at(ip).at("registers"))
        if (reg.at("name") == name)
            return reg;
    FAIL("no register " << name << " in ip/" << ip << ".json");
    throw std::logic_error("unreachable");
}

const json& fieldSource(const std::string& ip, const std::string& reg, const std::string& name)
{
    for (const json& field : registerSource(ip, reg).at("fields"))
        if (field.at("name") == name)
            return field;
    FAIL("no field " << reg << "." << name << " in ip/" << ip << ".json");
    throw std::logic_error("unreachable");
}

const regs::Design& panohead()
{
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design != nullptr);
    return *design;
}

} // namespace

TEST_CASE("the design table carries the name, id, version and description of design.json", "[regs][source]")
{
    const json& src = designSource();
    const regs::Design& design = panohead();
    CHECK(design.name == src.at("name").get<std::string>());
    CHECK(design.id == number32(src.at("id")));
    CHECK(design.version == versionWord(src.at("version").get<std::string>()));
    CHECK(design.description == src.at("description").get<std::string>());
    CHECK(regs::panohead::designId == design.id);
    CHECK(regs::panohead::version == design.version);
    CHECK(regs::panohead::versionString == src.at("version").get<std::string>());
}

TEST_CASE("every capability of design.json is in the table with its value and nothing else is", "[regs][source]")
{
    const json& caps = designSource().at("capabilities");
    const regs::Design& design = panohead();
    REQUIRE(design.capabilities.size() == caps.size());
    for (const auto& [name, value] : caps.items()) {
        INFO("capability " << name);
        REQUIRE(design.capability(name).has_value());
        CHECK(*design.capability(name) == capabilityOf(name));
    }
    CHECK(regs::panohead::capability::cameras == capabilityOf("cameras"));
    CHECK(regs::panohead::capability::max_contributions == capabilityOf("max_contributions"));
}

TEST_CASE("every instance of design.json is in the table with its ip, base, size and irq", "[regs][source]")
{
    const json& instances = designSource().at("instances");
    const regs::Design& design = panohead();
    REQUIRE(design.instances.size() == instances.size());
    REQUIRE(regs::panohead::allInstances.size() == instances.size());
    for (std::size_t i = 0; i < instances.size(); ++i) {
        const json& src = instances[i];
        const std::string name = src.at("name").get<std::string>();
        INFO("instance " << name);
        const regs::Instance* inst = design.findInstance(name);
        REQUIRE(inst != nullptr);
        REQUIRE(inst->ip != nullptr);
        CHECK(inst->ip->name == src.at("ip").get<std::string>());
        CHECK(inst->base == number(src.at("base")));
        CHECK(inst->size == number32(src.at("size")));
        CHECK(inst->irq == (src.at("irq").is_null() ? -1 : src.at("irq").get<int>()));
        const regs::InstanceDef& typed = regs::panohead::allInstances[i];
        CHECK(typed.name == name);
        CHECK(typed.base == inst->base);
        CHECK(typed.size == inst->size);
        CHECK(typed.irq == inst->irq);
    }
}

TEST_CASE("every IP source file is an IP core of the table with its window size", "[regs][source]")
{
    const regs::Design& design = panohead();
    CHECK(design.ipCores.size() == ipSources().size());
    for (const auto& [name, src] : ipSources()) {
        INFO("ip " << name);
        const regs::IpCore* ip = design.findIpCore(name);
        REQUIRE(ip != nullptr);
        CHECK(ip->windowSize == number32(src.at("window_size")));
        CHECK(ip->description == src.at("description").get<std::string>());
    }
}

TEST_CASE("every register of the sources is in the table with its offset, access, reset and description",
          "[regs][source]")
{
    const regs::Design& design = panohead();
    for (const auto& [ipName, src] : ipSources()) {
        const regs::IpCore* ip = design.findIpCore(ipName);
        REQUIRE(ip != nullptr);
        std::size_t expanded = 0;
        for (const json& reg : src.at("registers")) {
            const std::string name = reg.at("name").get<std::string>();
            const bool isArray = reg.contains("count");
            const std::uint32_t count = isArray ? number32(reg.at("count")) : 1;
            const std::uint32_t stride = isArray ? number32(reg.at("stride")) : 0;
            for (std::uint32_t i = 0; i < count; ++i) {
                const std::string element = isArray ? name + std::to_string(i) : name;
                INFO(ipName << "." << element);
                const regs::Register* entry = ip->findRegister(element);
                REQUIRE(entry != nullptr);
                CHECK(entry->offset == number32(reg.at("offset")) + i * stride);
                CHECK(regs::accessName(entry->access) == reg.at("access").get<std::string>());
                CHECK(entry->reset == registerReset(reg));
                CHECK(entry->description == reg.at("description").get<std::string>());
                CHECK(entry->fields.size() == (reg.contains("fields") ? reg.at("fields").size() : 0u));
                ++expanded;
            }
        }
        INFO("ip " << ipName);
        CHECK(ip->registers.size() == expanded);
    }
}

TEST_CASE("every field of the sources matches the table: bits, mask, access, description and enums",
          "[regs][source]")
{
    const regs::Design& design = panohead();
    for (const auto& [ipName, src] : ipSources()) {
        const regs::IpCore* ip = design.findIpCore(ipName);
        REQUIRE(ip != nullptr);
        for (const json& reg : src.at("registers")) {
            if (!reg.contains("fields"))
                continue;
            const std::string regName = reg.at("name").get<std::string>();
            const regs::Register* entry = ip->findRegister(reg.contains("count") ? regName + "0" : regName);
            REQUIRE(entry != nullptr);
            for (const json& field : reg.at("fields")) {
                const std::string fieldName = field.at("name").get<std::string>();
                INFO(ipName << "." << regName << "." << fieldName);
                const regs::Field* f = entry->findField(fieldName);
                REQUIRE(f != nullptr);
                CHECK(f->lsb == field.at("lsb").get<unsigned>());
                CHECK(f->width == field.at("width").get<unsigned>());
                CHECK(f->mask() == fieldMask(field));
                CHECK(f->description == field.at("description").get<std::string>());
                const std::string access = field.value("access", reg.at("access").get<std::string>());
                CHECK(regs::accessName(f->access) == access);
                if (field.contains("reset"))
                    CHECK(f->extract(entry->reset) == resolveReset(field.at("reset")));
                const json enums = field.value("enum", json::array());
                REQUIRE(f->enums.size() == enums.size());
                for (const json& e : enums) {
                    INFO("enum " << e.at("name").get<std::string>());
                    const regs::EnumValue* value = f->findEnum(e.at("name").get<std::string>());
                    REQUIRE(value != nullptr);
                    CHECK(value->value == number32(e.at("value")));
                    CHECK(value->description == e.at("description").get<std::string>());
                }
            }
        }
    }
}

TEST_CASE("the typed constants of the generated headers equal the sources", "[regs][source][typed]")
{
    namespace camrx = regs::panohead::camrx;
    namespace stitcher = regs::panohead::stitcher;
    namespace sysid = regs::panohead::sysid;

    CHECK(camrx::windowSize == number32(ipSources().at("camrx").at("window_size")));
    CHECK(camrx::CTRL::offset == number32(registerSource("camrx", "CTRL").at("offset")));
    CHECK(camrx::CTRL::access == regs::Access::rw);
    CHECK(camrx::CTRL::ENABLE::mask == fieldMask(fieldSource("camrx", "CTRL", "ENABLE")));
    CHECK(camrx::CTRL::SOFT_RESET::access == regs::Access::wo);
    CHECK(camrx::CTRL::TEST_PATTERN::mask == fieldMask(fieldSource("camrx", "CTRL", "TEST_PATTERN")));
    CHECK(camrx::CTRL::TEST_PATTERN::shift == fieldSource("camrx", "CTRL", "TEST_PATTERN").at("lsb").get<unsigned>());
    CHECK(camrx::PIXEL_FORMAT::FORMAT::RAW12 ==
          number32(fieldSource("camrx", "PIXEL_FORMAT", "FORMAT").at("enum")[2].at("value")));
    CHECK(camrx::ERR_FLAGS::access == regs::Access::w1c);
    CHECK(camrx::ERR_FLAGS::OVERFLOW::access == regs::Access::w1c);
    CHECK(camrx::STAT_CLIP_THRESH::reset == registerReset(registerSource("camrx", "STAT_CLIP_THRESH")));

    const json& hist = registerSource("camrx", "HIST");
    CHECK(camrx::HIST_BASE == number32(hist.at("offset")));
    CHECK(camrx::HIST_COUNT == number32(hist.at("count")));
    CHECK(camrx::HIST_STRIDE == number32(hist.at("stride")));
    CHECK(camrx::HIST::offset(63) == camrx::HIST_BASE + 63 * camrx::HIST_STRIDE);
    CHECK(camrx::HIST_COUNT == regs::panohead::capability::hist_bins);
    CHECK(camrx::RING_ADDR_COUNT == regs::panohead::capability::ring_slots);

    const json& camBase = registerSource("stitcher", "CAM_BASE");
    CHECK(stitcher::CAM_BASE::offset(7) == number32(camBase.at("offset")) + 7 * number32(camBase.at("stride")));
    CHECK(stitcher::CAM_BASE_COUNT == regs::panohead::capability::cameras);
    CHECK(stitcher::CTRL::BLEND::GAUSSIAN == 2);

    CHECK(sysid::MAGIC::reset == number32(registerSource("sysid", "MAGIC").at("reset")));
    CHECK(sysid::DESIGN_ID::reset == regs::panohead::designId);
    CHECK(sysid::VERSION::reset == regs::panohead::version);
    CHECK(sysid::CAPS::CAMERAS::get(sysid::CAPS::reset) == capabilityOf("cameras"));
    CHECK(sysid::CAPS::MAX_K::get(sysid::CAPS::reset) == capabilityOf("max_contributions"));
    CHECK(sysid::CAPS::LUT_FORMAT::get(sysid::CAPS::reset) == capabilityOf("lut_format_version"));
    CHECK(sysid::CAPS::FRAMEBUFFERS::get(sysid::CAPS::reset) == capabilityOf("framebuffers"));
    CHECK(regs::panohead::scanout::UNDERRUN_COUNT::access == regs::Access::rc);
    CHECK(regs::panohead::sysmon::TEMP_UPPER::reset ==
          number32(registerSource("sysmon", "TEMP_UPPER").at("reset")));
}

TEST_CASE("the typed instance constants equal the address map of design.json", "[regs][source][typed]")
{
    namespace manifest = regs::panohead;
    std::map<std::string, const json*> byName;
    for (const json& inst : designSource().at("instances"))
        byName[inst.at("name").get<std::string>()] = &inst;
    CHECK(manifest::instance::sysid.base == number(byName.at("sysid")->at("base")));
    CHECK(manifest::instance::stitcher.irq == byName.at("stitcher")->at("irq").get<int>());
    REQUIRE(manifest::instancesOf::camrx.size() == 8);
    for (std::size_t i = 0; i < manifest::instancesOf::camrx.size(); ++i) {
        const std::string name = "camrx" + std::to_string(i);
        INFO(name);
        CHECK(manifest::instancesOf::camrx[i].name == name);
        CHECK(manifest::instancesOf::camrx[i].base == number(byName.at(name)->at("base")));
        CHECK(manifest::instancesOf::camrx[i].size == number32(byName.at(name)->at("size")));
    }
}

TEST_CASE("the identity block reads CAMH, the design id and version at fixed offsets", "[regs][source]")
{
    namespace sysid = regs::panohead::sysid;
    CHECK(sysid::MAGIC::offset == 0x000);
    CHECK(sysid::DESIGN_ID::offset == 0x004);
    CHECK(sysid::VERSION::offset == 0x008);
    CHECK(sysid::CAPS::offset == 0x010);
    const std::uint32_t magic = sysid::MAGIC::reset;
    const std::string ascii{static_cast<char>(magic >> 24), static_cast<char>(magic >> 16),
                            static_cast<char>(magic >> 8), static_cast<char>(magic)};
    CHECK(ascii == "CAMH");
    CHECK(regs::panohead::instance::sysid.base == 0x43C00000u);
}
