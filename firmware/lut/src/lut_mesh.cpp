// LUT format v2 (mesh): builder with per-pixel proof against the camera model, the datapath's
// fixed-point decoder, writer and verifying reader. fpga-bitstreams/panohead/lut-format.md, "Format v2".
#include "camhead/lut/lut_mesh.hpp"

#include "camhead/base/crc32.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/lut/lut_file.hpp"

#include <algorithm>
#include <bit>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

namespace camhead::lut {

namespace {

using F = MeshFormat;

// ---- little-endian helpers -------------------------------------------------------------
void put16(std::uint8_t* p, std::uint32_t v) { p[0] = std::uint8_t(v); p[1] = std::uint8_t(v >> 8); }
void put24(std::uint8_t* p, std::uint32_t v) { put16(p, v); p[2] = std::uint8_t(v >> 16); }
void put32(std::uint8_t* p, std::uint32_t v) { put16(p, v); put16(p + 2, v >> 16); }
void put64(std::uint8_t* p, std::uint64_t v) { put32(p, std::uint32_t(v)); put32(p + 4, std::uint32_t(v >> 32)); }
std::uint32_t get16(const std::uint8_t* p) { return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8; }
std::uint32_t get32(const std::uint8_t* p) { return get16(p) | get16(p + 2) << 16; }
std::uint64_t get64(const std::uint8_t* p) { return get32(p) | std::uint64_t(get32(p + 4)) << 32; }
std::int32_t getS24(const std::uint8_t* p)
{
    const std::uint32_t raw = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16;
    return std::int32_t(raw << 8) >> 8; // sign-extend 24 bits
}

std::size_t headerBytesFor(std::size_t cameras)
{
    return (F::kFixedHeaderBytes + F::kCameraRecordBytes * cameras + 63) / 64 * 64;
}

// Round half away from zero of a / b, b > 0.
std::int64_t divRound(std::int64_t a, std::int64_t b)
{
    return a >= 0 ? (2 * a + b) / (2 * b) : -((-2 * a + b) / (2 * b));
}

// The cubic Lagrange coefficients (s1.14) of pixel i of a leaf edge of n + 1 pixels, nodes at
// pixel offsets 0, n/3, 2n/3, n (lut-format.md): with s = 3i, c_j = round(16384 N_j / D_j),
// j = 0, 2, 3, and c_1 = 16384 - c_0 - c_2 - c_3 (the sum exactly 1.0).
std::array<std::int32_t, 4> coefficients(int i, int n)
{
    if (n == 0)
        return {1 << F::kCoefficientFracBits, 0, 0, 0};
    const std::int64_t s = 3 * i, m = n, one = 1 << F::kCoefficientFracBits;
    const std::int64_t n3 = m * m * m;
    const std::int64_t c0 = divRound(-one * (s - m) * (s - 2 * m) * (s - 3 * m), 6 * n3);
    const std::int64_t c2 = divRound(-one * s * (s - m) * (s - 3 * m), 2 * n3);
    const std::int64_t c3 = divRound(one * s * (s - m) * (s - 2 * m), 6 * n3);
    return {std::int32_t(c0), std::int32_t(one - c0 - c2 - c3), std::int32_t(c2), std::int32_t(c3)};
}

// A leaf's stored channels at one pixel and slot, after interpolation.
struct Decoded {
    std::int32_t x = 0, y = 0, gain = 0, weight = 0, confidence = 0;
};

struct LeafView {
    int slots = 0;
    std::array<std::uint8_t, F::kMaxSlots> cameras{};
    const std::uint8_t* nodes = nullptr; // slots x 16 x 12 bytes
};

constexpr int kChannels = 5;

void nodeChannels(const std::uint8_t* node, std::array<std::int32_t, kChannels>& out)
{
    out[0] = getS24(node);
    out[1] = getS24(node + 3);
    out[2] = std::int32_t(get16(node + 6));
    out[3] = std::int32_t(get16(node + 8));
    out[4] = std::int32_t(std::int16_t(get16(node + 10)));
}

std::int32_t roundShift(std::int64_t sum)
{
    return std::int32_t((sum + (std::int64_t(1) << (F::kCoefficientFracBits - 1))) >> F::kCoefficientFracBits);
}

// The datapath's interpolation of a w x h leaf: out[(j * w + i) * slots + s]. First pass along
// the columns for each of the 4 node rows (rounded back to the node format), then along the rows.
void interpolateLeaf(const LeafView& leaf, int w, int h, std::vector<Decoded>& out)
{
    out.resize(std::size_t(w) * std::size_t(h) * std::size_t(leaf.slots));
    std::vector<std::array<std::int32_t, 4>> cu(static_cast<std::size_t>(w)), cv(static_cast<std::size_t>(h));
    for (int i = 0; i < w; ++i)
        cu[std::size_t(i)] = coefficients(i, w - 1);
    for (int j = 0; j < h; ++j)
        cv[std::size_t(j)] = coefficients(j, h - 1);
    // rows[(a * w + i) * kChannels + ch]
    std::vector<std::int32_t> rows(std::size_t(4 * w * kChannels));
    for (int s = 0; s < leaf.slots; ++s) {
        std::array<std::array<std::array<std::int32_t, kChannels>, 4>, 4> node{};
        for (int a = 0; a < 4; ++a)
            for (int b = 0; b < 4; ++b)
                nodeChannels(leaf.nodes + (std::size_t(s) * F::kNodesPerSlot + std::size_t(a * 4 + b)) * F::kNodeBytes,
                             node[std::size_t(a)][std::size_t(b)]);
        for (int a = 0; a < 4; ++a)
            for (int i = 0; i < w; ++i) {
                const auto& c = cu[std::size_t(i)];
                for (int ch = 0; ch < kChannels; ++ch) {
                    std::int64_t sum = 0;
                    for (int b = 0; b < 4; ++b)
                        sum += std::int64_t(c[std::size_t(b)]) * node[std::size_t(a)][std::size_t(b)][std::size_t(ch)];
                    rows[(std::size_t(a) * std::size_t(w) + std::size_t(i)) * kChannels + std::size_t(ch)] = roundShift(sum);
                }
            }
        for (int j = 0; j < h; ++j) {
            const auto& c = cv[std::size_t(j)];
            for (int i = 0; i < w; ++i) {
                std::array<std::int32_t, kChannels> value{};
                for (int ch = 0; ch < kChannels; ++ch) {
                    std::int64_t sum = 0;
                    for (int a = 0; a < 4; ++a)
                        sum += std::int64_t(c[std::size_t(a)]) *
                               rows[(std::size_t(a) * std::size_t(w) + std::size_t(i)) * kChannels + std::size_t(ch)];
                    value[std::size_t(ch)] = roundShift(sum);
                }
                out[(std::size_t(j) * std::size_t(w) + std::size_t(i)) * std::size_t(leaf.slots) + std::size_t(s)] =
                    {value[0], value[1], value[2], value[3], value[4]};
            }
        }
    }
}

// A used node's position bound (the reader's): within a sensor size of its camera's sensor.
bool nodeInBounds(long x, long y, const MeshCamera& camera)
{
    const long wx = long(camera.width) << F::kPositionFracBits, wy = long(camera.height) << F::kPositionFracBits;
    return x >= -wx && x <= 2 * wx && y >= -wy && y <= 2 * wy && std::abs(x) <= F::kPositionLimit &&
           std::abs(y) <= F::kPositionLimit;
}

bool slotValid(const Decoded& d, const MeshCamera& camera)
{
    return d.confidence > camera.coneLimit && d.x >= 0 && d.y >= 0 &&
           d.x <= (std::int32_t(camera.width) - 1) << F::kPositionFracBits &&
           d.y <= (std::int32_t(camera.height) - 1) << F::kPositionFracBits;
}

// One pixel's decoded slots into K v1 words (lut-format.md, "Selection and weights").
void pixelWords(const MeshLut& mesh, const LeafView& leaf, const Decoded* slots, std::uint64_t* out,
                std::int32_t* positions)
{
    const std::uint64_t empty = Contribution().pack();
    std::fill(out, out + mesh.k, empty);
    if (positions)
        std::fill(positions, positions + 2 * mesh.k, 0);
    std::array<int, F::kMaxSlots> order{};
    int valid = 0;
    for (int s = 0; s < leaf.slots; ++s)
        if (slotValid(slots[s], mesh.cameras[leaf.cameras[std::size_t(s)]]))
            order[std::size_t(valid++)] = s;
    if (valid == 0)
        return;
    auto weightOf = [&](int s) { return std::max(slots[s].weight, 0); };
    // Strongest first; equal weights keep slot order (a stable insertion sort).
    for (int a = 1; a < valid; ++a)
        for (int b = a; b > 0 && weightOf(order[std::size_t(b)]) > weightOf(order[std::size_t(b - 1)]); --b)
            std::swap(order[std::size_t(b)], order[std::size_t(b - 1)]);
    int kept = mesh.blend == BlendMode::nearest ? 1 : std::min(valid, mesh.k);
    std::uint32_t total = 0;
    for (int j = 0; j < kept; ++j)
        total += std::uint32_t(weightOf(order[std::size_t(j)]));
    std::array<std::uint32_t, F::kMaxSlots> q{};
    if (total == 0) {
        kept = 1;
        q[0] = Contribution::kWeightOne;
    } else {
        std::uint32_t rest = 0;
        for (int j = 1; j < kept; ++j) {
            q[std::size_t(j)] = std::uint32_t((std::uint64_t(weightOf(order[std::size_t(j)])) << 14) / total);
            rest += q[std::size_t(j)];
        }
        q[0] = Contribution::kWeightOne - rest;
    }
    std::int32_t best = std::numeric_limits<std::int32_t>::min();
    for (int j = 0; j < kept; ++j)
        best = std::max(best, slots[order[std::size_t(j)]].confidence);
    const std::uint32_t threshold16 = std::uint32_t(std::lround(mesh.confidenceThreshold * 65536));
    const bool range = mesh.blend == BlendMode::gaussian && std::int64_t(2) * best < std::int64_t(threshold16);
    int slot = 0;
    for (int j = 0; j < kept; ++j) {
        if (q[std::size_t(j)] == 0)
            continue;
        const Decoded& d = slots[order[std::size_t(j)]];
        Contribution c;
        c.camera = leaf.cameras[std::size_t(order[std::size_t(j)])];
        c.x = std::uint16_t((d.x + 32) >> 6);
        c.y = std::uint16_t((d.y + 32) >> 6);
        c.weight = std::uint16_t(q[std::size_t(j)]);
        c.rangeTerm = range;
        c.gain = std::uint16_t(std::min<std::int32_t>((std::max(d.gain, 0) + 8) >> 4, std::int32_t(Contribution::kMaxGain)));
        out[slot] = c.pack();
        if (positions) {
            positions[2 * slot] = d.x;
            positions[2 * slot + 1] = d.y;
        }
        ++slot;
    }
}

// Walks one record tree; calls leafFn(view, u0, v0, w, h) per leaf. Returns the bytes after
// it, or nullptr on a malformed record (with `error` set). Used by the reader (checked) and
// the decoder (on checked bytes).
template <class LeafFn>
const std::uint8_t* walk(const std::uint8_t* p, const std::uint8_t* end, int u0, int v0, int w, int h,
                         const MeshLut& mesh, std::string& error, LeafFn&& leafFn)
{
    if (end - p < std::ptrdiff_t(F::kRecordHeaderBytes)) {
        error = "truncated record";
        return nullptr;
    }
    const std::uint8_t kind = p[0];
    if (kind == 1) {
        if (w < 2 || h < 2) {
            error = "split of a " + std::to_string(w) + "x" + std::to_string(h) + " leaf";
            return nullptr;
        }
        for (std::size_t i = 1; i < F::kRecordHeaderBytes; ++i)
            if (p[i] != 0) {
                error = "split reserved bytes 1..7 are not zero";
                return nullptr;
            }
        const int lw = (w + 1) / 2, th = (h + 1) / 2;
        p += F::kRecordHeaderBytes;
        const std::array<std::array<int, 4>, 4> children{{{u0, v0, lw, th},
                                                          {u0 + lw, v0, w - lw, th},
                                                          {u0, v0 + th, lw, h - th},
                                                          {u0 + lw, v0 + th, w - lw, h - th}}};
        for (const auto& c : children) {
            p = walk(p, end, c[0], c[1], c[2], c[3], mesh, error, leafFn);
            if (!p)
                return nullptr;
        }
        return p;
    }
    if (kind != 0) {
        error = "record kind " + std::to_string(kind) + " is neither leaf (0) nor split (1)";
        return nullptr;
    }
    LeafView leaf;
    leaf.slots = p[1];
    if (leaf.slots > F::kMaxSlots) {
        error = "leaf with " + std::to_string(leaf.slots) + " slots (at most 4)";
        return nullptr;
    }
    for (int s = 0; s < F::kMaxSlots; ++s) {
        leaf.cameras[std::size_t(s)] = p[2 + s];
        const bool used = s < leaf.slots;
        if (used ? p[2 + s] >= mesh.cameras.size() : p[2 + s] != Contribution::kEmptyCamera) {
            error = "leaf slot " + std::to_string(s) + " names camera " + std::to_string(p[2 + s]) +
                    (used ? " beyond the camera table" : " in an unused slot (63 expected)");
            return nullptr;
        }
    }
    if (p[6] != 0 || p[7] != 0) {
        error = "leaf reserved bytes are not zero";
        return nullptr;
    }
    const std::size_t nodeBytes = std::size_t(leaf.slots) * F::kNodesPerSlot * F::kNodeBytes;
    p += F::kRecordHeaderBytes;
    if (std::size_t(end - p) < nodeBytes) {
        error = "truncated leaf nodes";
        return nullptr;
    }
    leaf.nodes = p;
    if (!leafFn(leaf, u0, v0, w, h))
        return nullptr;
    return p + nodeBytes;
}

// ---- builder ----------------------------------------------------------------------------

struct CameraModel {
    const calib::Camera* camera = nullptr;
    Eigen::Vector3d axis;
    double halfFov = 0, cosHalfFov = 0, focal = 0;
};

class MeshBuilder {
public:
    MeshBuilder(const calib::Rig& rig, const PanoramaGrid& grid, const MeshOptions& options, const Lut& reference,
                MeshLut& mesh)
        : grid_(grid), options_(options), reference_(reference), mesh_(mesh)
    {
        for (const auto& camera : rig.cameras)
            cameras_.push_back({&camera, camera.opticalAxis(), camera.fovRadians / 2,
                                std::cos(camera.fovRadians / 2), 0.5 * (camera.fx + camera.fy)});
    }

