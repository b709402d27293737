// Middlebury colour wheel, magnitude map and per-region mean magnitude of a flow field.
#include "camhead/flow/flow_viz.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace camhead::flow {

namespace {

// The colour wheel of the Middlebury flow code: RY 15, YG 6, GC 4, CB 11,
// BM 13, MR 6 steps between the six primaries.
std::vector<std::array<float, 3>> makeWheel()
{
    std::vector<std::array<float, 3>> wheel;
    const int RY = 15, YG = 6, GC = 4, CB = 11, BM = 13, MR = 6;
    for (int i = 0; i < RY; ++i)
        wheel.push_back({255.0f, 255.0f * float(i) / RY, 0.0f});
    for (int i = 0; i < YG; ++i)
        wheel.push_back({255.0f - 255.0f * float(i) / YG, 255.0f, 0.0f});
    for (int i = 0; i < GC; ++i)
        wheel.push_back({0.0f, 255.0f, 255.0f * float(i) / GC});
    for (int i = 0; i < CB; ++i)
        wheel.push_back({0.0f, 255.0f - 255.0f * float(i) / CB, 255.0f});
    for (int i = 0; i < BM; ++i)
        wheel.push_back({255.0f * float(i) / BM, 0.0f, 255.0f});
    for (int i = 0; i < MR; ++i)
        wheel.push_back({255.0f, 0.0f, 255.0f - 255.0f * float(i) / MR});
    return wheel;
}

float largestMagnitude(const FlowField& flow)
{
    float m = 0.0f;
    for (std::size_t i = 0; i < flow.u.data.size(); ++i) {
        const float r = std::hypot(flow.u.data[i], flow.v.data[i]);
        if (std::isfinite(r))
            m = std::max(m, r);
    }
    return m;
}

} // namespace

image::Image8 colourWheel(const FlowField& flow, float maxMagnitude)
{
    static const std::vector<std::array<float, 3>> wheel = makeWheel();
    const int ncols = int(wheel.size());
    const float maxRad = maxMagnitude > 0.0f ? maxMagnitude : std::max(largestMagnitude(flow), 1e-6f);
    image::Image8 out{flow.u.width, flow.u.height, 3, {}};
    out.samples.resize(std::size_t(out.width) * out.height * 3);
    for (std::size_t i = 0; i < flow.u.data.size(); ++i) {
        const float fx = flow.u.data[i] / maxRad, fy = flow.v.data[i] / maxRad;
        std::uint8_t* px = &out.samples[i * 3];
        if (!std::isfinite(fx) || !std::isfinite(fy)) {
            px[0] = px[1] = px[2] = 0;
            continue;
        }
        const float rad = std::sqrt(fx * fx + fy * fy);
        const float a = std::atan2(-fy, -fx) / std::numbers::pi_v<float>;
        const float fk = (a + 1.0f) / 2.0f * float(ncols - 1);
        const int k0 = int(fk);
        const int k1 = (k0 + 1) % ncols;
        const float f = fk - float(k0);
        for (int b = 0; b < 3; ++b) {
            const float col0 = wheel[std::size_t(k0)][std::size_t(b)] / 255.0f;
            const float col1 = wheel[std::size_t(k1)][std::size_t(b)] / 255.0f;
            float col = (1 - f) * col0 + f * col1;
            if (rad <= 1)
                col = 1 - rad * (1 - col); // more saturated with length
            else
                col *= 0.75f; // out of range
            px[b] = static_cast<std::uint8_t>(std::clamp(255.0f * col, 0.0f, 255.0f));
        }
    }
    return out;
}

image::Image8 magnitudeImage(const FlowField& flow, float maxMagnitude)
{
    const float maxRad = maxMagnitude > 0.0f ? maxMagnitude : std::max(largestMagnitude(flow), 1e-6f);
    image::Image8 out{flow.u.width, flow.u.height, 1, {}};
    out.samples.resize(flow.u.data.size());
    for (std::size_t i = 0; i < flow.u.data.size(); ++i) {
        const float r = std::hypot(flow.u.data[i], flow.v.data[i]) / maxRad;
        out.samples[i] = std::isfinite(r) ? static_cast<std::uint8_t>(std::lround(std::clamp(r, 0.0f, 1.0f) * 255.0f)) : 0;
    }
    return out;
}

std::vector<float> meanMagnitudePerRegion(const FlowField& flow, int cols, int rows)
{
    const int w = flow.u.width, h = flow.u.height;
    cols = std::clamp(cols, 1, std::max(w, 1));
    rows = std::clamp(rows, 1, std::max(h, 1));
    std::vector<double> sum(std::size_t(cols) * rows, 0.0);
    std::vector<long> count(sum.size(), 0);
    for (int y = 0; y < h; ++y) {
        const int r = y * rows / h;
        for (int x = 0; x < w; ++x) {
            const std::size_t at = std::size_t(r) * cols + std::size_t(x * cols / w);
            sum[at] += std::hypot(flow.u.at(x, y), flow.v.at(x, y));
            ++count[at];
        }
    }
    std::vector<float> mean(sum.size());
    for (std::size_t i = 0; i < sum.size(); ++i)
        mean[i] = count[i] ? float(sum[i] / double(count[i])) : 0.0f;
    return mean;
}

MeanFlow meanFlow(const FlowField& flow, int x0, int y0, int x1, int y1)
{
    x0 = std::clamp(x0, 0, flow.u.width);
    x1 = std::clamp(x1, x0, flow.u.width);
    y0 = std::clamp(y0, 0, flow.u.height);
    y1 = std::clamp(y1, y0, flow.u.height);
    double su = 0, sv = 0, sm = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const float u = flow.u.at(x, y), v = flow.v.at(x, y);
            su += u;
            sv += v;
            sm += std::hypot(u, v);
        }
    const double n = double(x1 - x0) * double(y1 - y0);
    if (n == 0)
        return {};
    return {float(su / n), float(sv / n), float(sm / n)};
}

} // namespace camhead::flow
