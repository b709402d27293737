// LUT builder: per output direction, the cameras that see it, their source positions and weights.
#include "camhead/lut/lut_builder.hpp"

#include "camhead/lut/unity_weights.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <thread>

namespace camhead::lut {

namespace {

constexpr int kMaxCandidates = 16; // cameras seeing one direction that we rank
constexpr int kMaxK = 4;           // the format's ceiling
constexpr double kSourceLimit = double(Contribution::kMaxPosition) / (1 << Contribution::kPositionFracBits);

// What the inner loop needs of a camera, precomputed.
struct CameraTerms {
    const calib::Camera* camera = nullptr;
    Eigen::Vector3d axis;
    double cosHalfFov = 0;
    double halfFov = 0;
    double focal = 0;
};

struct Candidate {
    int camera = 0;
    Eigen::Vector2d position;
    double confidence = 0; // omega . t
    double weight = 0;     // raw, before normalization
};

double quantizeTo(double value, int fracBits)
{
    const double scale = double(std::uint64_t(1) << fracBits);
    return std::round(value * scale) / scale;
}

// Per-row results, merged in row order so that the statistics are deterministic too.
struct RowStats {
    std::uint32_t uncovered = 0;
    std::uint32_t contributions = 0;
    double errorMax = 0;
    double errorSum = 0;
};

class Builder {
public:
    // sigmaD and confidenceThreshold as the header records them.
    Builder(const calib::Rig& rig, const PanoramaGrid& grid, const BuildOptions& options,
            double sigmaD, double confidenceThreshold, BuildResult& result)
        : sigmaD_(sigmaD), confidenceThreshold_(confidenceThreshold), grid_(grid),
          options_(options), result_(result)
    {
        for (const auto& camera : rig.cameras) {
            CameraTerms terms;
            terms.camera = &camera;
            terms.axis = camera.opticalAxis();
            terms.halfFov = camera.fovRadians / 2;
            terms.cosHalfFov = std::cos(terms.halfFov);
            terms.focal = 0.5 * (camera.fx + camera.fy);
            cameras_.push_back(terms);
        }
        if (grid.separable()) {
            for (int u = 0; u < grid.width(); ++u) {
                const double phi = grid.longitudeAt(u + 0.5);
                columnCos_.push_back(std::cos(phi));
                columnSin_.push_back(std::sin(phi));
            }
            for (int v = 0; v < grid.height(); ++v) {
                const double theta = grid.latitudeAt(v + 0.5);
                rowCos_.push_back(std::cos(theta));
                rowSin_.push_back(std::sin(theta));
            }
        }
        rows_.resize(std::size_t(grid.height()));
        perThreadCounts_.clear();
    }

    void run(int threads)
    {
        std::atomic<int> nextRow{0};
        perThreadCounts_.assign(std::size_t(threads), std::vector<std::uint32_t>(cameras_.size(), 0));
        auto worker = [&](int index) {
            auto& counts = perThreadCounts_[std::size_t(index)];
            for (;;) {
                const int first = nextRow.fetch_add(kRowsPerTask);
                if (first >= grid_.height())
                    break;
                const int last = std::min(first + kRowsPerTask, grid_.height());
                for (int v = first; v < last; ++v)
                    buildRow(v, counts);
            }
        };
        std::vector<std::thread> pool;
        for (int i = 1; i < threads; ++i)
            pool.emplace_back(worker, i);
        worker(0);
        for (auto& thread : pool)
            thread.join();
        merge();
    }

private:
    static constexpr int kRowsPerTask = 4;

    Eigen::Vector3d directionOf(int u, int v) const
    {
        if (!grid_.separable())
            return grid_.direction(u, v);
        return Eigen::Vector3d(rowCos_[std::size_t(v)] * columnCos_[std::size_t(u)],
                               rowCos_[std::size_t(v)] * columnSin_[std::size_t(u)],
                               rowSin_[std::size_t(v)]);
    }

    double rawWeight(const CameraTerms& terms, const Candidate& c) const
    {
        switch (options_.blend) {
        case BlendMode::nearest: return c.confidence;
        case BlendMode::feather: {
            const auto& cam = *terms.camera;
            const double border = std::min({c.position.x(), c.position.y(),
                                            cam.width - 1 - c.position.x(),
                                            cam.height - 1 - c.position.y()});
            const double cone =
                terms.focal * (terms.halfFov - std::acos(std::clamp(c.confidence, -1.0, 1.0)));
            return std::max(0.0, std::min(border, cone));
        }
        case BlendMode::gaussian: {
            const double sine = std::sqrt(std::max(0.0, 1 - c.confidence * c.confidence));
            const double r = terms.focal * (c.confidence >= 0 ? sine : 2 - sine);
            return -r * r / (2 * sigmaD_ * sigmaD_); // log weight; exponentiated after ranking
        }
        }
        return 0;
    }