    // Raw v1 weight (lut_builder.hpp): gaussian as its log, feather in source pixels, nearest omega . t.
    double rawWeight(const CameraModel& m, double confidence, const Eigen::Vector2d& p) const
    {
        switch (mesh_.blend) {
        case BlendMode::nearest: return std::max(confidence, 0.0);
        case BlendMode::feather: {
            const auto& cam = *m.camera;
            const double border = std::min({p.x(), p.y(), cam.width - 1 - p.x(), cam.height - 1 - p.y()});
            const double cone = m.focal * (m.halfFov - std::acos(std::clamp(confidence, -1.0, 1.0)));
            return std::max(0.0, std::min(border, cone));
        }
        case BlendMode::gaussian: {
            const double sine2 = std::max(0.0, 1 - confidence * confidence);
            const double r = confidence >= 0 ? m.focal * std::sqrt(sine2) : m.focal * (2 - std::sqrt(sine2));
            return -r * r / (2 * mesh_.sigmaD * mesh_.sigmaD);
        }
        }
        return 0;
    }

    // Encodes the leaf (u0, v0, w, h) with `cams` into `out`; returns whether every pixel passed.
    bool encodeLeaf(int u0, int v0, int w, int h, const std::vector<int>& cams, std::vector<std::uint8_t>& out,
                    std::uint64_t& failed) const
    {
        const std::size_t start = out.size();
        out.resize(start + F::kRecordHeaderBytes + cams.size() * F::kNodesPerSlot * F::kNodeBytes, 0);
        std::uint8_t* rec = out.data() + start;
        rec[0] = 0;
        rec[1] = std::uint8_t(cams.size());
        for (int s = 0; s < F::kMaxSlots; ++s)
            rec[2 + s] = s < int(cams.size()) ? std::uint8_t(cams[std::size_t(s)]) : Contribution::kEmptyCamera;
        // Nodes: exact projections at the 4 x 4 node coordinates.
        struct Raw {
            bool ok = false;
            Eigen::Vector2d p;
            double confidence = -1, gain = 0, weight = 0;
        };
        std::vector<Raw> raw(cams.size() * F::kNodesPerSlot);
        double logMax = -std::numeric_limits<double>::infinity(), linMax = 0;
        for (std::size_t s = 0; s < cams.size(); ++s) {
            const auto& m = cameras_[std::size_t(cams[s])];
            for (int a = 0; a < 4; ++a)
                for (int b = 0; b < 4; ++b) {
                    const double u = u0 + 0.5 + (w - 1) * b / 3.0, v = v0 + 0.5 + (h - 1) * a / 3.0;
                    const Eigen::Vector3d d = grid_.directionAt(u, v);
                    Raw& r = raw[s * F::kNodesPerSlot + std::size_t(a * 4 + b)];
                    const auto p = m.camera->project(d);
                    // The reader's bound: within a sensor size of the sensor ([-w, 2w] x [-h, 2h]),
                    // in s24. A node beyond is stored unused; the proof then splits the leaf.
                    if (!p || !nodeInBounds(std::lround(p->x() * (1 << F::kPositionFracBits)),
                                            std::lround(p->y() * (1 << F::kPositionFracBits)),
                                            mesh_.cameras[std::size_t(cams[s])]))
                        continue;
                    r.ok = true;
                    r.p = *p;
                    r.confidence = d.dot(m.axis);
                    r.gain = m.camera->correctionGain(*p);
                    r.weight = rawWeight(m, r.confidence, *p);
                    logMax = std::max(logMax, r.weight);
                    linMax = std::max(linMax, r.weight);
                }
        }
        for (std::size_t s = 0; s < cams.size(); ++s)
            for (int n = 0; n < F::kNodesPerSlot; ++n) {
                const Raw& r = raw[s * F::kNodesPerSlot + std::size_t(n)];
                std::uint8_t* node = rec + F::kRecordHeaderBytes + (s * F::kNodesPerSlot + std::size_t(n)) * F::kNodeBytes;
                if (!r.ok) {
                    put16(node + 10, std::uint16_t(F::kInvalidConfidence));
                    continue;
                }
                const double scale = 1 << F::kPositionFracBits;
                put24(node, std::uint32_t(std::int32_t(std::lround(r.p.x() * scale))));
                put24(node + 3, std::uint32_t(std::int32_t(std::lround(r.p.y() * scale))));
                put16(node + 6, std::uint32_t(std::lround(std::clamp(r.gain, 0.0, 65535.0 / 4096) * 4096)));
                double wv = 0;
                if (mesh_.blend == BlendMode::gaussian)
                    wv = std::exp(r.weight - logMax);
                else if (linMax > 0)
                    wv = r.weight / linMax;
                put16(node + 8, std::uint32_t(std::lround(std::clamp(wv, 0.0, 1.0) * 65535)));
                put16(node + 10, std::uint32_t(std::uint16_t(std::int16_t(
                                     std::clamp<long>(std::lround(r.confidence * 32768), -32767, 32767)))));
            }
        // The proof: every pixel's decoded slots against the camera model.
        LeafView leaf;
        leaf.slots = int(cams.size());
        for (int s = 0; s < F::kMaxSlots; ++s)
            leaf.cameras[std::size_t(s)] = rec[2 + s];
        leaf.nodes = rec + F::kRecordHeaderBytes;
        std::vector<Decoded> decoded;
        interpolateLeaf(leaf, w, h, decoded);
        bool pass = true;
        std::uint64_t bad = 0;
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                const int u = u0 + i, v = v0 + j;
                if (u >= grid_.width() || v >= grid_.height())
                    continue;
                const Eigen::Vector3d d = grid_.direction(u, v);
                bool pixelOk = true;
                for (std::size_t s = 0; s < cams.size(); ++s) {
                    const auto& m = cameras_[std::size_t(cams[s])];
                    const Decoded& dec = decoded[(std::size_t(j) * std::size_t(w) + std::size_t(i)) * cams.size() + s];
                    const bool valid = slotValid(dec, mesh_.cameras[std::size_t(cams[s])]);
                    const auto p = m.camera->project(d);
                    if (valid) {
                        if (!p) {
                            pixelOk = false;
                            continue;
                        }
                        const double scale = 1 << F::kPositionFracBits;
                        const double err = std::hypot(dec.x / scale - p->x(), dec.y / scale - p->y());
                        const double gainErr =
                            std::abs(std::min(dec.gain / 4096.0, 4.0) - std::min(m.camera->correctionGain(*p), 4.0));
                        if (!(err <= options_.positionTolerance) || !(gainErr <= options_.gainTolerance))
                            pixelOk = false;
                    } else if (usesCamera(u, v, cams[s]) && p) {
                        // The reference uses it: only a border or rim decision may differ.
                        const auto& cam = *m.camera;
                        const double margin = 2 * options_.positionTolerance;
                        const double inside = std::min({p->x(), p->y(), cam.width - 1 - p->x(), cam.height - 1 - p->y()});
                        if (inside > margin && d.dot(m.axis) > m.cosHalfFov + 2.0 / 32768)
                            pixelOk = false;
                    }
                }
                if (!pixelOk) {
                    pass = false;
                    ++bad;
                }
            }
        failed = bad;
        return pass;
    }

