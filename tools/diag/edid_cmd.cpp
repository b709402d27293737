// edid FILE|--live: decode a monitor's EDID with camhead_edid (from a file, or over DDC through the ADV7511).
#include "diag.hpp"

#include "camhead/drivers/adv7511.hpp"
#include "camhead/output/edid.hpp"

#include <cstdio>

namespace camhead::diag {

using nlohmann::json;

namespace {

// The board's transmitter reads the EDID of the monitor on its HDMI port.
Result<std::vector<std::uint8_t>> liveEdid(Session& session)
{
    const auto& board = session.board();
    if (!board.hdmi)
        return fail(Errc::not_found, "board " + board.name + " has no \"hdmi\" section (no transmitter)");
    const auto& hdmi = *board.hdmi;
    if (hdmi.transmitter != "adv7511")
        return fail(Errc::unsupported, "board " + board.name + ": transmitter " + hdmi.transmitter +
                                           " has no driver in camhead-diag");
    auto bus = session.platform().i2c(hdmi.bus);
    if (!bus)
        return fail(bus.error());
    drivers::Adv7511Wiring wiring;
    wiring.bus = *bus;
    wiring.address = hdmi.address;
    wiring.edidAddress = hdmi.edidAddress;
    if (!hdmi.hpdGpio.empty()) {
        auto line = session.gpioLine(hdmi.hpdGpio, hal::GpioDirection::input, 0);
        if (!line)
            return fail(line.error());
        wiring.hotPlug = *line;
    }
    drivers::Adv7511 transmitter(wiring, session.platform().clock());
    if (auto id = transmitter.identify(); !id)
        return fail(id.error());
    if (auto s = transmitter.powerUp(); !s)
        return fail(s.error());
    return transmitter.readEdid();
}

json timingJson(const output::VideoTiming& t)
{
    return {{"width", t.width()}, {"height", t.height()}, {"refresh_hz", t.refreshHz()},
            {"pixel_clock_khz", t.pixelClockKhz}, {"interlaced", t.interlaced},
            {"describe", t.describe()}};
}

const char* sourceName(output::TimingSource source)
{
    switch (source) {
    case output::TimingSource::dmt: return "DMT";
    case output::TimingSource::cta_vic: return "VIC";
    case output::TimingSource::hdmi_vic: return "HDMI VIC";
    case output::TimingSource::detailed: return "DTD";
    case output::TimingSource::formula: return "formula";
    }
    return "?";
}

} // namespace

namespace {

int printEdid(bool asJson, const output::Edid& edid, const std::string& source)
{
    const auto preferred = edid.preferred();
    const auto modes = edid.modes();
    if (asJson) {
        json list = json::array();
        for (const auto& mode : modes) {
            json entry = timingJson(mode.timing);
            entry["source"] = sourceName(mode.source);
            entry["code"] = mode.code;
            entry["native"] = mode.native;
            list.push_back(entry);
        }
        printJson({{"source", source}, {"version", std::to_string(edid.version) + "." + std::to_string(edid.revision)},
                   {"manufacturer", edid.manufacturer}, {"product", edid.productCode},
                   {"serial", edid.serialNumber}, {"serial_string", edid.serialString},
                   {"name", edid.monitorName}, {"year", edid.yearOfManufacture},
                   {"week", edid.weekOfManufacture}, {"hdmi", edid.isHdmi()},
                   {"preferred", preferred ? timingJson(*preferred) : json()}, {"modes", list},
                   {"notes", edid.notes}});
        return exitOk;
    }
    std::printf("%s: EDID %d.%d, %s\n", source.c_str(), edid.version, edid.revision,
                edid.isHdmi() ? "HDMI" : (edid.digital ? "digital" : "analog"));
    std::printf("  manufacturer %s, product %s, serial %u%s%s\n", edid.manufacturer.c_str(),
                hex(edid.productCode, 4).c_str(), edid.serialNumber,
                edid.serialString.empty() ? "" : (" (" + edid.serialString + ")").c_str(),
                edid.monitorName.empty() ? "" : (", name \"" + edid.monitorName + "\"").c_str());
    std::printf("  made week %d of %d\n", edid.weekOfManufacture, edid.yearOfManufacture);
    if (preferred)
        std::printf("  preferred %dx%d@%.2f Hz, pixel clock %.3f MHz\n", preferred->width(), preferred->height(),
                    preferred->refreshHz(), preferred->pixelClockKhz / 1000.0);
    std::printf("  modes (%zu):\n", modes.size());
    for (const auto& mode : modes)
        std::printf("    %-8s %-4d %s%s\n", sourceName(mode.source), mode.code, mode.timing.describe().c_str(),
                    mode.native ? " native" : "");
    for (const auto& note : edid.notes)
        std::printf("  note: %s\n", note.c_str());
    return exitOk;
}

} // namespace

int cmdEdidFile(const GlobalOptions& options, const Args& args)
{
    if (args.has("--live") || args.positional.size() != 1)
        return usageError("edid", "without --board it takes one FILE");
    auto edid = output::readEdidFile(args.positional[0]);
    if (!edid)
        return failWith(edid.error()); // readEdidFile names the file
    return printEdid(options.json, *edid, args.positional[0]);
}

int cmdEdid(Session& session, const Args& args)
{
    const bool live = args.has("--live");
    if (!live)
        return cmdEdidFile(session.options(), args);
    if (!args.positional.empty())
        return usageError("edid", "takes FILE or --live, not both");
    if (session.attached())
        return usageError("edid", "--live needs --board (the daemon owns the transmitter)");
    auto bytes = liveEdid(session);
    if (!bytes)
        return failWith(bytes.error());
    const std::string source = "live EDID from " + session.board().hdmi->bus + "@" +
                               hex(session.board().hdmi->address, 2);
    auto edid = output::parseEdid(*bytes);
    if (!edid)
        return failWith(Error(edid.error()).context(source));
    return printEdid(session.options().json, *edid, source);
}

} // namespace camhead::diag
