// Shared sensor physics: irradiance table, table-driven seeded noise, quantisation.
#include "camhead/hal/emu/sensor_renderer.hpp"

#include "parallel_rows.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace camhead::hal::emu {

namespace {

// What a pixel behind colour filter channel c (-1 mono) of a sensor with per-channel
// sensitivity s sees of a radiance.
float filtered(const Radiance& r, int c, const std::array<float, 3>& s)
{
    return c < 0    ? 0.2126f * s[0] * r.r + 0.7152f * s[1] * r.g + 0.0722f * s[2] * r.b
           : c == 0 ? s[0] * r.r
           : c == 3 ? s[2] * r.b
                    : s[1] * r.g;
}

std::array<float, 3> sensitivityOf(const SensorOptics& optics)
{
    const auto s = optics.channelSensitivity();
    return {float(s[0]), float(s[1]), float(s[2])};
}

// The noise stream's state step (xorshift64, shifts 12, 25, 27).
[[gnu::always_inline]] inline std::uint64_t xorshift(std::uint64_t state)
{
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state;
}

// The step is linear over GF(2): n steps at once are a 64x64 bit matrix, kept as the
// images of the 64 unit vectors, so the state at row y is y such jumps of one row's draws.
struct Jump {
    std::array<std::uint64_t, 64> column{};

    explicit Jump(int steps)
    {
        for (unsigned bit = 0; bit < 64; ++bit) {
            std::uint64_t v = std::uint64_t(1) << bit;
            for (int i = 0; i < steps; ++i)
                v = xorshift(v);
            column[bit] = v;
        }
    }
    std::uint64_t operator()(std::uint64_t state) const
    {
        std::uint64_t out = 0;
        for (unsigned bit = 0; bit < 64; ++bit)
            out ^= column[bit] & (0 - ((state >> bit) & 1));
        return out;
    }
};

// Rows of a sensor frame per worker: the 8 cores the receiver model also uses at most.
constexpr unsigned maxRenderWorkers = 8;
// Rows whose noise streams are drawn together.
constexpr std::size_t kNoiseRows = 4;

} // namespace

double SensorPhysics::respond(double x) const
{
    const double c = std::clamp(x, 0.0, 1.0);
    return responseExponent == 1.0 ? c : std::pow(c, responseExponent);
}

double SensorPhysics::inverseRespond(double codeFraction) const
{
    const double c = std::clamp(codeFraction, 0.0, 1.0);
    return responseExponent == 1.0 ? c : std::pow(c, 1.0 / responseExponent);
}

void SensorRenderer::prepare(const SensorOptics& optics, const RadianceMap* scene, bool bayer)
{
    const bool same = tableOptics_ == &optics && tableScene_ == scene && bayer_ == bayer &&
                      width_ == optics.width() && height_ == optics.height();
    if (scene && scene->turning()) {
        if (!same) {
            bayer_ = bayer;
            buildMapTable(optics, *scene);
        }
        const double yaw = scene->yaw();
        if (!same || yaw != tableYaw_)
            turnTable(*scene, yaw);
        return;
    }
    if (same)
        return;
    bayer_ = bayer;
    buildTable(optics, scene);
}

void SensorRenderer::buildMapTable(const SensorOptics& optics, const RadianceMap& scene)
{
    width_ = optics.width();
    height_ = optics.height();
    const std::size_t n = std::size_t(width_) * std::size_t(height_);
    mapU_.assign(n, -1.0f);
    mapV_.assign(n, 0.0f);
    vignetting_.assign(n, 0.0f);
    sensitivity_ = sensitivityOf(optics);
    // Each pixel's ray on its own: rows on every core (pixelRay and vignetting are const).
    parallelRows(height_, maxRenderWorkers, [&](int begin, int end, unsigned) {
        for (int y = begin; y < end; ++y)
            for (int x = 0; x < width_; ++x) {
                const double px = x + 0.5, py = y + 0.5;
                Direction ray;
                if (!optics.pixelRay(px, py, ray))
                    continue;
                double u = 0, v = 0;
                RadianceMap::directionToMap(ray, scene.width(), scene.height(), u, v);
                const std::size_t i = std::size_t(y) * std::size_t(width_) + std::size_t(x);
                mapU_[i] = static_cast<float>(u);
                mapV_[i] = static_cast<float>(v);
                vignetting_[i] = static_cast<float>(optics.vignetting(px, py));
            }
    });
    tableOptics_ = &optics;
    tableScene_ = &scene;
}