    bool usesCamera(int u, int v, int camera) const
    {
        for (int s = 0; s < reference_.k; ++s) {
            const auto c = reference_.at(u, v, s);
            if (!c.empty() && c.camera == camera)
                return true;
        }
        return false;
    }

    void encode(int u0, int v0, int w, int h, std::vector<std::uint8_t>& out, std::uint64_t& leaves,
                std::uint64_t& failed) const
    {
        // The reference's cameras over the leaf, most used first.
        std::vector<std::uint32_t> count(cameras_.size(), 0);
        for (int v = v0; v < std::min(v0 + h, grid_.height()); ++v)
            for (int u = u0; u < std::min(u0 + w, grid_.width()); ++u)
                for (int s = 0; s < reference_.k; ++s)
                    if (const auto c = reference_.at(u, v, s); !c.empty())
                        ++count[c.camera];
        std::vector<int> cams;
        for (std::size_t c = 0; c < count.size(); ++c)
            if (count[c])
                cams.push_back(int(c));
        std::stable_sort(cams.begin(), cams.end(),
                         [&](int a, int b) { return count[std::size_t(a)] > count[std::size_t(b)]; });
        const bool canSplit = w >= 2 && h >= 2 && (w > options_.minTile || h > options_.minTile);
        auto split = [&] {
            const std::size_t at = out.size();
            out.resize(at + F::kRecordHeaderBytes, 0);
            out[at] = 1;
            const int lw = (w + 1) / 2, th = (h + 1) / 2;
            encode(u0, v0, lw, th, out, leaves, failed);
            encode(u0 + lw, v0, w - lw, th, out, leaves, failed);
            encode(u0, v0 + th, lw, h - th, out, leaves, failed);
            encode(u0 + lw, v0 + th, w - lw, h - th, out, leaves, failed);
        };
        if (cams.size() > std::size_t(F::kMaxSlots)) {
            if (canSplit)
                return split();
            cams.resize(F::kMaxSlots);
        }
        const std::size_t at = out.size();
        std::uint64_t bad = 0;
        if (encodeLeaf(u0, v0, w, h, cams, out, bad) || !canSplit) {
            ++leaves;
            failed += bad;
            return;
        }
        out.resize(at);
        split();
    }