    void buildRow(int v, std::vector<std::uint32_t>& counts)
    {
        RowStats& row = rows_[std::size_t(v)];
        std::array<Candidate, kMaxCandidates> candidates;
        const int k = options_.k;
        for (int u = 0; u < grid_.width(); ++u) {
            const Eigen::Vector3d omega = directionOf(u, v);
            int found = 0;
            // Gaussian and nearest weights depend on omega . t alone: rank the
            // cameras whose cone holds omega first, then project only until K
            // of them land on their sensors. Feather needs every position.
            const bool weightBeforeProjection = options_.blend != BlendMode::feather;
            for (std::size_t i = 0; i < cameras_.size() && found < kMaxCandidates; ++i) {
                const auto& terms = cameras_[i];
                const double confidence = omega.dot(terms.axis);
                if (confidence <= terms.cosHalfFov)
                    continue;
                Candidate& c = candidates[std::size_t(found)];
                c.camera = int(i);
                c.confidence = confidence;
                if (weightBeforeProjection) {
                    c.weight = rawWeight(terms, c);
                    ++found;
                    continue;
                }
                const auto position = terms.camera->project(omega);
                if (!position || !terms.camera->inSensor(*position))
                    continue;
                c.position = *position;
                c.weight = rawWeight(terms, c);
                ++found;
            }
            auto strongerFirst = [](const Candidate& a, const Candidate& b) {
                return a.weight != b.weight ? a.weight > b.weight : a.camera < b.camera;
            };
            // Strongest first; the camera index breaks ties so the order is deterministic.
            std::sort(candidates.begin(), candidates.begin() + found, strongerFirst);
            if (weightBeforeProjection) {
                const int wanted = options_.recordOverlap ? kMaxCandidates
                                   : options_.blend == BlendMode::nearest ? 1 : k;
                int seen = 0;
                for (int j = 0; j < found && seen < wanted; ++j) {
                    const Candidate& c = candidates[std::size_t(j)];
                    const auto& camera = *cameras_[std::size_t(c.camera)].camera;
                    const auto position = camera.project(omega);
                    if (!position || !camera.inSensor(*position))
                        continue;
                    candidates[std::size_t(seen)] = c;
                    candidates[std::size_t(seen)].position = *position;
                    ++seen;
                }
                found = seen;
            }
            const std::size_t pixel = std::size_t(v) * std::size_t(grid_.width()) + std::size_t(u);
            if (options_.recordOverlap)
                result_.stats.overlap[pixel] = static_cast<std::uint8_t>(std::min(found, 255));
            std::uint64_t* slots = result_.lut.entries.data() + pixel * std::size_t(k);
            const std::uint64_t empty = Contribution().pack();
            std::fill(slots, slots + k, empty);
            if (found == 0) {
                ++row.uncovered;
                continue;
            }
            int kept = options_.blend == BlendMode::nearest ? 1 : std::min(k, found);
            std::array<double, kMaxK> weights{};
            double bestConfidence = candidates[0].confidence;
            for (int j = 0; j < kept; ++j) // the kept ones only: independent of recordOverlap
                bestConfidence = std::max(bestConfidence, candidates[std::size_t(j)].confidence);
            for (int j = 0; j < kept; ++j) {
                const auto& c = candidates[std::size_t(j)];
                switch (options_.blend) {
                case BlendMode::nearest: weights[std::size_t(j)] = 1; break;
                case BlendMode::feather: weights[std::size_t(j)] = c.weight; break;
                case BlendMode::gaussian:
                    weights[std::size_t(j)] = std::exp(c.weight - candidates[0].weight);
                    break;
                }
            }
            if (!(weights[0] > 0)) { // all on a border: fall back to the strongest alone
                kept = 1;
                weights[0] = 1;
            }
            std::array<std::uint32_t, kMaxK> quantized{};
            quantizeUnitySum(std::span<const double>(weights.data(), std::size_t(kept)),
                             Contribution::kWeightOne,
                             std::span<std::uint32_t>(quantized.data(), std::size_t(kept)));
            const bool rangeTerm =
                options_.blend == BlendMode::gaussian && bestConfidence < confidenceThreshold_;
            int slot = 0;
            for (int j = 0; j < kept; ++j) {
                if (quantized[std::size_t(j)] == 0)
                    continue; // a weight that rounds to nothing is not fetched
                const auto& c = candidates[std::size_t(j)];
                const auto& cam = *cameras_[std::size_t(c.camera)].camera;
                Contribution out;
                out.camera = static_cast<std::uint8_t>(c.camera);
                out.x = static_cast<std::uint16_t>(std::lround(c.position.x() * 16));
                out.y = static_cast<std::uint16_t>(std::lround(c.position.y() * 16));
                out.weight = static_cast<std::uint16_t>(quantized[std::size_t(j)]);
                out.rangeTerm = rangeTerm;
                out.gain = static_cast<std::uint16_t>(std::min<long>(
                    std::lround(cam.vignettingGain(c.position) * (1 << Contribution::kGainFracBits)),
                    long(Contribution::kMaxGain)));
                slots[slot++] = out.pack();
                const double dx = out.sourceX() - c.position.x();
                const double dy = out.sourceY() - c.position.y();
                const double error = std::sqrt(dx * dx + dy * dy);
                row.errorMax = std::max(row.errorMax, error);
                row.errorSum += error;
                ++row.contributions;
                ++counts[std::size_t(c.camera)];
            }
        }
    }

