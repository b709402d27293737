// Flow-filter golden model: known translations, convergence, fixed vs float, real frame pairs.
#include "camhead/flow/flow_filter.hpp"
#include "camhead/image/image.hpp"
#include "flow_fixtures.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

using namespace camhead;
using namespace camhead::flow;
using camhead::flow::test::meanEndpointError;
using camhead::flow::test::Texture;

namespace {

constexpr int W = 160, H = 120;

template <typename Filter>
std::vector<double> runTranslation(Filter& filter, const Texture& tex, double u, double v, int frames)
{
    std::vector<double> errors;
    for (int k = 0; k < frames; ++k) {
        const auto frame = tex.frame(filter.width(), filter.height(), u * k, v * k);
        REQUIRE(filter.push(frame, std::size_t(filter.width())));
        if (k > 0)
            errors.push_back(meanEndpointError(filter.flow(), u, v, 12));
    }
    return errors;
}

std::vector<float> greyOf(const image::Image8& img)
{
    std::vector<float> g(std::size_t(img.width) * img.height);
    for (std::size_t i = 0; i < g.size(); ++i) {
        if (img.channels == 1) {
            g[i] = img.samples[i];
        } else {
            const std::uint8_t* p = &img.samples[i * std::size_t(img.channels)];
            g[i] = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
        }
    }
    return g;
}

std::vector<std::uint8_t> toU8(const std::vector<float>& g)
{
    std::vector<std::uint8_t> out(g.size());
    for (std::size_t i = 0; i < g.size(); ++i)
        out[i] = static_cast<std::uint8_t>(std::clamp(std::lround(g[i]), 0L, 255L));
    return out;
}

double meanAbsDiff(const std::vector<float>& a, const std::vector<float>& b, int w, int h, int margin)
{
    double s = 0;
    long n = 0;
    for (int y = margin; y < h - margin; ++y)
        for (int x = margin; x < w - margin; ++x) {
            s += std::abs(a[std::size_t(y) * w + x] - b[std::size_t(y) * w + x]);
            ++n;
        }
    return s / double(n);
}

} // namespace

TEST_CASE("Parameters are validated with the offending field named", "[flow]")
{
    Params p = Params::forMaxflow(2, 2);
    REQUIRE(validate(p, W, H));
    p.levels[1].gamma = 0;
    auto f = FlowFilter::create(W, H, p);
    REQUIRE_FALSE(f);
    CHECK(f.error().message().find("level 1: gamma") != std::string::npos);
    CHECK_FALSE(FlowFilter::create(W, H, Params{}));
    CHECK_FALSE(FlowFilter::create(20, 20, Params::forMaxflow(2, 3)));
    auto g = FlowFilter::create(W, H, Params::forMaxflow(2, 2));
    REQUIRE(g);
    std::vector<std::uint8_t> small(W * H - 1);
    auto s = g->push(small, W);
    REQUIRE_FALSE(s);
    CHECK(s.error().message().find("cannot hold 160x120") != std::string::npos);
}

TEST_CASE("The first frame gives zero flow", "[flow]")
{
    auto f = FlowFilter::create(W, H, Params::forMaxflow(2, 2));
    REQUIRE(f);
    REQUIRE(f->push(Texture(1).frame(W, H, 0, 0), W));
    const FlowField flow = f->flow();
    CHECK(meanEndpointError(flow, 0, 0, 0) == 0.0);
}

TEST_CASE("A static scene gives near-zero flow", "[flow]")
{
    auto f = FlowFilter::create(W, H, Params::forMaxflow(2, 2));
    REQUIRE(f);
    const auto errors = runTranslation(*f, Texture(2), 0, 0, 10);
    INFO("EPE " << errors.back());
    CHECK(errors.back() < 0.01);
}

TEST_CASE("A subpixel translation converges within 30 frames", "[flow]")
{
    auto f = FlowFilter::create(W, H, Params::forMaxflow(2, 2));
    REQUIRE(f);
    const auto errors = runTranslation(*f, Texture(3), 0.6, -0.4, 31);
    INFO("EPE frame 1 " << errors.front() << ", frame 5 " << errors[4] << ", frame 30 " << errors.back());
    CHECK(errors.front() > 0.1);
    CHECK(errors.back() < 0.05);
    CHECK(errors.back() < errors.front() / 4);
}

TEST_CASE("A translation of several pixels per frame converges with three levels", "[flow]")
{
    auto f = FlowFilter::create(W, H, Params::forMaxflow(6, 3));
    REQUIRE(f);
    const auto errors = runTranslation(*f, Texture(4), 2.7, 1.6, 31);
    INFO("EPE frame 1 " << errors.front() << ", frame 5 " << errors[4] << ", frame 30 " << errors.back());
    CHECK(errors.front() > 1.0);
    CHECK(errors.back() < 0.15);
    CHECK(errors.back() < errors[4]);
}