    void run(int threads)
    {
        const int tx = mesh_.tilesX(), ty = mesh_.tilesY();
        std::vector<std::vector<std::uint8_t>> tiles(std::size_t(tx) * std::size_t(ty));
        std::vector<std::uint64_t> leafCounts(tiles.size()), failedCounts(tiles.size());
        std::atomic<std::size_t> next{0};
        auto worker = [&] {
            for (std::size_t t = next++; t < tiles.size(); t = next++) {
                const int x = int(t % std::size_t(tx)), y = int(t / std::size_t(tx));
                const int u0 = x * mesh_.tile, v0 = y * mesh_.tile;
                encode(u0, v0, std::min(mesh_.tile, grid_.width() - u0), std::min(mesh_.tile, grid_.height() - v0),
                       tiles[t], leafCounts[t], failedCounts[t]);
            }
        };
        std::vector<std::thread> pool;
        for (int i = 1; i < threads; ++i)
            pool.emplace_back(worker);
        worker();
        for (auto& t : pool)
            t.join();
        const std::size_t directory = tiles.size() * 4;
        std::size_t total = directory;
        for (const auto& t : tiles)
            total += t.size();
        mesh_.body.assign(total, 0);
        std::size_t at = directory;
        for (std::size_t t = 0; t < tiles.size(); ++t) {
            put32(mesh_.body.data() + 4 * t, std::uint32_t(at));
            std::memcpy(mesh_.body.data() + at, tiles[t].data(), tiles[t].size());
            at += tiles[t].size();
            leaves_ += leafCounts[t];
            failed_ += failedCounts[t];
        }
    }

