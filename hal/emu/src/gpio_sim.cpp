// GPIO simulator and the lines it hands out.
#include "camhead/hal/emu/gpio_sim.hpp"

namespace camhead::hal::emu {

// A requested line; converts logical values through active-low.
class EmuGpioLine final : public GpioLine {
public:
    EmuGpioLine(GpioSim& sim, std::string chip, std::string line, GpioDirection direction,
                bool activeLow)
        : GpioLine(line, direction, activeLow), sim_(sim), chip_(std::move(chip)),
          line_(std::move(line))
    {
    }
    ~EmuGpioLine() override { sim_.release(chip_, line_); }

private:
    Result<int> doGet() override
    {
        auto level = sim_.level(chip_, line_);
        if (!level)
            return level;
        return activeLow() ? 1 - *level : *level;
    }
    Status doSet(int value) override
    {
        auto line = sim_.find(chip_, line_);
        if (!line)
            return fail(line.error());
        sim_.setLevel(**line, activeLow() ? 1 - value : value);
        return ok();
    }

    GpioSim& sim_;
    std::string chip_;
    std::string line_;
};

Status GpioSim::addLine(const std::string& chip, const std::string& line, int initialLevel)
{
    auto& lines = chips_[chip];
    if (lines.count(line))
        return fail(Errc::busy, "gpio: " + chip + " already has a line named " + line);
    lines[line].level = initialLevel ? 1 : 0;
    return ok();
}

Result<GpioSim::Line*> GpioSim::find(const std::string& chip, const std::string& line)
{
    if (!chip.empty()) {
        auto c = chips_.find(chip);
        if (c == chips_.end())
            return fail(Errc::not_found, "gpio: no chip " + chip);
        auto l = c->second.find(line);
        if (l == c->second.end())
            return fail(Errc::not_found, "gpio: " + chip + " has no line named " + line);
        return &l->second;
    }
    for (auto& [name, lines] : chips_)
        if (auto l = lines.find(line); l != lines.end())
            return &l->second;
    return fail(Errc::not_found, "gpio: no line named " + line + " on any chip");
}

Status GpioSim::listen(const std::string& chip, const std::string& line, Listener listener)
{
    auto l = find(chip, line);
    if (!l)
        return fail(l.error());
    (*l)->listeners.push_back(std::move(listener));
    return ok();
}

Result<int> GpioSim::level(const std::string& chip, const std::string& line) const
{
    auto l = const_cast<GpioSim*>(this)->find(chip, line);
    if (!l)
        return fail(l.error());
    return (*l)->level;
}

Status GpioSim::drive(const std::string& chip, const std::string& line, int level)
{
    auto l = find(chip, line);
    if (!l)
        return fail(l.error());
    if ((*l)->requested)
        return fail(Errc::busy, "gpio: " + line + " is an output of " + (*l)->consumer);
    setLevel(**l, level ? 1 : 0);
    return ok();
}

void GpioSim::setLevel(Line& line, int level)
{
    if (line.level == level)
        return;
    line.level = level;
    for (auto& listener : line.listeners)
        listener(level);
}

void GpioSim::release(const std::string& chip, const std::string& line)
{
    if (auto l = find(chip, line); l)
        (*l)->requested = false;
}

std::vector<GpioSim::LineInfo> GpioSim::lines() const
{
    std::vector<LineInfo> out;
    for (const auto& [chip, lines] : chips_)
        for (const auto& [name, line] : lines)
            out.push_back({chip, name, line.level, line.requested, line.consumer});
    return out;
}

Result<std::unique_ptr<GpioLine>> GpioSim::request(const GpioRequest& request)
{
    auto l = find(request.chip, request.line);
    if (!l)
        return fail(l.error());
    Line& line = **l;
    if (line.requested)
        return fail(Errc::busy, "gpio: " + request.line + " is already requested by " +
                                    line.consumer);
    // Resolve the chip name when the request searched every chip.
    std::string chip = request.chip;
    if (chip.empty())
        for (const auto& [name, lines] : chips_)
            if (lines.count(request.line)) {
                chip = name;
                break;
            }
    line.requested = true;
    line.consumer = request.consumer;
    if (request.direction == GpioDirection::output) {
        const int logical = request.initialValue ? 1 : 0;
        setLevel(line, request.activeLow ? 1 - logical : logical);
    }
    return std::unique_ptr<GpioLine>(std::make_unique<EmuGpioLine>(
        *this, chip, request.line, request.direction, request.activeLow));
}

} // namespace camhead::hal::emu
