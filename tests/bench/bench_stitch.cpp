// Golden stitcher throughput: K=2 bilinear at 4096x2048 against OpenCV's remap + weighted sum.
//
//   stitch.ring8_k2_4096x2048   the stitcher model executing a gaussian K=2 LUT of the
//                               ring8 rig over eight 1640x1232 RGB48 frames (ours) vs
//                               cv::remap of each camera's ROI with float maps taken
//                               from the same LUT plus float weight maps accumulated
//                               into a CV_32FC3 panorama and converted to 8 bit
//   memory.copy_256MiB          a STREAM-like copy, the machine's memory bandwidth
//                               in the same run (ours = memcpy, baseline = std::copy)
//
// Counters: output Mpixel/s, bytes moved per output pixel (the model's DDR counters),
// and the copy bandwidth in GB/s, so the stitcher's distance to the memory limit shows.
#include "bench_pair.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <random>

namespace {

using namespace camhead;
namespace st = regs::panohead::stitcher;

constexpr int kWidth = 4096, kHeight = 2048;

struct Fixture {
    calib::Rig rig;
    lut::Lut lut;
    std::vector<std::uint8_t> lutBytes;
    std::vector<cv::Mat> sources; // CV_16UC3 per camera, 10-bit codes
};

Fixture& fixture()
{
    static Fixture f = [] {
        Fixture out;
        auto rig = calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/ring8-imx219.json",
                                  calib::RigFormat::camhead);
        if (!rig)
            std::exit(1);
        out.rig = *rig;
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, kWidth, kHeight));
        lut::BuildOptions options;
        options.k = 2;
        auto built = lut::buildLut(out.rig, *grid, options);
        if (!built)
            std::exit(1);
        out.lut = built->lut;
        out.lutBytes = *lut::serializeLut(out.lut);
        std::mt19937 rng(7);
        for (const auto& camera : out.rig.cameras) {
            cv::Mat m(camera.height, camera.width, CV_16UC3);
            cv::randu(m, cv::Scalar::all(64), cv::Scalar::all(1023));
            cv::GaussianBlur(m, m, cv::Size(5, 5), 1.5);
            out.sources.push_back(m);
        }
        return out;
    }();
    return f;
}

void ours(benchmark::State& state)
{
    auto& f = fixture();
    hal::emu::EmuMemory memory(0x1000'0000, std::size_t(1) << 30);
    const auto& ip = *regs::findDesign("panohead")->findIpCore("stitcher");
    hal::emu::StitcherModel model("stitcher", ip, memory, 4, {});
    auto lutAddr = *memory.allocate(f.lutBytes.size(), 64);
    std::memcpy(memory.map(lutAddr, f.lutBytes.size())->data(), f.lutBytes.data(), f.lutBytes.size());
    const auto& cam0 = f.rig.cameras[0];
    const std::uint32_t camStride = (std::uint32_t(cam0.width) * 6 + 63) / 64 * 64;
    std::vector<std::uint64_t> bases;
    for (const auto& src : f.sources) {
        auto base = *memory.allocate(std::size_t(camStride) * src.rows, 64);
        auto bytes = *memory.map(base, std::size_t(camStride) * src.rows);
        for (int y = 0; y < src.rows; ++y)
            std::memcpy(bytes.data() + std::size_t(y) * camStride, src.ptr(y), std::size_t(src.cols) * 6);
        bases.push_back(base);
    }
    const std::uint32_t outStride = (kWidth * 3 + 63) / 64 * 64;
    auto fb0 = *memory.allocate(std::size_t(outStride) * kHeight, 64);
    auto fb1 = *memory.allocate(std::size_t(outStride) * kHeight, 64);
    std::uint32_t crc = 0;
    for (int i = 0; i < 4; ++i)
        crc |= std::uint32_t(f.lutBytes[28 + std::size_t(i)]) << (8 * i);
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::LUT_ADDR_LO::offset, std::uint32_t(lutAddr)},
        {st::LUT_SIZE::offset, std::uint32_t(f.lutBytes.size())},
        {st::LUT_CRC_EXPECTED::offset, crc},
        {st::LUT_K::offset, 2},
        {st::CAM_STRIDE::offset, camStride},
        {st::CAM_SIZE::offset, st::CAM_SIZE::WIDTH::make(std::uint32_t(cam0.width)) |
                                   st::CAM_SIZE::HEIGHT::make(std::uint32_t(cam0.height))},
        {st::OUT_WIDTH::offset, kWidth},
        {st::OUT_HEIGHT::offset, kHeight},
        {st::OUT_ADDR::offset(0), std::uint32_t(fb0)},
        {st::OUT_ADDR::offset(1), std::uint32_t(fb1)},
        {st::OUT_STRIDE::offset, outStride},
        {st::TONEMAP_CTRL::offset, st::TONEMAP_CTRL::GAMMA_ENABLE::make(1)},
        {st::TONEMAP_WHITE::offset, 0x10000},
    };
    for (const auto& [offset, value] : writes)
        (void)model.mmioWrite(offset, value);
    for (std::size_t c = 0; c < bases.size(); ++c)
        (void)model.mmioWrite(st::CAM_BASE::offset(std::uint32_t(c)), std::uint32_t(bases[c]));
    const std::uint32_t start = st::CTRL::START::make(1) | st::CTRL::BILINEAR::make(1) |
                                st::CTRL::TONEMAP_ENABLE::make(1);
    for (auto _ : state) {
        (void)model.mmioWrite(st::CTRL::offset, start);
        if (!st::STATUS::DONE::get(*model.peek("STATUS"))) {
            state.SkipWithError(model.lastError().c_str());
            break;
        }
    }
    const double pixels = double(kWidth) * kHeight;
    state.counters["Mpixel_per_s"] =
        benchmark::Counter(pixels / 1e6 * double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["bytes_per_pixel"] =
        (double(*model.peek("PERF_DDR_RD_BYTES")) + double(*model.peek("PERF_DDR_WR_BYTES"))) / pixels;
}