    std::uint64_t leaves_ = 0, failed_ = 0;

private:
    const PanoramaGrid& grid_;
    const MeshOptions& options_;
    const Lut& reference_;
    MeshLut& mesh_;
    std::vector<CameraModel> cameras_;
};

// Decoded-vs-model statistics over the whole decoded LUT (the proof the tools report).
constexpr int kBins = 1 << 15;          // error histogram: 1/65536 px a bin, up to 0.5 px
constexpr double kBinWidth = 1.0 / 65536;

struct ErrorAcc {
    std::vector<std::uint64_t> hist = std::vector<std::uint64_t>(kBins + 1, 0);
    double max = 0, sum = 0;
    void add(double e)
    {
        max = std::max(max, e);
        sum += e;
        ++hist[std::size_t(std::min(double(kBins), e / kBinWidth))];
    }
    void merge(const ErrorAcc& o)
    {
        max = std::max(max, o.max);
        sum += o.sum;
        for (std::size_t i = 0; i < hist.size(); ++i)
            hist[i] += o.hist[i];
    }
    MeshErrorStats stats(std::uint64_t n) const
    {
        MeshErrorStats s;
        s.max = max;
        s.mean = n ? sum / double(n) : 0;
        const std::uint64_t target = n - n / 100; // the p99: 99 % at or below
        std::uint64_t seen = 0;
        for (std::size_t i = 0; i < hist.size(); ++i) {
            seen += hist[i];
            if (seen >= target && n) {
                s.p99 = std::min(max, double(i + 1) * kBinWidth);
                break;
            }
        }
        return s;
    }
};

template <class Fn>
void parallelFor(int count, int threads, Fn&& fn)
{
    std::atomic<int> next{0};
    auto worker = [&](int index) {
        for (int i = next++; i < count; i = next++)
            fn(index, i);
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i)
        pool.emplace_back(worker, i);
    worker(0);
    for (auto& t : pool)
        t.join();
}

void measure(const calib::Rig& rig, const PanoramaGrid& grid, const Lut& reference, MeshLut& mesh,
             MeshBuildStats& stats, int threads)
{
    const std::size_t k = std::size_t(mesh.k), words = std::size_t(grid.width()) * std::size_t(grid.height()) * k;
    EntryVector entries;
    entries.resize(words);
    std::vector<std::int32_t> positions(2 * words);
    parallelFor(mesh.tilesX() * mesh.tilesY(), threads, [&](int, int t) {
        expandMeshTile(mesh, t % mesh.tilesX(), t / mesh.tilesX(), entries.data(), positions.data());
    });
    struct Acc {
        ErrorAcc position, sampled;
        std::uint64_t n = 0, differs = 0, uncovered = 0;
        std::vector<std::uint32_t> pixels;
    };
    std::vector<Acc> acc(static_cast<std::size_t>(threads));
    for (auto& a : acc)
        a.pixels.assign(mesh.cameras.size(), 0);
    parallelFor(grid.height(), threads, [&](int index, int v) {
        Acc& a = acc[std::size_t(index)];
        for (int u = 0; u < grid.width(); ++u) {
            const Eigen::Vector3d d = grid.direction(u, v);
            const std::size_t base = (std::size_t(v) * std::size_t(grid.width()) + std::size_t(u)) * k;
            std::array<int, 4> mine{}, theirs{};
            int nm = 0, nt = 0;
            for (std::size_t s = 0; s < k; ++s) {
                if (const auto r = reference.at(u, v, int(s)); !r.empty())
                    theirs[std::size_t(nt++)] = r.camera;
                const auto c = Contribution::unpack(entries[base + s]);
                if (c.empty())
                    continue;
                mine[std::size_t(nm++)] = c.camera;
                ++a.pixels[c.camera];
                const auto p = rig.cameras[c.camera].project(d);
                const double inf = std::numeric_limits<double>::infinity();
                const double scale = 1 << F::kPositionFracBits;
                a.position.add(p ? std::hypot(positions[2 * (base + s)] / scale - p->x(),
                                              positions[2 * (base + s) + 1] / scale - p->y())
                                 : inf);
                a.sampled.add(p ? std::hypot(c.sourceX() - p->x(), c.sourceY() - p->y()) : inf);
                ++a.n;
            }
            // Same cameras in any order (at most 4 each).
            bool same = nm == nt;
            for (int i = 0; same && i < nm; ++i)
                same = std::find(theirs.begin(), theirs.begin() + nt, mine[std::size_t(i)]) != theirs.begin() + nt;
            if (!same)
                ++a.differs;
            a.uncovered += nm == 0;
        }
    });
    ErrorAcc position, sampled;
    for (const auto& a : acc) {
        position.merge(a.position);
        sampled.merge(a.sampled);
        stats.contributions += a.n;
        stats.cameraSetDiffers += a.differs;
        stats.uncoveredPixels += a.uncovered;
        for (std::size_t c = 0; c < mesh.cameras.size(); ++c)
            mesh.cameras[c].pixels += a.pixels[c];
    }
    stats.position = position.stats(stats.contributions);
    stats.sampled = sampled.stats(stats.contributions);
}

// Leaf statistics of a checked body.
void countLeaves(const MeshLut& mesh, MeshBuildStats& stats)
{
    const std::uint8_t* end = mesh.body.data() + mesh.body.size();
    std::string error;
    for (int t = 0; t < mesh.tilesX() * mesh.tilesY(); ++t) {
        const int tx = t % mesh.tilesX(), ty = t / mesh.tilesX();
        const int u0 = tx * mesh.tile, v0 = ty * mesh.tile;
        walk(mesh.body.data() + get32(mesh.body.data() + 4 * std::size_t(t)), end, u0, v0,
             std::min(mesh.tile, mesh.grid.width - u0), std::min(mesh.tile, mesh.grid.height - v0), mesh, error,
             [&](const LeafView& leaf, int, int, int w, int h) {
                 ++stats.leaves;
                 stats.slots += std::uint64_t(leaf.slots);
                 const int edge = std::max(w, h);
                 int bucket = 0;
                 while ((2 << bucket) <= edge && bucket < 7)
                     ++bucket;
                 ++stats.leavesBySize[std::size_t(bucket)];
                 return true;
             });
    }
}

std::uint32_t headerCrcOf(std::span<const std::uint8_t> bytes, std::size_t headerBytes)
{
    const auto crc = crc32(bytes.subspan(0, 124));
    return crc32(bytes.subspan(F::kFixedHeaderBytes, headerBytes - F::kFixedHeaderBytes), crc);
}

} // namespace

void expandMeshTile(const MeshLut& mesh, int tx, int ty, std::uint64_t* out, std::int32_t* positions)
{
    const int u0 = tx * mesh.tile, v0 = ty * mesh.tile;
    const std::size_t k = std::size_t(mesh.k);
    const std::uint8_t* end = mesh.body.data() + mesh.body.size();
    std::string error;
    std::vector<Decoded> decoded;
    walk(mesh.body.data() + get32(mesh.body.data() + 4 * (std::size_t(ty) * std::size_t(mesh.tilesX()) + std::size_t(tx))),
         end, u0, v0, std::min(mesh.tile, mesh.grid.width - u0), std::min(mesh.tile, mesh.grid.height - v0), mesh,
         error, [&](const LeafView& leaf, int lu, int lv, int w, int h) {
             interpolateLeaf(leaf, w, h, decoded);
             for (int j = 0; j < h; ++j)
                 for (int i = 0; i < w; ++i) {
                     const std::size_t pixel = std::size_t(lv + j) * std::size_t(mesh.grid.width) + std::size_t(lu + i);
                     pixelWords(mesh, leaf,
                                decoded.data() + (std::size_t(j) * std::size_t(w) + std::size_t(i)) * std::size_t(leaf.slots),
                                out + pixel * k, positions ? positions + 2 * pixel * k : nullptr);
                 }
             return true;
         });
}

Lut decodeMeshLut(const MeshLut& mesh)
{
    Lut lut;
    lut.grid = mesh.grid;
    lut.k = mesh.k;
    lut.blend = mesh.blend;
    lut.sigmaD = mesh.sigmaD;
    lut.sigmaR = mesh.sigmaR;
    lut.confidenceThreshold = mesh.confidenceThreshold;
    lut.calibrationHash = mesh.calibrationHash;
    for (const auto& c : mesh.cameras)
        lut.cameras.push_back({c.id, c.width, c.height, 0});
    lut.entries.resize(lut.pixelCount() * std::size_t(lut.k));
    const int threads = int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
    parallelFor(mesh.tilesX() * mesh.tilesY(), threads, [&](int, int t) {
        expandMeshTile(mesh, t % mesh.tilesX(), t / mesh.tilesX(), lut.entries.data());
    });
    // Each camera's pixels counted from the decoded records, not the header's (v1's meaning:
    // output pixels with a contribution of it).
    for (auto& c : lut.cameras)
        c.pixels = 0;
    const std::size_t k = std::size_t(lut.k);
    for (std::size_t p = 0; p < lut.pixelCount(); ++p) {
        std::uint64_t seen = 0;
        for (std::size_t s = 0; s < k; ++s)
            if (const auto c = Contribution::unpack(lut.entries[p * k + s]); !c.empty())
                seen |= std::uint64_t(1) << c.camera;
        for (std::size_t c = 0; seen; ++c, seen >>= 1)
            lut.cameras[c].pixels += std::uint32_t(seen & 1);
    }
    return lut;
}