    void merge()
    {
        auto& stats = result_.stats;
        double errorSum = 0;
        for (const auto& row : rows_) {
            stats.uncoveredPixels += row.uncovered;
            stats.contributions += row.contributions;
            stats.positionErrorMax = std::max(stats.positionErrorMax, row.errorMax);
            errorSum += row.errorSum;
        }
        stats.positionErrorMean = stats.contributions ? errorSum / double(stats.contributions) : 0;
        for (std::size_t i = 0; i < cameras_.size(); ++i)
            for (const auto& counts : perThreadCounts_)
                result_.lut.cameras[i].pixels += counts[i];
    }

    double sigmaD_ = 0;
    double confidenceThreshold_ = 0;
    const PanoramaGrid& grid_;
    const BuildOptions& options_;
    BuildResult& result_;
    std::vector<CameraTerms> cameras_;
    std::vector<double> columnCos_, columnSin_, rowCos_, rowSin_;
    std::vector<RowStats> rows_;
    std::vector<std::vector<std::uint32_t>> perThreadCounts_;
};

Status checkInputs(const calib::Rig& rig, const BuildOptions& options)
{
    if (options.maxK < 1 || options.maxK > kMaxK)
        return fail(Errc::invalid_argument, "max contributions " + std::to_string(options.maxK) + " is not 1..4");
    if (options.k < 1 || options.k > options.maxK)
        return fail(Errc::invalid_argument, "K = " + std::to_string(options.k) + " is not 1.." +
                                                std::to_string(options.maxK) +
                                                " (the stitcher's max_contributions)");
    if (options.blend == BlendMode::gaussian && !(options.sigmaD >= 1 && options.sigmaD < 65536))
        return fail(Errc::invalid_argument, "sigma_d " + std::to_string(options.sigmaD) +
                                                " is not between 1 and 65535 source pixels");
    if (!(options.sigmaR >= 0 && options.sigmaR < 1))
        return fail(Errc::invalid_argument, "sigma_r must be in [0, 1)");
    if (!(options.confidenceThreshold >= 0 && options.confidenceThreshold < 1))
        return fail(Errc::invalid_argument, "confidence threshold must be in [0, 1)");
    if (rig.cameras.size() > 63)
        return fail(Errc::invalid_argument, "the LUT format indexes at most 63 cameras, the rig has " +
                                                std::to_string(rig.cameras.size()));
    if (auto status = rig.validate(); !status)
        return status;
    for (const auto& camera : rig.cameras) {
        if (camera.width - 1 > kSourceLimit || camera.height - 1 > kSourceLimit)
            return fail(Errc::invalid_argument, "camera \"" + camera.id + "\": resolution " +
                                                    std::to_string(camera.width) + "x" +
                                                    std::to_string(camera.height) +
                                                    " exceeds the LUT's u12.4 source positions (4096)");
        if (camera.id.size() > LutCamera::kMaxIdBytes)
            return fail(Errc::invalid_argument, "camera \"" + camera.id + "\": id longer than 19 bytes");
    }
    return ok();
}

} // namespace

Result<BuildResult> buildLut(const calib::Rig& rig, const PanoramaGrid& grid,
                             const BuildOptions& options)
{
    if (auto status = checkInputs(rig, options); !status)
        return fail(status.error());
    BuildResult result;
    Lut& lut = result.lut;
    lut.grid = grid.params();
    lut.k = options.k;
    lut.blend = options.blend;
    // What the header can hold is what the build uses.
    lut.sigmaD = options.blend == BlendMode::gaussian ? quantizeTo(options.sigmaD, 16) : 0;
    lut.sigmaR = options.blend == BlendMode::gaussian ? quantizeTo(options.sigmaR, 16) : 0;
    lut.confidenceThreshold =
        options.blend == BlendMode::gaussian ? quantizeTo(options.confidenceThreshold, 16) : 0;
    lut.calibrationHash = rig.calibrationHash();
    for (const auto& camera : rig.cameras)
        lut.cameras.push_back({camera.id, static_cast<std::uint16_t>(camera.width),
                               static_cast<std::uint16_t>(camera.height), 0});
    lut.entries.assign(lut.pixelCount() * std::size_t(options.k), 0);
    if (options.recordOverlap)
        result.stats.overlap.assign(lut.pixelCount(), 0);
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = std::clamp(options.threads > 0 ? options.threads : cores, 1, std::max(1, grid.height()));
    Builder(rig, grid, options, lut.sigmaD, lut.confidenceThreshold, result).run(threads);
    return result;
}

} // namespace camhead::lut
