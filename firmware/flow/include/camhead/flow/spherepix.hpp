// Flow on the sphere: Spherepix-style patches (locally orthonormal grids) vs the equirectangular image.
#pragma once

#include "camhead/flow/flow_filter.hpp"

#include <array>
#include <optional>

namespace camhead::flow {

struct Vec3 {
    double x = 0, y = 0, z = 0;
};

// Equirectangular convention of the project: pixel centre (x + 0.5, y + 0.5),
// longitude -pi..pi left to right, latitude +pi/2 (z up) at the top row.
Vec3 equirectDirection(double x, double y, int width, int height);
void equirectPixel(const Vec3& d, int width, int height, double& x, double& y);

// Where the scene point now seen in direction d was one frame ago, from a
// flow computed on the equirectangular image (longitude wraps).
Vec3 equirectPreviousDirection(const FlowField& flow, const Vec3& d);

// Six gnomonic patches around the cube axes, each `size` x `size` pixels over
// `fovDegrees` (> 90, so neighbours overlap): on each the pixel grid is close
// to orthonormal on the sphere and has no pole, unlike the equirectangular
// image. Every frame is resampled (bilinear) from an equirectangular grey
// image onto the patches and each patch runs its own streaming flow filter.
// Overlaps are reconciled by answering for a direction from the patch whose
// centre is nearest (the cube face the direction falls on), where the
// patch's flow is furthest from its borders.
class SpherePatches {
public:
    static Result<SpherePatches> create(int size, double fovDegrees, const Params& params);

    // One equirectangular 8-bit grey frame.
    Status push(std::span<const std::uint8_t> equirect, int width, int height);

    // Where the scene point now seen in direction d was one frame ago.
    Vec3 previousDirection(const Vec3& d) const;

    int size() const { return size_; }

private:
    struct Patch {
        Vec3 forward, right, up;
        std::optional<FlowFilter> filter;
    };
    SpherePatches(int size, double tanHalf) : size_(size), tanHalf_(tanHalf) {}
    Vec3 patchDirection(const Patch& p, double x, double y) const;
    std::size_t faceOf(const Vec3& d) const;

    int size_;
    double tanHalf_;
    std::array<Patch, 6> patches_;
    std::vector<std::uint8_t> scratch_;
};

} // namespace camhead::flow
