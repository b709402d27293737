// LUT v2 (mesh) against v1 on the shared photo (issue #19 item 1): ring8 looking at
// pannellum_examplepano.jpg, the panorama stitched by the stitcher golden model
// (hal/emu StitcherModel) once from the v1 LUT and once from the v1 records the v2 mesh
// decodes to (expandMeshTile, the datapath's arithmetic); PSNR of each against the photo
// sampled at the panorama's directions, and of v2 against v1. Run by hand, not by ctest
// (renders 8 sensors): build/tests/lut/lut_mesh_psnr [DIVISOR=2] [PANORAMA_WIDTH=2048]
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_mesh.hpp"
#include "camhead/lut/lut_file.hpp"
#include "view_quality.hpp"

#include <cstdio>
#include <cstdlib>

using namespace camhead;

int main(int argc, char** argv)
{
    const int divisor = argc > 1 ? std::atoi(argv[1]) : 2;
    const int width = argc > 2 ? std::atoi(argv[2]) : 2048;
    if (divisor < 1 || divisor > 16 || width < 64 || width > 8192) {
        std::fprintf(stderr, "usage: lut_mesh_psnr [DIVISOR 1..16] [PANORAMA_WIDTH 64..8192]\n");
        return 2;
    }
    auto photo = image::readLinear(std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg");
    auto rig = calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/ring8-imx219.json", calib::RigFormat::camhead);
    if (!photo || !rig) {
        std::fprintf(stderr, "lut_mesh_psnr: %s\n", (!photo ? photo.error() : rig.error()).describe().c_str());
        return 1;
    }
    const calib::Rig head = rig->downscaled(divisor);
    auto sphere = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, photo->width, photo->height));
    auto pano = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, width, width / 2));
    if (!sphere || !pano)
        return 1;
    const auto sources = test::renderSources(head, *photo, *sphere);

    lut::BuildOptions options;
    options.sigmaD = 200.0 / divisor;
    options.threads = 2;
    auto v1 = lut::buildLut(head, *pano, options);
    if (!v1)
        return std::fprintf(stderr, "lut_mesh_psnr: %s\n", v1.error().describe().c_str()), 1;
    auto mesh = lut::buildMeshLut(head, *pano, options, lut::MeshOptions{}, v1->lut);
    if (!mesh)
        return std::fprintf(stderr, "lut_mesh_psnr: %s\n", mesh.error().describe().c_str()), 1;
    auto meshBytes = lut::serializeMeshLut(mesh->mesh);
    auto v1Bytes = lut::serializeLut(v1->lut);
    if (!meshBytes || !v1Bytes)
        return 1;
    // What the stitcher streams from a v2 file: the file read back, decoded to v1 records.
    auto parsed = lut::parseMeshLut(*meshBytes, "v2");
    if (!parsed)
        return std::fprintf(stderr, "lut_mesh_psnr: %s\n", parsed.error().describe().c_str()), 1;
    auto decodedBytes = lut::serializeLut(lut::decodeMeshLut(*parsed));
    if (!decodedBytes)
        return 1;
    namespace st = regs::panohead::stitcher;
    const auto a = test::runStitcherModel(*v1Bytes, sources, st::CTRL::BLEND::GAUSSIAN, true);
    const auto b = test::runStitcherModel(*decodedBytes, sources, st::CTRL::BLEND::GAUSSIAN, true);
    if (!a.error.empty() || !b.error.empty())
        return std::fprintf(stderr, "lut_mesh_psnr: %s%s\n", a.error.c_str(), b.error.c_str()), 1;
    // Covered pixels (v1 has a contribution), RGB, 8-bit linear codes.
    double seV1 = 0, seV2 = 0, seBetween = 0;
    std::size_t count = 0, differing = 0;
    for (int v = 0; v < pano->height(); ++v)
        for (int u = 0; u < pano->width(); ++u) {
            if (v1->lut.at(u, v, 0).empty())
                continue;
            const Eigen::Vector3d d = pano->direction(u, v);
            for (int c = 0; c < 3; ++c) {
                const std::size_t i = (std::size_t(v) * std::size_t(pano->width()) + std::size_t(u)) * 3 + std::size_t(c);
                const double ref = std::clamp(test::photoAt(*photo, *sphere, d, c), 0.0, 1.0) * 255;
                seV1 += (a.pixels[i] - ref) * (a.pixels[i] - ref);
                seV2 += (b.pixels[i] - ref) * (b.pixels[i] - ref);
                seBetween += double(a.pixels[i] - b.pixels[i]) * double(a.pixels[i] - b.pixels[i]);
                differing += a.pixels[i] != b.pixels[i];
            }
            ++count;
        }
    auto psnr = [&](double se) { return 10 * std::log10(255.0 * 255.0 / std::max(se / double(count * 3), 1e-12)); };
    const double pixels = double(pano->width()) * double(pano->height());
    std::printf("lut_mesh_psnr: ring8 at 1/%d (%dx%d sensors), %dx%d equirect panorama, Gaussian K=2, bilinear\n",
                divisor, head.cameras[0].width, head.cameras[0].height, pano->width(), pano->height());
    std::printf("  v1: %zu bytes (%.3f B/px)   v2: %zu bytes (%.3f B/px), mesh position error max %.4f p99 %.4f px\n",
                v1Bytes->size(), double(v1Bytes->size()) / pixels, meshBytes->size(), double(meshBytes->size()) / pixels,
                mesh->stats.position.max, mesh->stats.position.p99);
    std::printf("  PSNR against the photo: v1 %.3f dB, v2 %.3f dB (v2 - v1 %+.3f dB); v2 against v1 %.2f dB, "
                "%zu of %zu channel values differ\n",
                psnr(seV1), psnr(seV2), psnr(seV2) - psnr(seV1), psnr(seBetween), differing, count * 3);
    return 0;
}