Result<MeshBuildResult> buildMeshLut(const calib::Rig& rig, const PanoramaGrid& grid, const BuildOptions& options,
                                     const MeshOptions& meshOptions, const Lut& reference)
{
    if (meshOptions.tile != 16 && meshOptions.tile != 32 && meshOptions.tile != 64)
        return fail(Errc::invalid_argument, "mesh tile " + std::to_string(meshOptions.tile) + " is not 16, 32 or 64");
    if (meshOptions.minTile < 1 || meshOptions.minTile > meshOptions.tile)
        return fail(Errc::invalid_argument, "mesh minimum tile " + std::to_string(meshOptions.minTile) +
                                                " is not 1.." + std::to_string(meshOptions.tile));
    if (reference.grid.width != grid.width() || reference.grid.height != grid.height() ||
        reference.cameras.size() != rig.cameras.size())
        return fail(Errc::invalid_argument, "mesh: the reference LUT is not of this rig and grid");
    if (grid.width() > F::kMaxWidth || grid.height() > F::kMaxHeight)
        return fail(Errc::invalid_argument, "mesh: " + std::to_string(grid.width()) + "x" + std::to_string(grid.height()) +
                                                " is larger than a v2 LUT's " + std::to_string(F::kMaxWidth) + "x" +
                                                std::to_string(F::kMaxHeight) +
                                                " maximum (the stitcher's max_out_width x max_out_height)");
    for (const auto& camera : rig.cameras)
        if (camera.width > F::kMaxSourceSize || camera.height > F::kMaxSourceSize)
            return fail(Errc::invalid_argument, "camera \"" + camera.id + "\": larger than the " +
                                                    std::to_string(F::kMaxSourceSize) +
                                                    " px the decoded record's u12.4 positions address");
    MeshBuildResult result;
    MeshLut& mesh = result.mesh;
    mesh.grid = reference.grid;
    mesh.k = reference.k;
    mesh.blend = reference.blend;
    mesh.sigmaD = reference.sigmaD;
    mesh.sigmaR = reference.sigmaR;
    mesh.confidenceThreshold = reference.confidenceThreshold;
    mesh.calibrationHash = reference.calibrationHash;
    mesh.tile = meshOptions.tile;
    mesh.minTile = meshOptions.minTile;
    for (const auto& camera : rig.cameras) {
        MeshCamera c;
        c.id = camera.id;
        c.width = std::uint16_t(camera.width);
        c.height = std::uint16_t(camera.height);
        c.coneLimit = std::int16_t(std::clamp<long>(std::lround(std::cos(camera.fovRadians / 2) * 32768), -32767, 32767));
        mesh.cameras.push_back(c);
    }
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = std::max(1, options.threads > 0 ? options.threads : cores);
    MeshBuilder builder(rig, grid, meshOptions, reference, mesh);
    builder.run(threads);
    mesh.leaves = std::uint32_t(builder.leaves_);
    result.stats.failedPixels = builder.failed_;
    measure(rig, grid, reference, mesh, result.stats, threads);
    countLeaves(mesh, result.stats);
    const auto& e = result.stats.position;
    auto record = [](double px) { return std::uint16_t(std::min(65535.0, std::ceil(px * 65536))); };
    mesh.recordedError = {record(e.max), record(e.p99), record(e.mean)};
    result.stats.bytes = headerBytesFor(mesh.cameras.size()) + mesh.body.size();
    result.stats.bytesPerPixel = double(result.stats.bytes) / (double(grid.width()) * double(grid.height()));
    return result;
}

Result<std::vector<std::uint8_t>> serializeMeshLut(const MeshLut& mesh)
{
    if (mesh.k < 1 || mesh.k > 4)
        return fail(Errc::invalid_argument, "mesh LUT: K = " + std::to_string(mesh.k) + " is not 1..4");
    if (mesh.cameras.empty() || mesh.cameras.size() > 63)
        return fail(Errc::invalid_argument, "mesh LUT: " + std::to_string(mesh.cameras.size()) + " cameras is not 1..63");
    const std::size_t headerBytes = headerBytesFor(mesh.cameras.size());
    std::vector<std::uint8_t> bytes(headerBytes + mesh.body.size(), 0);
    std::uint8_t* h = bytes.data();
    put32(h, LutFormat::kMagic);
    put16(h + 4, F::kVersion);
    put16(h + 6, std::uint32_t(headerBytes));
    put32(h + 8, std::uint32_t(mesh.grid.width));
    put32(h + 12, std::uint32_t(mesh.grid.height));
    h[16] = std::uint8_t(mesh.k);
    h[17] = std::uint8_t(mesh.cameras.size());
    h[18] = std::uint8_t(mesh.blend);
    h[19] = std::uint8_t(mesh.grid.type);
    h[20] = std::uint8_t(mesh.tile);
    h[21] = std::uint8_t(mesh.minTile);
    h[22] = F::kPositionFracBits;
    h[23] = F::kGainFracBits;
    put32(h + 24, std::uint32_t(mesh.body.size()));
    put32(h + 28, crc32(mesh.body));
    put64(h + 32, mesh.calibrationHash);
    put32(h + 40, std::uint32_t(std::lround(mesh.sigmaD * 65536)));
    put16(h + 44, std::uint32_t(std::lround(mesh.sigmaR * 65536)));
    put16(h + 46, std::uint32_t(std::lround(mesh.confidenceThreshold * 65536)));
    const double grid[8] = {mesh.grid.lonMin, mesh.grid.lonMax, mesh.grid.latMin, mesh.grid.latMax,
                            mesh.grid.yaw,    mesh.grid.pitch,  mesh.grid.roll,   mesh.grid.hfov};
    for (int i = 0; i < 8; ++i)
        put64(h + 48 + 8 * i, std::bit_cast<std::uint64_t>(grid[i]));
    put32(h + 112, mesh.leaves);
    h[116] = F::kNodeBytes;
    h[117] = F::kCoefficientFracBits;
    for (int i = 0; i < 3; ++i)
        put16(h + 118 + 2 * i, mesh.recordedError[std::size_t(i)]);
    for (std::size_t i = 0; i < mesh.cameras.size(); ++i) {
        const auto& c = mesh.cameras[i];
        if (c.id.empty() || c.id.size() > LutCamera::kMaxIdBytes)
            return fail(Errc::invalid_argument, "mesh LUT: camera id \"" + c.id + "\" is empty or longer than 19 bytes");
        std::uint8_t* r = h + F::kFixedHeaderBytes + F::kCameraRecordBytes * i;
        std::memcpy(r, c.id.data(), c.id.size());
        put16(r + 20, c.width);
        put16(r + 22, c.height);
        put32(r + 24, c.pixels);
        put16(r + 28, std::uint32_t(std::uint16_t(c.coneLimit)));
    }
    std::memcpy(bytes.data() + headerBytes, mesh.body.data(), mesh.body.size());
    put32(h + 124, headerCrcOf(bytes, headerBytes));
    return bytes;
}