// What an OpenCV user does with the same LUT: per camera, float maps and a
// float weight map over the ROI it contributes to, remap, weight, accumulate.
struct OpencvMaps {
    std::vector<cv::Rect> roi;
    std::vector<cv::Mat> mapX, mapY, weight;
};

OpencvMaps& opencvMaps()
{
    static OpencvMaps m = [] {
        auto& f = fixture();
        OpencvMaps out;
        const std::size_t cameras = f.rig.cameras.size();
        std::vector<cv::Rect> box(cameras, cv::Rect(kWidth, kHeight, 0, 0));
        std::vector<int> x0(cameras, kWidth), y0(cameras, kHeight), x1(cameras, -1), y1(cameras, -1);
        for (int v = 0; v < kHeight; ++v)
            for (int u = 0; u < kWidth; ++u)
                for (int s = 0; s < f.lut.k; ++s) {
                    auto c = f.lut.at(u, v, s);
                    if (c.empty())
                        continue;
                    x0[c.camera] = std::min(x0[c.camera], u);
                    y0[c.camera] = std::min(y0[c.camera], v);
                    x1[c.camera] = std::max(x1[c.camera], u);
                    y1[c.camera] = std::max(y1[c.camera], v);
                }
        for (std::size_t c = 0; c < cameras; ++c) {
            cv::Rect r(x0[c], y0[c], std::max(x1[c] - x0[c] + 1, 1), std::max(y1[c] - y0[c] + 1, 1));
            out.roi.push_back(r);
            out.mapX.emplace_back(r.height, r.width, CV_32F, cv::Scalar(-1));
            out.mapY.emplace_back(r.height, r.width, CV_32F, cv::Scalar(-1));
            out.weight.emplace_back(r.height, r.width, CV_32FC3, cv::Scalar::all(0));
        }
        for (int v = 0; v < kHeight; ++v)
            for (int u = 0; u < kWidth; ++u)
                for (int s = 0; s < f.lut.k; ++s) {
                    auto c = f.lut.at(u, v, s);
                    if (c.empty())
                        continue;
                    const auto& r = out.roi[c.camera];
                    out.mapX[c.camera].at<float>(v - r.y, u - r.x) = float(c.sourceX());
                    out.mapY[c.camera].at<float>(v - r.y, u - r.x) = float(c.sourceY());
                    const float w = float(c.weightValue() * c.gainValue() / 959.0);
                    out.weight[c.camera].at<cv::Vec3f>(v - r.y, u - r.x) = cv::Vec3f(w, w, w);
                }
        return out;
    }();
    return m;
}

void baseline(benchmark::State& state)
{
    auto& f = fixture();
    auto& maps = opencvMaps();
    cv::Mat panorama(kHeight, kWidth, CV_32FC3), out8;
    cv::Mat warped, warpedF;
    for (auto _ : state) {
        panorama.setTo(cv::Scalar::all(0));
        for (std::size_t c = 0; c < maps.roi.size(); ++c) {
            cv::remap(f.sources[c], warped, maps.mapX[c], maps.mapY[c], cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT);
            warped.convertTo(warpedF, CV_32FC3, 1.0, -64.0);
            cv::Mat roi = panorama(maps.roi[c]);
            roi += warpedF.mul(maps.weight[c]);
        }
        panorama.convertTo(out8, CV_8UC3, 255.0);
        benchmark::DoNotOptimize(out8.data);
    }
    state.counters["Mpixel_per_s"] = benchmark::Counter(
        double(kWidth) * kHeight / 1e6 * double(state.iterations()), benchmark::Counter::kIsRate);
}

void copyOurs(benchmark::State& state)
{
    std::vector<std::uint8_t> a(std::size_t(256) << 20, 1), b(a.size());
    for (auto _ : state) {
        std::memcpy(b.data(), a.data(), a.size());
        benchmark::DoNotOptimize(b.data());
    }
    // Read + write of 256 MiB per iteration.
    state.counters["GB_per_s"] = benchmark::Counter(2.0 * double(a.size()) / 1e9 * double(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}

void copyBaseline(benchmark::State& state)
{
    std::vector<std::uint8_t> a(std::size_t(256) << 20, 1), b(a.size());
    for (auto _ : state) {
        std::copy(a.begin(), a.end(), b.begin());
        benchmark::DoNotOptimize(b.data());
    }
    state.counters["GB_per_s"] = benchmark::Counter(2.0 * double(a.size()) / 1e9 * double(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}

const bool registered = [] {
    bench::registerPair("stitch.ring8_k2_4096x2048", "OpenCV remap + weighted accumulate", ours,
                        baseline, benchmark::kMillisecond);
    bench::registerPair("memory.copy_256MiB", "std::copy", copyOurs, copyBaseline,
                        benchmark::kMillisecond);
    return true;
}();

} // namespace

BENCHMARK_MAIN();
