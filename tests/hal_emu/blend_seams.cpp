// Seam visibility of the stitcher's blend modes on the shared 360-degree photo (issue #21
// item 2): the ring at 1/DIVISOR size views the photo with every camera's sensitivity off by
// up to +-GAIN % (seeded: the mismatch a real head has before photometric calibration), and
// the stitcher model blends it with feather, Gaussian and multi-band weights. Against the photo
// itself on the panorama grid, in covered pixels: PSNR, and the spurious gradient at the
// seams (mean |d/du out - d/du photo| over the horizontal pixel pairs where the strongest
// camera changes) next to the same figure away from them. Run by hand, not by ctest:
//   build/tests/hal_emu/blend_seams [--seeds N] [--gain PERCENT] [--divisor D] [--width W]
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "view_quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace camhead;
namespace st = regs::panohead::stitcher;

namespace {

using test::photoAt; // the photo in a direction, bilinear (view_quality.hpp)

struct Figures {
    double psnr = 0, seam = 0, elsewhere = 0;
};

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    int seeds = 5, divisor = 4, width = 1024;
    std::string dump; // --dump DIR: the first seed's panoramas and the photo as PNGs
    double gainPercent = 5;
    double rotationDeg = 0; // --rotation-deg: the cameras render through a truth rig turned this much
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&] { return test::optionValue(argc, argv, i); };
        if (a == "--seeds")
            seeds = std::atoi(next());
        else if (a == "--gain")
            gainPercent = std::atof(next());
        else if (a == "--divisor")
            divisor = std::atoi(next());
        else if (a == "--width")
            width = std::atoi(next());
        else if (a == "--rotation-deg")
            rotationDeg = std::atof(next());
        else if (a == "--dump")
            dump = next();
        else {
            std::fprintf(stderr, "usage: %s [--seeds N] [--gain PERCENT] [--divisor D] [--width W] [--rotation-deg D] [--dump DIR]\n", argv[0]);
            return 2;
        }
    }
    if (seeds < 1 || divisor < 1 || width < 16 || width % 2 || !(gainPercent >= 0 && gainPercent < 50) ||
        !(rotationDeg >= 0 && rotationDeg <= 5)) {
        std::fprintf(stderr, "blend_seams: --seeds >= 1, --divisor >= 1, an even --width >= 16, --gain 0..50, "
                             "--rotation-deg 0..5\n");
        return 2;
    }
    auto photo = image::readLinear(std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg");
    auto rig = calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/ring8-imx219.json", calib::RigFormat::camhead);
    if (!photo || !rig) {
        std::fprintf(stderr, "blend_seams: %s\n", (!photo ? photo.error() : rig.error()).describe().c_str());
        return 1;
    }
    *rig = rig->downscaled(divisor);
    for (auto& camera : rig->cameras) // no vignetting: only the gains differ
        camera.vignetting = {0, 0, 0};
    const auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, width, width / 2));
    if (!grid) {
        std::fprintf(stderr, "blend_seams: %s\n", grid.error().describe().c_str());
        return 1;
    }
    auto build = [&](lut::BlendMode blend) {
        lut::BuildOptions options;
        options.blend = blend;
        options.sigmaD = 200.0 / divisor;
        options.sigmaR = 0;
        options.threads = 2;
        auto built = lut::buildLut(*rig, *grid, options);
        auto bytes = built ? lut::serializeLut(built->lut) : Result<std::vector<std::uint8_t>>(fail(built.error()));
        if (!bytes) {
            std::fprintf(stderr, "blend_seams: %s\n", bytes.error().describe().c_str());
            std::exit(1);
        }
        return std::pair{std::move(built->lut), std::move(*bytes)};
    };
    const auto [featherLut, featherBytes] = build(lut::BlendMode::feather);
    const auto [gaussLut, gaussBytes] = build(lut::BlendMode::gaussian);
    // The photo on the panorama grid (the reference), 8-bit linear like the stitcher's output.
    std::vector<double> reference(std::size_t(grid->width()) * std::size_t(grid->height()) * 3);
    for (int v = 0; v < grid->height(); ++v)
        for (int u = 0; u < grid->width(); ++u)
            for (int c = 0; c < 3; ++c)
                reference[(std::size_t(v) * std::size_t(grid->width()) + std::size_t(u)) * 3 + std::size_t(c)] =
                    std::clamp(photoAt(*photo, *grid, grid->direction(u, v), c), 0.0, 1.0) * 255;
    struct Mode {
        const char* name;
        const std::vector<std::uint8_t>* lut;
        std::uint32_t blend, mb;
    };
    const Mode modes[] = {
        {"feather", &featherBytes, st::CTRL::BLEND::FEATHER, 0},
        {"gaussian", &gaussBytes, st::CTRL::BLEND::GAUSSIAN, 0},
        {"multiband:2", &gaussBytes, st::CTRL::BLEND::GAUSSIAN, st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(2)},
        {"multiband:4", &gaussBytes, st::CTRL::BLEND::GAUSSIAN, st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(4)},
        {"multiband:6", &gaussBytes, st::CTRL::BLEND::GAUSSIAN, st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(6)},
    };
    std::map<std::string, std::vector<Figures>> results;
    std::printf("blend_seams: ring8 at 1/%d (%dx%d sensors), %dx%d panorama, camera gains +-%.1f %%, cameras turned "
                "%.2f deg from the LUT's rig, %d seeds\n",
                divisor, rig->cameras[0].width, rig->cameras[0].height, grid->width(), grid->height(), gainPercent,
                rotationDeg, seeds);
    for (int seed = 1; seed <= seeds; ++seed) {
        std::mt19937 random{std::uint32_t(seed)};
        std::uniform_real_distribution<double> off(-gainPercent / 100, gainPercent / 100);
        // The head as built: each camera turned by rotationDeg about a seeded axis (the LUT keeps
        // the nominal rig: an uncalibrated head's misregistration).
        calib::PerturbOptions turn;
        turn.seed = std::uint64_t(seed);
        turn.rotationDeg = rotationDeg;
        turn.positionMm = turn.focalFraction = turn.principalPx = turn.distortion = turn.vignetting = 0;
        auto truth = calib::perturbRig(*rig, turn);
        if (!truth) {
            std::fprintf(stderr, "blend_seams: %s\n", truth.error().describe().c_str());
            return 1;
        }
        test::SourceFrames sources{rig->cameras[0].width, rig->cameras[0].height, {}};
        for (const auto& camera : truth->truth.cameras) {
            const double gain = 1 + off(random);
            std::vector<std::uint16_t> frame;
            frame.reserve(std::size_t(camera.width) * std::size_t(camera.height) * 3);
            for (int y = 0; y < camera.height; ++y)
                for (int x = 0; x < camera.width; ++x) {
                    const Eigen::Vector3d d = camera.unproject(Eigen::Vector2d(x, y));
                    for (int c = 0; c < 3; ++c)
                        frame.push_back(std::uint16_t(std::lround(std::clamp(photoAt(*photo, *grid, d, c) * gain, 0.0, 1.0) * 4095)));
                }
            sources.cameras.push_back(std::move(frame));
        }
        for (const Mode& mode : modes) {
            auto run = test::runStitcherModel(*mode.lut, sources, mode.blend, true, 0, mode.mb);
            if (!run.error.empty()) {
                std::fprintf(stderr, "blend_seams: %s: %s\n", mode.name, run.error.c_str());
                return 1;
            }
            if (!dump.empty() && seed == 1) {
                image::Image8 out{grid->width(), grid->height(), 3, run.pixels};
                (void)image::writePng(dump + "/" + mode.name + ".png", out);
                image::Image8 ref{grid->width(), grid->height(), 3, {}};
                for (double r : reference)
                    ref.samples.push_back(std::uint8_t(std::lround(r)));
                (void)image::writePng(dump + "/photo.png", ref);
            }
            const lut::Lut& l = mode.blend == st::CTRL::BLEND::FEATHER ? featherLut : gaussLut;
            double se = 0, seamSum = 0, otherSum = 0;
            std::size_t covered = 0, seamPairs = 0, otherPairs = 0;
            const int w = grid->width();
            for (int v = 0; v < grid->height(); ++v)
                for (int u = 0; u < w; ++u) {
                    const auto here = l.at(u, v, 0);
                    if (here.empty())
                        continue;
                    const std::size_t i = (std::size_t(v) * std::size_t(w) + std::size_t(u)) * 3;
                    for (std::size_t c = 0; c < 3; ++c) {
                        const double d = run.pixels[i + c] - reference[i + c];
                        se += d * d;
                    }
                    ++covered;
                    if (u + 1 >= w || l.at(u + 1, v, 0).empty())
                        continue;
                    // Spurious horizontal gradient of green, against the photo's own.
                    const double g = std::abs((run.pixels[i + 4] - run.pixels[i + 1]) - (reference[i + 4] - reference[i + 1]));
                    // The seam: the strongest camera changes here (the builder's selection, gaussian LUT).
                    if (gaussLut.at(u + 1, v, 0).camera != gaussLut.at(u, v, 0).camera) {
                        seamSum += g;
                        ++seamPairs;
                    } else {
                        otherSum += g;
                        ++otherPairs;
                    }
                }
            const double mse = se / double(std::max<std::size_t>(covered * 3, 1));
            results[mode.name].push_back({10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-12)),
                                          seamSum / double(std::max<std::size_t>(seamPairs, 1)),
                                          otherSum / double(std::max<std::size_t>(otherPairs, 1))});
        }
    }
    std::printf("  mode          PSNR dB (median, min)   seam gradient error, codes (median, max)   elsewhere (median)\n");
    for (const Mode& mode : modes) {
        const auto& r = results[mode.name];
        std::vector<double> psnr, seam, other;
        for (const auto& f : r) {
            psnr.push_back(f.psnr);
            seam.push_back(f.seam);
            other.push_back(f.elsewhere);
        }
        std::printf("  %-12s  %7.2f  %7.2f              %7.3f  %7.3f                           %7.3f\n", mode.name,
                    median(psnr), *std::min_element(psnr.begin(), psnr.end()), median(seam),
                    *std::max_element(seam.begin(), seam.end()), median(other));
    }
    return 0;
}
