// A stitcher LUT in memory: header fields and K packed contributions per output pixel.
#pragma once

#include "camhead/lut/panorama_grid.hpp"
#include "camhead/regs/lut_format.hpp" // generated from fpga-bitstreams/panohead/lut-header.json

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace camhead::lut {

// Storage for big tables: blocks from 4 MiB up are 2 MiB aligned and, on
// Linux, advised onto transparent huge pages, so that first touching a
// 134 MB LUT takes 64 page faults rather than 32768. The last such block
// freed is kept (its pages advised MADV_FREE) and handed to the next
// allocation of the same size, so that a rebuild does not fault it in again.
void* allocateTable(std::size_t bytes);
void freeTable(void* block, std::size_t bytes) noexcept;

// std::allocator, except that resize() and the size constructor leave trivial
// values default-initialized (that is, unwritten) instead of zero-filled: the
// builder writes every entry of a LUT once, in parallel, and a serial zero
// fill of 134 MB (4096 x 2048, K = 2) beforehand cost a fifth of its time.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() noexcept = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept
    {
    }
    T* allocate(std::size_t n) { return static_cast<T*>(allocateTable(n * sizeof(T))); }
    void deallocate(T* p, std::size_t n) noexcept { freeTable(p, n * sizeof(T)); }
    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>)
    {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args)
    {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
    friend bool operator==(const DefaultInitAllocator&, const DefaultInitAllocator&) noexcept
    {
        return true;
    }
};

// The packed contributions of a LUT (see Lut::entries).
using EntryVector = std::vector<std::uint64_t, DefaultInitAllocator<std::uint64_t>>;

enum class BlendMode : std::uint8_t { nearest = 0, feather = 1, gaussian = 2 };

std::string_view blendModeName(BlendMode mode);
std::optional<BlendMode> blendModeFromName(std::string_view name);

// One contribution (camera, subpixel source position, weight, vignetting
// gain) as the 64-bit little-endian word of lut-format.md:
//   bits  0..15 x       u12.4 source pixels (pixel centres at integers)
//   bits 16..31 y       u12.4
//   bits 32..37 camera  index into the camera table, 63 = empty slot
//   bit  38     range   adaptive Gaussian: apply the sigma_r range term to this pixel
//   bits 39..53 weight  u1.14, the weights of a covered pixel sum to exactly 16384
//   bits 54..63 gain    u2.8 correction gain: vignetting 1/V over the camera's rig gain
//                       (calib::Camera::correctionGain), clamped at kMaxGain
struct Contribution {
    static constexpr int kPositionFracBits = 4;
    static constexpr int kWeightFracBits = 14;
    static constexpr int kGainFracBits = 8;
    static constexpr std::uint32_t kWeightOne = 1u << kWeightFracBits;
    static constexpr std::uint8_t kEmptyCamera = 63;
    static constexpr std::uint32_t kMaxPosition = 0xffff;
    static constexpr std::uint32_t kMaxGain = 0x3ff;

    std::uint16_t x = 0;
    std::uint16_t y = 0;
    std::uint8_t camera = kEmptyCamera;
    bool rangeTerm = false;
    std::uint16_t weight = 0;
    std::uint16_t gain = 0;

    bool empty() const { return camera == kEmptyCamera; }
    double sourceX() const { return x / double(1 << kPositionFracBits); }
    double sourceY() const { return y / double(1 << kPositionFracBits); }
    double weightValue() const { return weight / double(kWeightOne); }
    double gainValue() const { return gain / double(1 << kGainFracBits); }

    // The entry word of fpga-bitstreams/panohead/lut-header.json (generated lutfmt::entry).
    std::uint64_t pack() const
    {
        namespace e = lutfmt::entry;
        return e::X::make(x) | e::Y::make(y) | e::CAMERA::make(camera) | e::RANGE::make(rangeTerm ? 1 : 0) |
               e::WEIGHT::make(weight) | e::GAIN::make(gain);
    }
    static Contribution unpack(std::uint64_t word);
};

// One source camera as the LUT's camera table records it.
struct LutCamera {
    std::string id; // at most kMaxIdBytes
    std::uint16_t width = 0;
    std::uint16_t height = 0;
    std::uint32_t pixels = 0; // output pixels it contributes to (non-zero weight)

    static constexpr std::size_t kMaxIdBytes = 19;
};

class Lut {
public:
    GridParams grid;
    int k = 1;
    BlendMode blend = BlendMode::gaussian;
    double sigmaD = 0;              // source pixels, u16.16 in the file
    double sigmaR = 0;              // fraction of full scale, u0.16
    double confidenceThreshold = 0; // on omega . t, u0.16
    std::uint64_t calibrationHash = 0;
    std::vector<LutCamera> cameras;
    // width * height * k words, row-major, strongest contribution first.
    // resize() leaves new words unwritten (DefaultInitAllocator): write them all.
    EntryVector entries;

    std::size_t pixelCount() const { return std::size_t(grid.width) * std::size_t(grid.height); }
    Contribution at(int u, int v, int slot) const
    {
        return Contribution::unpack(entries[(std::size_t(v) * std::size_t(grid.width) +
                                             std::size_t(u)) * std::size_t(k) + std::size_t(slot)]);
    }
};

} // namespace camhead::lut
