// camheadd's log events and its millisecond helper.
#pragma once

#include "camhead/hal/clock.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

namespace camhead::app {

inline double millis(hal::Nanos t) { return static_cast<double>(t.count()) / 1e6; }

// Log events: "camheadd: ..." text on the report stream (warnings and
// errors on stderr), or JSON lines on stderr with --log-json.
class Log {
public:
    Log(bool json, FILE* text) : json_(json), text_(text) {}
    void setClock(hal::Clock* clock) { clock_ = clock; }
    void info(const std::string& event, const std::string& message) { emit("info", event, message); }
    void warn(const std::string& event, const std::string& message) { emit("warning", event, message); }
    void error(const std::string& event, const std::string& message)
    {
        if (firstError_.empty())
            firstError_ = event + ": " + message;
        emit("error", event, message);
    }
    bool json() const { return json_; }
    // The run's first error ("frame: frame 3: ..."), "" when there was none.
    const std::string& firstError() const { return firstError_; }

private:
    using Json = nlohmann::json;
    void emit(const char* level, const std::string& event, const std::string& message)
    {
        if (json_) {
            Json line{{"level", level}, {"event", event}, {"msg", message},
                      {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count()}};
            if (clock_)
                line["clock_ms"] = millis(clock_->now());
            std::fprintf(stderr, "%s\n", line.dump(-1, ' ', false, Json::error_handler_t::replace).c_str());
        } else if (std::strcmp(level, "info") == 0) {
            std::fprintf(text_, "camheadd: %s\n", message.c_str());
            std::fflush(text_); // a log line, not a buffer: journald and pipes see it at once
        } else {
            std::fflush(text_);
            std::fprintf(stderr, "camheadd: %s: %s\n", level, message.c_str());
        }
    }
    bool json_;
    FILE* text_;
    hal::Clock* clock_ = nullptr;
    std::string firstError_;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

} // namespace camhead::app
