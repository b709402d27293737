// A kernel-delivered frame into the stitcher's input layout: what a PL camera
// receiver (camrx) writes into its DDR ring, so the stitcher reads a camera
// behind libcamera/V4L2 exactly like one behind the PL.
//
// The stitcher reads RGB48: per pixel three little-endian 16-bit samples
// (R, G, B) holding 10-bit linear codes, lines `stride` bytes apart.
//  - SRGGB10 is demosaiced with the receiver's bilinear RGGB filter (the same
//    arithmetic, so both paths give the same pixels for the same raw frame).
//  - YUYV and NV12 (BT.601 limited range) and RGB888 become RGB and are
//    scaled from 8 to 10 bits. They are already gamma-encoded and
//    white-balanced by the ISP, so they are not linear like raw codes.
//
// The statistics are the receiver's (STAT_MEAN, STAT_CLIP_*, HIST): they are
// taken over the raw samples. For formats that are not raw, the sample of the
// RGGB colour filter at each position stands in for the raw sample.
//
// Zero-copy is not done. The stitcher would have to read the V4L2/libcamera
// dmabuf in place, which needs the buffer's bus address (a dmabuf imported
// through u-dma-buf or a DMA-BUF heap with a known physical address) and the
// RGB48 layout. Raw CSI-2 buffers are neither, so frames are copied and converted.
#pragma once

#include "camhead/capture/source.hpp"

#include <array>
#include <cstdint>
#include <span>

namespace camhead::capture {

struct ImportStatistics {
    double mean = 0; // codes, in the receiver's 1/16 fixed point
    std::uint32_t clipHigh = 0;
    std::uint32_t clipLow = 0;
    std::array<std::uint32_t, 64> histogram{}; // six most significant bits of the 10-bit codes
};

// The receiver's clip thresholds (the STAT_CLIP_THRESH the camrx driver programs by
// default, drivers::CamrxConfig), so both paths give the exposure controller the same numbers.
struct ClipThresholds {
    std::uint32_t low = 80;
    std::uint32_t high = 1015;
};

// Bytes of one RGB48 line of `width` pixels, rounded up to 64 (the receiver's minimum stride).
std::size_t rgb48Stride(int width);

// Converts `frame`, laid out as `format`, into `out` (RGB48, `outStride`
// bytes per line, at least format.height lines). Errors name the problem:
// a frame shorter than its format, an output too small.
Result<ImportStatistics> importFrame(const Frame& frame, const StreamFormat& format, std::span<std::uint8_t> out,
                                     std::size_t outStride, const ClipThresholds& clip = {});

} // namespace camhead::capture