void SensorRenderer::turnTable(const RadianceMap& scene, double yaw)
{
    irradiance_.assign(mapU_.size(), 0.0f);
    // the shift kept within one turn so float map coordinates stay exact enough
    const double w = scene.width();
    double shift = std::fmod(scene.yawToU(yaw), w);
    if (shift < 0)
        shift += w;
    parallelRows(height_, maxRenderWorkers, [&](int begin, int end, unsigned) {
        for (int y = begin; y < end; ++y)
            for (int x = 0; x < width_; ++x) {
                const std::size_t i = std::size_t(y) * std::size_t(width_) + std::size_t(x);
                if (mapU_[i] < 0)
                    continue;
                const Radiance r = scene.sampleMap(mapU_[i] + shift, mapV_[i]);
                const float value = filtered(r, channel(x, y), sensitivity_);
                irradiance_[i] = value * vignetting_[i];
            }
    });
    tableYaw_ = yaw;
}

void SensorRenderer::buildTable(const SensorOptics& optics, const RadianceMap* scene)
{
    width_ = optics.width();
    height_ = optics.height();
    irradiance_.assign(std::size_t(width_) * std::size_t(height_), 0.0f);
    sensitivity_ = sensitivityOf(optics);
    parallelRows(height_, maxRenderWorkers, [&](int begin, int end, unsigned) {
        for (int y = begin; y < end; ++y)
            for (int x = 0; x < width_; ++x) {
                const double px = x + 0.5, py = y + 0.5;
                Direction ray;
                if (!scene || !optics.pixelRay(px, py, ray))
                    continue;
                const Radiance r = scene->sample(ray);
                const float value = filtered(r, channel(x, y), sensitivity_);
                irradiance_[std::size_t(y) * std::size_t(width_) + std::size_t(x)] =
                    value * static_cast<float>(optics.vignetting(px, py));
            }
    });
    tableOptics_ = &optics;
    tableScene_ = scene;
}

