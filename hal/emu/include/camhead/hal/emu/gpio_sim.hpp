// A GPIO simulator: named lines with physical levels that models listen to.
#pragma once

#include "camhead/hal/gpio.hpp"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace camhead::hal::emu {

// Lines are identified by (chip, line name) like gpio-line-names in a device
// tree. Levels are physical (0 = low); active-low is the requester's view.
class GpioSim : public GpioProvider {
public:
    using Listener = std::function<void(int level)>;

    // Refused when the chip already has a line of that name.
    Status addLine(const std::string& chip, const std::string& line, int initialLevel = 0);
    // A model reacts to level changes of a line (called on every change).
    Status listen(const std::string& chip, const std::string& line, Listener listener);

    Result<int> level(const std::string& chip, const std::string& line) const;
    // Drive an input line from the outside (a button, a hot-plug pin).
    Status drive(const std::string& chip, const std::string& line, int level);

    struct LineInfo {
        std::string chip;
        std::string line;
        int level;
        bool requested;
        std::string consumer;
    };
    std::vector<LineInfo> lines() const;

    Result<std::unique_ptr<GpioLine>> request(const GpioRequest& request) override;

private:
    friend class EmuGpioLine;
    struct Line {
        int level = 0;
        bool requested = false;
        std::string consumer;
        std::vector<Listener> listeners;
    };
    Result<Line*> find(const std::string& chip, const std::string& line);
    void setLevel(Line& line, int level);
    void release(const std::string& chip, const std::string& line);

    // chip -> line name -> state
    std::map<std::string, std::map<std::string, Line>> chips_;
};

} // namespace camhead::hal::emu