TEST_CASE("A rotation about the image centre converges to the rotational flow", "[flow]")
{
    // frame k is the texture rotated by k * theta about c; the flow at a new
    // pixel x points from its source R^-1 (x - c) + c to x.
    const double theta = 0.4 * M_PI / 180.0, cx = W / 2.0, cy = H / 2.0;
    const Texture tex(8);
    auto f = FlowFilter::create(W, H, Params::forMaxflow(2, 2));
    REQUIRE(f);
    double first = 0, last = 0;
    for (int k = 0; k <= 30; ++k) {
        const double c = std::cos(-theta * k), s = std::sin(-theta * k);
        std::vector<std::uint8_t> frame(std::size_t(W) * H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                frame[std::size_t(y) * W + x] = static_cast<std::uint8_t>(std::lround(
                    tex(c * (x - cx) - s * (y - cy) + cx, s * (x - cx) + c * (y - cy) + cy)));
        REQUIRE(f->push(frame, W));
        if (k == 0)
            continue;
        const FlowField flow = f->flow();
        const double cb = std::cos(-theta), sb = std::sin(-theta);
        double sum = 0;
        long n = 0;
        for (int y = 12; y < H - 12; ++y)
            for (int x = 12; x < W - 12; ++x) {
                const double sx = cb * (x - cx) - sb * (y - cy) + cx, sy = sb * (x - cx) + cb * (y - cy) + cy;
                sum += std::hypot(flow.u.at(x, y) - (x - sx), flow.v.at(x, y) - (y - sy));
                ++n;
            }
        (k == 1 ? first : last) = sum / double(n);
    }
    INFO("EPE frame 1 " << first << ", frame 30 " << last << " (largest flow " << theta * 100 << " px)");
    CHECK(last < 0.06);
    CHECK(last < first / 3);
}

TEST_CASE("Propagating the finer levels' deltas converges as well", "[flow]")
{
    Params p = Params::forMaxflow(6, 3);
    p.propagateDeltas = true;
    auto f = FlowFilter::create(W, H, p);
    REQUIRE(f);
    const auto errors = runTranslation(*f, Texture(4), 2.7, 1.6, 31);
    INFO("EPE frame 30 " << errors.back());
    CHECK(errors.back() < 0.15);
}

TEST_CASE("Flow beyond maxflow is clamped", "[flow]")
{
    auto f = FlowFilter::create(W, H, Params::forMaxflow(1, 1));
    REQUIRE(f);
    runTranslation(*f, Texture(5), 3.0, 0.0, 10);
    const FlowField flow = f->flow();
    for (float u : flow.u.data)
        REQUIRE(std::abs(u) <= 1.0f);
}

TEST_CASE("Row threads give the same flow as one thread", "[flow]")
{
    Params p = Params::forMaxflow(4, 2);
    auto one = FlowFilter::create(W, H, p);
    p.threads = 3;
    auto three = FlowFilter::create(W, H, p);
    REQUIRE(one);
    REQUIRE(three);
    const Texture tex(6);
    runTranslation(*one, tex, 1.2, 0.7, 6);
    runTranslation(*three, tex, 1.2, 0.7, 6);
    CHECK(one->flowU().data == three->flowU().data);
    CHECK(one->flowV().data == three->flowV().data);
}

// The float update and its box passes run as one row pipeline whose slices
// recompute 2 rows per later pass beyond their own: any smoothing count (0:
// the update alone) gives the same flow on 1, 2 and 3 threads, also on an
// odd-sized image whose slices are uneven, and it smooths more with more passes.
TEST_CASE("Row threads give the same flow for every smoothing count", "[flow]")
{
    const Texture tex(11);
    const int w = 97, h = 61;
    std::vector<std::vector<float>> byCount;
    for (int iterations : {0, 1, 2, 5}) {
        Params p = Params::forMaxflow(2, 2);
        for (auto& level : p.levels)
            level.smoothIterations = iterations;
        std::vector<float> first;
        for (int threads : {1, 2, 3}) {
            p.threads = threads;
            auto f = FlowFilter::create(w, h, p);
            REQUIRE(f);
            runTranslation(*f, tex, 0.6, -0.9, 4);
            std::vector<float> uv = f->flowU().data;
            uv.insert(uv.end(), f->flowV().data.begin(), f->flowV().data.end());
            INFO("smoothIterations " << iterations << ", threads " << threads);
            if (threads == 1)
                first = uv;
            else
                CHECK(uv == first);
        }
        byCount.push_back(first);
    }
    for (std::size_t i = 1; i < byCount.size(); ++i)
        CHECK(byCount[i] != byCount[i - 1]);
}

TEST_CASE("The fixed-point datapath agrees with the float reference", "[flow]")
{
    const Params p = Params::forMaxflow(4, 2);
    auto ref = FlowFilter::create(W, H, p);
    auto fix = FixedFlowFilter::create(W, H, p);
    REQUIRE(ref);
    REQUIRE(fix);
    const Texture tex(7);
    const auto refErr = runTranslation(*ref, tex, 1.3, -0.8, 21);
    const auto fixErr = runTranslation(*fix, tex, 1.3, -0.8, 21);
    const FlowField a = ref->flow(), b = fix->flow();
    double maxDiff = 0, meanDiff = 0;
    for (std::size_t i = 0; i < a.u.data.size(); ++i) {
        const double d = std::hypot(a.u.data[i] - b.u.data[i], a.v.data[i] - b.v.data[i]);
        maxDiff = std::max(maxDiff, d);
        meanDiff += d;
    }
    meanDiff /= double(a.u.data.size());
    INFO("float EPE " << refErr.back() << ", fixed EPE " << fixErr.back() << ", mean |diff| "
                      << meanDiff << ", max " << maxDiff);
    CHECK(meanDiff < 0.02);
    CHECK(maxDiff < 0.25);
    CHECK(fixErr.back() < 0.1);
    CHECK(FixedFlowFilter::flowFractionBits == 10);
}

TEST_CASE("Stopping the update above the input resolution (finestLevel) converges, float and fixed", "[flow]")
{
    Params p = Params::forMaxflow(4, 3);
    p.finestLevel = 3;
    auto bad = FlowFilter::create(W, H, p);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("finestLevel must be 0 to 2 for 3 levels, got 3") != std::string::npos);
    p.finestLevel = 1;
    auto ref = FlowFilter::create(W, H, p);
    auto fix = FixedFlowFilter::create(W, H, p);
    auto full = FlowFilter::create(W, H, Params::forMaxflow(4, 3));
    REQUIRE(ref);
    REQUIRE(fix);
    REQUIRE(full);
    const Texture tex(9);
    const auto refErr = runTranslation(*ref, tex, 1.3, -0.8, 21);
    const auto fixErr = runTranslation(*fix, tex, 1.3, -0.8, 21);
    const auto fullErr = runTranslation(*full, tex, 1.3, -0.8, 21);
    INFO("finest level 1: float EPE " << refErr.back() << ", fixed " << fixErr.back() << "; finest 0: "
                                      << fullErr.back());
    CHECK(refErr.back() < 0.1);
    CHECK(fixErr.back() < 0.1);
    // Not the full filter: the input level is not updated, and the same flow
    // comes out of both datapaths.
    CHECK(ref->flowU().data != full->flowU().data);
    const FlowField a = ref->flow(), b = fix->flow();
    double meanDiff = 0;
    for (std::size_t i = 0; i < a.u.data.size(); ++i)
        meanDiff += std::hypot(a.u.data[i] - b.u.data[i], a.v.data[i] - b.v.data[i]);
    meanDiff /= double(a.u.data.size());
    INFO("mean |float - fixed| " << meanDiff);
    CHECK(meanDiff < 0.02);
}