void SensorRenderer::render(const SensorPhysics& physics, std::uint64_t sequence,
                            const RowExposure& exposure, double gain, const Pattern* pattern,
                            std::span<std::uint16_t> out) const
{
    const double white = double((1u << physics.adcBits) - 1);
    const double black = physics.blackLevel;
    const double fullWell = physics.fullWellElectrons;
    const double dnPerElectron = gain * (white - black) / fullWell;
    const double readVariance = physics.readNoiseElectrons * physics.readNoiseElectrons;
    const bool linear = physics.responseExponent == 1.0;
    // Noise: a fast xorshift64* stream per frame picks standard normal deviates
    // from a fixed table; deterministic for a seed, and cheap enough for
    // eight sensors at video rate.
    static const std::vector<float> normals = [] {
        std::vector<float> table(1 << 16);
        std::mt19937_64 rng(0x5eed);
        std::normal_distribution<float> unit(0.0f, 1.0f);
        for (auto& v : table)
            v = unit(rng);
        return table;
    }();
    // Row y starts the stream y x width draws in (one draw per pixel when noise is on), so
    // rows render on every core from states found by jumping, the same frame as one serial
    // stream.
    std::vector<std::uint64_t> rowState(std::size_t(std::max(height_, 0)));
    if (physics.noise && height_ > 0) {
        const Jump row(width_);
        rowState[0] = (physics.seed * 0x9e3779b97f4a7c15ull + sequence) | 1u;
        for (std::size_t y = 1; y < rowState.size(); ++y)
            rowState[y] = row(rowState[y - 1]);
    }
    // The usual frame (scene, linear response) in two passes per row: the
    // serial noise stream first, then the same arithmetic per pixel without
    // branches, which the compiler can keep in registers.
    const bool plain = !pattern && linear;
    parallelRows(height_, maxRenderWorkers, [&](int begin, int end, unsigned) {
        // The noisy plain path draws four rows' streams at once (independent xorshift
        // chains interleaved: the serial dependency of one chain no longer sets the pace).
        const std::size_t w = std::size_t(width_);
        std::vector<float> rowNormals(plain && physics.noise ? kNoiseRows * w : 0);
        for (int y = begin; y < end; ++y) {
            if (plain && physics.noise && (y - begin) % int(kNoiseRows) == 0) {
                std::array<std::uint64_t, kNoiseRows> chain{};
                for (std::size_t j = 0; j < kNoiseRows; ++j)
                    chain[j] = y + int(j) < end ? rowState[std::size_t(y) + j] : 1u;
                for (std::size_t x = 0; x < w; ++x)
                    for (std::size_t j = 0; j < kNoiseRows; ++j) {
                        chain[j] = xorshift(chain[j]);
                        rowNormals[j * w + x] = normals[static_cast<std::size_t>((chain[j] * 0x2545f4914f6cdd1dull) >> 48)];
                    }
            }
            std::uint64_t state = rowState[std::size_t(y)];
            auto nextNormal = [&state]() {
                state = xorshift(state);
                return normals[static_cast<std::size_t>((state * 0x2545f4914f6cdd1dull) >> 48)];
            };
            // Electrons per unit of scene value for this row's exposure.
            const double electronsPerUnit = exposure(y) * fullWell;
            const std::size_t row = std::size_t(y) * std::size_t(width_);
            if (plain) {
                const float* irradiance = irradiance_.data() + row;
                std::uint16_t* codes = out.data() + row;
                if (physics.noise) {
                    const float* n = rowNormals.data() + std::size_t((y - begin) % int(kNoiseRows)) * w;
                    int x = 0;
#if defined(__SSE2__)
                    // Two pixels per step, the same IEEE operations in the same order
                    // (max, clamp and the truncating conversion as the scalar code has them).
                    const __m128d zero = _mm_setzero_pd(), top = _mm_set1_pd(white);
                    const __m128d perUnit = _mm_set1_pd(electronsPerUnit), variance = _mm_set1_pd(readVariance);
                    const __m128d base = _mm_set1_pd(black), gainDn = _mm_set1_pd(dnPerElectron), half = _mm_set1_pd(0.5);
                    for (; x + 2 <= width_; x += 2) {
                        const __m128d irr = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(irradiance + x))));
                        const __m128d normal = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(n + x))));
                        __m128d electrons = _mm_mul_pd(irr, perUnit);
                        electrons = _mm_add_pd(electrons, _mm_mul_pd(_mm_sqrt_pd(_mm_add_pd(_mm_max_pd(zero, electrons), variance)), normal));
                        const __m128d dn = _mm_max_pd(zero, _mm_min_pd(top, _mm_add_pd(base, _mm_mul_pd(electrons, gainDn))));
                        const __m128i code = _mm_cvttpd_epi32(_mm_add_pd(dn, half));
                        codes[x] = static_cast<std::uint16_t>(_mm_cvtsi128_si32(code));
                        codes[x + 1] = static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_srli_si128(code, 4)));
                    }
#endif
                    for (; x < width_; ++x) {
                        double electrons = irradiance[x] * electronsPerUnit;
                        electrons += std::sqrt(std::max(electrons, 0.0) + readVariance) * n[x];
                        codes[x] = static_cast<std::uint16_t>(std::clamp(black + electrons * dnPerElectron, 0.0, white) + 0.5);
                    }
                } else {
                    for (int x = 0; x < width_; ++x) {
                        const double electrons = irradiance[x] * electronsPerUnit;
                        codes[x] = static_cast<std::uint16_t>(std::clamp(black + electrons * dnPerElectron, 0.0, white) + 0.5);
                    }
                }
                continue;
            }
            for (int x = 0; x < width_; ++x) {
                const std::size_t i = row + std::size_t(x);
                double electrons =
                    pattern ? (*pattern)(x, y) * fullWell : irradiance_[i] * electronsPerUnit;
                // Shot noise (Poisson, variance = mean) and read noise in one draw.
                if (physics.noise)
                    electrons += std::sqrt(std::max(electrons, 0.0) + readVariance) * nextNormal();
                const double dn =
                    linear ? std::clamp(black + electrons * dnPerElectron, 0.0, white)
                           : black + (white - black) * physics.respond(electrons * dnPerElectron / (white - black));
                out[i] = static_cast<std::uint16_t>(dn + 0.5);
            }
        }
    });
}

} // namespace camhead::hal::emu