namespace {

// The largest header: 63 cameras.
constexpr std::size_t kMaxHeaderBytes = (F::kFixedHeaderBytes + F::kCameraRecordBytes * 63 + 63) / 64 * 64;

// The header of `bytes` (at least the header; the body may follow): every field but the body's,
// into `mesh` (no body). Returns the header size.
Result<std::size_t> parseMeshHeader(std::span<const std::uint8_t> bytes, const std::string& source, MeshLut& mesh)
{
    auto bad = [&](const std::string& what) { return fail(Errc::parse, source + ": " + what); };
    if (bytes.size() < F::kFixedHeaderBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the 128-byte header");
    const std::uint8_t* h = bytes.data();
    if (get32(h) != LutFormat::kMagic)
        return bad("not a camhead LUT (magic " + hex(get32(h), 8) + ")");
    if (get16(h + 4) != F::kVersion)
        return bad("format version " + std::to_string(get16(h + 4)) + " is not the mesh version 2");
    const std::size_t cameraCount = h[17];
    if (cameraCount < 1 || cameraCount > 63)
        return bad("camera count " + std::to_string(cameraCount) + " is not 1..63");
    const std::size_t headerBytes = get16(h + 6);
    if (headerBytes != headerBytesFor(cameraCount))
        return bad("header size " + std::to_string(headerBytes) + " does not match " + std::to_string(cameraCount) +
                   " cameras");
    if (bytes.size() < headerBytes)
        return bad("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the " +
                   std::to_string(headerBytes) + "-byte header");
    if (headerCrcOf(bytes, headerBytes) != get32(h + 124))
        return bad("header CRC32 mismatch (stored " + hex(get32(h + 124), 8) + ", computed " +
                   hex(headerCrcOf(bytes, headerBytes), 8) + "): the header is corrupted");
    const std::uint32_t width = get32(h + 8), height = get32(h + 12);
    if (width > std::uint32_t(F::kMaxWidth) || height > std::uint32_t(F::kMaxHeight))
        return bad(std::to_string(width) + "x" + std::to_string(height) + " is larger than a v2 LUT's " +
                   std::to_string(F::kMaxWidth) + "x" + std::to_string(F::kMaxHeight) +
                   " maximum (the stitcher's max_out_width x max_out_height)");
    mesh.grid.width = int(width);
    mesh.grid.height = int(height);
    mesh.k = h[16];
    if (mesh.k < 1 || mesh.k > 4)
        return bad("K = " + std::to_string(mesh.k) + " is not 1..4");
    if (h[18] > 2)
        return bad("blend mode " + std::to_string(h[18]) + " is not 0..2");
    mesh.blend = BlendMode(h[18]);
    if (h[19] > 3)
        return bad("grid type " + std::to_string(h[19]) + " is not 0..3");
    mesh.grid.type = GridType(h[19]);
    mesh.tile = h[20];
    mesh.minTile = h[21];
    if (mesh.tile != 16 && mesh.tile != 32 && mesh.tile != 64)
        return bad("tile size " + std::to_string(mesh.tile) + " is not 16, 32 or 64");
    if (mesh.minTile < 1 || mesh.minTile > mesh.tile)
        return bad("minimum tile " + std::to_string(mesh.minTile) + " is not 1..tile");
    if (h[22] != F::kPositionFracBits || h[23] != F::kGainFracBits || h[116] != F::kNodeBytes ||
        h[117] != F::kCoefficientFracBits)
        return bad("fixed-point formats (position, gain, node bytes, coefficient bits) are not 10, 12, 12, 14");
    for (int i = 0; i < 3; ++i)
        mesh.recordedError[std::size_t(i)] = std::uint16_t(get16(h + 118 + 2 * i));
    double* grid[8] = {&mesh.grid.lonMin, &mesh.grid.lonMax, &mesh.grid.latMin, &mesh.grid.latMax,
                       &mesh.grid.yaw,    &mesh.grid.pitch,  &mesh.grid.roll,   &mesh.grid.hfov};
    for (int i = 0; i < 8; ++i)
        *grid[i] = std::bit_cast<double>(get64(h + 48 + 8 * i));
    if (auto checked = PanoramaGrid::create(mesh.grid); !checked)
        return bad(checked.error().message());
    // What the decoder expands it to is bounded as buildLut bounds a v1 LUT (the size cap above
    // keeps it at 256 MiB; this stays as the second line).
    if (const auto decoded = lutEntryBytes(mesh.grid.width, mesh.grid.height, mesh.k); decoded > kMaxLutEntryBytes)
        return bad(std::to_string(mesh.grid.width) + "x" + std::to_string(mesh.grid.height) + " with K=" +
                   std::to_string(mesh.k) + " decodes to " + std::to_string(decoded >> 20) + " MiB of records, more than the " +
                   std::to_string(kMaxLutEntryBytes >> 20) + " MiB maximum");
    mesh.calibrationHash = get64(h + 32);
    mesh.sigmaD = get32(h + 40) / 65536.0;
    mesh.sigmaR = get16(h + 44) / 65536.0;
    mesh.confidenceThreshold = get16(h + 46) / 65536.0;
    mesh.leaves = get32(h + 112);
    for (std::size_t i = 0; i < cameraCount; ++i) {
        const std::uint8_t* r = h + F::kFixedHeaderBytes + F::kCameraRecordBytes * i;
        MeshCamera c;
        const char* id = reinterpret_cast<const char*>(r);
        c.id.assign(id, strnlen(id, LutCamera::kMaxIdBytes + 1));
        if (c.id.empty() || c.id.size() > LutCamera::kMaxIdBytes)
            return bad("camera " + std::to_string(i) + ": id is empty or not NUL-terminated");
        c.width = std::uint16_t(get16(r + 20));
        c.height = std::uint16_t(get16(r + 22));
        if (c.width < 1 || c.height < 1 || c.width > F::kMaxSourceSize || c.height > F::kMaxSourceSize)
            return bad("camera \"" + c.id + "\": size " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                       " is not 1.." + std::to_string(F::kMaxSourceSize) +
                       " (the decoded record's u12.4 positions wrap at 4096 px)");
        c.pixels = get32(r + 24); // as stored; decodeMeshLut recounts its records'
        c.coneLimit = std::int16_t(get16(r + 28));
        if (get16(r + 30) != 0)
            return bad("camera \"" + c.id + "\": reserved bytes at +30 are not zero");
        mesh.cameras.push_back(c);
    }
    return headerBytes;
}

// The body of a mesh whose header parseMeshHeader read: its CRC, the directory and every record.
Status checkMeshBody(MeshLut& mesh, std::uint32_t storedCrc, const std::string& source)
{
    auto bad = [&](const std::string& what) { return fail(Errc::parse, source + ": " + what); };
    if (crc32(mesh.body) != storedCrc)
        return bad("mesh CRC32 mismatch (stored " + hex(storedCrc, 8) + ", computed " + hex(crc32(mesh.body), 8) +
                   "): the mesh is corrupted");
    const std::size_t tiles = std::size_t(mesh.tilesX()) * std::size_t(mesh.tilesY());
    if (mesh.body.size() < 4 * tiles)
        return bad("truncated: the tile directory needs " + std::to_string(4 * tiles) + " bytes");
    // Every record, in directory order, must start where the previous tile's ended.
    const std::uint8_t* end = mesh.body.data() + mesh.body.size();
    std::size_t expected = 4 * tiles;
    std::uint32_t leaves = 0;
    std::string error;
    for (std::size_t t = 0; t < tiles; ++t) {
        const std::size_t offset = get32(mesh.body.data() + 4 * t);
        const int tx = int(t % std::size_t(mesh.tilesX())), ty = int(t / std::size_t(mesh.tilesX()));
        const std::string where = "tile (" + std::to_string(tx) + ", " + std::to_string(ty) + "): ";
        if (offset != expected)
            return bad(where + "directory offset " + std::to_string(offset) + " is not " + std::to_string(expected) +
                       " (records are stored in tile order)");
        const int u0 = tx * mesh.tile, v0 = ty * mesh.tile;
        const std::uint8_t* next =
            walk(mesh.body.data() + offset, end, u0, v0, std::min(mesh.tile, mesh.grid.width - u0),
                 std::min(mesh.tile, mesh.grid.height - v0), mesh, error, [&](const LeafView& leaf, int, int, int, int) {
                     ++leaves;
                     for (int s = 0; s < leaf.slots; ++s) {
                         const auto& cam = mesh.cameras[leaf.cameras[std::size_t(s)]];
                         for (int n = 0; n < F::kNodesPerSlot; ++n) {
                             std::array<std::int32_t, kChannels> c{};
                             nodeChannels(leaf.nodes + (std::size_t(s) * F::kNodesPerSlot + std::size_t(n)) * F::kNodeBytes, c);
                             if (c[4] == F::kInvalidConfidence) {
                                 // Interpolated like any node: only the builder's zeros.
                                 if (c[0] != 0 || c[1] != 0 || c[2] != 0 || c[3] != 0) {
                                     error = "an unused mesh node of camera \"" + cam.id +
                                             "\" (confidence -32768) is not 0, 0, 0, 0";
                                     return false;
                                 }
                                 continue;
                             }
                             if (!nodeInBounds(c[0], c[1], cam)) {
                                 error = "a mesh node of camera \"" + cam.id +
                                         "\" lies more than a sensor size outside its sensor";
                                 return false;
                             }
                         }
                     }
                     return true;
                 });
        if (!next)
            return bad(where + error);
        expected = std::size_t(next - mesh.body.data());
    }
    if (expected != mesh.body.size())
        return bad("trailing bytes after the last tile's records");
    if (leaves != mesh.leaves)
        return bad("leaf count " + std::to_string(mesh.leaves) + " in the header, " + std::to_string(leaves) +
                   " in the mesh");
    return {};
}

} // namespace

Result<MeshLut> parseMeshLut(std::span<const std::uint8_t> bytes, const std::string& source)
{
    MeshLut mesh;
    const auto headerBytes = parseMeshHeader(bytes, source, mesh);
    if (!headerBytes)
        return fail(headerBytes.error());
    const std::size_t bodyBytes = get32(bytes.data() + 24);
    if (bytes.size() != *headerBytes + bodyBytes)
        return fail(Errc::parse, source + ": " + (bytes.size() < *headerBytes + bodyBytes ? "truncated: " : "trailing bytes: ") +
                                     std::to_string(bytes.size()) + " bytes, expected " +
                                     std::to_string(*headerBytes + bodyBytes));
    const auto body = bytes.subspan(*headerBytes);
    mesh.body.assign(body.begin(), body.end());
    if (auto checked = checkMeshBody(mesh, get32(bytes.data() + 28), source); !checked)
        return fail(checked.error());
    return mesh;
}

int lutFileVersion(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() < 6 || get32(bytes.data()) != LutFormat::kMagic)
        return 0;
    return int(get16(bytes.data() + 4));
}