TEST_CASE("Real frame pairs: the photometric residual drops after warping", "[flow][data]")
{
    const std::filesystem::path dir = std::filesystem::path(CAMHEAD_DATA_DIR) / "flow";
    for (const char* name : {"RubberWhale", "basketball"}) {
        auto a = image::readPng8(dir / (std::string("mexopencv_") + name + "1.png"));
        auto b = image::readPng8(dir / (std::string("mexopencv_") + name + "2.png"));
        REQUIRE(a);
        REQUIRE(b);
        REQUIRE(a->width == b->width);
        const int w = a->width, h = a->height;
        const auto g1 = greyOf(*a), g2 = greyOf(*b);
        Params p = Params::forMaxflow(8, 4);
        p.iterations = 8;
        auto f = FlowFilter::create(w, h, p);
        REQUIRE(f);
        REQUIRE(f->push(toU8(g1), std::size_t(w)));
        REQUIRE(f->push(toU8(g2), std::size_t(w)));
        const auto warped = warpBackward(g1, w, h, f->flow());
        const double before = meanAbsDiff(g1, g2, w, h, 8);
        const double after = meanAbsDiff(warped, g2, w, h, 8);
        INFO(name << " " << w << "x" << h << ": mean |I2 - I1| " << before << ", after warping " << after);
        CHECK(after < 0.5 * before);
    }
}
