// The streamer's LUT: built for the cameras that are up (or taken from the LUT cache when
// a file there is exactly the LUT asked for), uploaded to the stitcher with the sources'
// geometry, and built again when a camera drops or the blend changes.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/lut/lut_builder.hpp"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace camhead::pipeline {

struct StreamConfig;

// How many LUT files a cache directory keeps (the newest, by modification time).
inline constexpr std::size_t kMaxCachedLuts = 16;
// Removes the oldest LUT files of `dir` beyond kMaxCachedLuts, never `keep` (lut_manager.cpp).
void pruneLutCache(const std::filesystem::path& dir, const std::filesystem::path& keep);

class LutManager {
public:
    // Warnings (name, message): a cache file that is corrupt, another LUT, or not writable.
    using Event = std::function<void(const std::string& name, const std::string& message)>;
    explicit LutManager(Event event) : event_(std::move(event)) {}
    void setEvent(Event event) { event_ = std::move(event); }

    // The LUT of `working` (the rig's cameras that are up, slot order) on the grid and with
    // the blend, K and cache of `config`; refused when no camera is up.
    Status build(const calib::Rig& working, const StreamConfig& config, int maxK);
    // The same for another grid (a view's rectilinear grid) with the blend, K and cache of
    // `config`; `key` names the grid in the cache file's name ("rect-y10.000000,...").
    Status buildGrid(const calib::Rig& working, const lut::GridParams& params, const std::string& key,
                     const StreamConfig& config, int maxK);
    // The LUT file as built or read from the cache (header included).
    const std::vector<std::uint8_t>& file() const { return file_; }
    // To the stitcher, with the first camera's size as the sources' geometry.
    Status upload(drivers::StitcherDriver& stitcher, int maxK, unsigned sourceBlack, unsigned sourceBits) const;

    const lut::BuildStats& stats() const { return stats_; }
    std::size_t bytes() const { return bytes_; }
    // "built", "built, cached in F" or "cache F".
    const std::string& source() const { return source_; }
    // The LUT in use, parsed from the file uploaded.
    Result<lut::Lut> parsed() const;

private:
    bool loadCached(const std::filesystem::path& file, const calib::Rig& rig, const lut::GridParams& grid,
                    const lut::BuildOptions& options);

    Event event_;
    lut::BuildStats stats_;
    std::size_t bytes_ = 0;
    std::vector<std::uint8_t> file_;
    std::string source_;
    calib::Camera firstSource_;
};

} // namespace camhead::pipeline