Result<Lut> readAnyLutFile(const std::filesystem::path& file)
{
    const std::string source = file.string();
    if (auto regular = requireRegularFile(source); !regular)
        return fail(regular.error());
    std::vector<std::uint8_t> head(kMaxHeaderBytes);
    {
        std::ifstream in(file, std::ios::binary);
        if (!in)
            return fail(Errc::not_found, source + ": cannot open the LUT file");
        in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
        head.resize(std::size_t(in.gcount()));
    }
    if (lutFileVersion(head) != F::kVersion || head.size() < F::kFixedHeaderBytes)
        return readLutFile(file);
    // The header first (sizes, grid, cameras, CRC): nothing is read or allocated for the body
    // of a file whose header is refused.
    MeshLut mesh;
    const auto headerBytes = parseMeshHeader(head, source, mesh);
    if (!headerBytes)
        return fail(headerBytes.error());
    const std::uint32_t storedCrc = get32(head.data() + 28);
    // Read no more than the header declares (header + mesh bytes): trailing data is refused.
    const std::size_t declared = *headerBytes + get32(head.data() + 24);
    auto bytes = readFileLimited(source, declared);
    if (!bytes && bytes.error().code() == Errc::refused)
        return fail(Errc::parse, source + ": trailing bytes: the file is larger than the " + std::to_string(declared) +
                                     " bytes its header declares");
    if (!bytes)
        return fail(bytes.error());
    if (bytes->size() != declared)
        return fail(Errc::parse, source + ": truncated: " + std::to_string(bytes->size()) + " bytes, expected " +
                                     std::to_string(declared));
    if (!std::equal(head.begin(), head.begin() + std::ptrdiff_t(*headerBytes), bytes->begin()))
        return fail(Errc::parse, source + ": the file changed while it was read");
    // The body in place (no second copy).
    bytes->erase(bytes->begin(), bytes->begin() + std::ptrdiff_t(*headerBytes));
    mesh.body = std::move(*bytes);
    if (auto checked = checkMeshBody(mesh, storedCrc, source); !checked)
        return fail(checked.error());
    return decodeMeshLut(mesh);
}

} // namespace camhead::lut
