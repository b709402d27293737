// Feature matching between overlapping cameras for rig calibration: SIFT (OpenCV features2d),
// Lowe's ratio test, a gate on the nominal geometry and a RANSAC on each pair's relative
// rotation. Built without OpenCV (the aarch64 cross build), matchFeatures says so.
#include "camhead/calib/rig_calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <numbers>

#if CAMHEAD_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#endif

namespace camhead::calib {

#if CAMHEAD_HAVE_OPENCV

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// SplitMix64: the same samples on every platform.
struct Random {
    std::uint64_t state;
    std::uint64_t next()
    {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
};

// Rotation Q minimising sum |Q a_i - b_i|^2 (Kabsch).
Eigen::Matrix3d bestRotation(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                             const std::vector<std::size_t>& which)
{
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (auto i : which)
        m += b[i] * a[i].transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
    fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    return svd.matrixU() * fix * svd.matrixV().transpose();
}

struct Features {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    std::vector<Eigen::Vector3d> directions; // nominal world direction of each keypoint
};

// Keypoints of `from` whose nominal direction `to` images (inside its sensor and field of view).
std::vector<int> insideOther(const Features& from, const Camera& to)
{
    std::vector<int> kept;
    for (std::size_t i = 0; i < from.keypoints.size(); ++i) {
        const Eigen::Vector3d& d = from.directions[i];
        if (!to.inFieldOfView(d))
            continue;
        auto q = to.project(d);
        if (q && to.inSensor(*q))
            kept.push_back(int(i));
    }
    return kept;
}

} // namespace

bool featureMatchingAvailable() { return true; }

Result<std::vector<PairMatches>> matchFeatures(const Rig& nominal, const std::vector<RigCapture>& captures,
                                               const std::vector<OverlapPair>& pairs, const MatchOptions& options)
{
    const std::size_t n = nominal.cameras.size();
    auto sift = cv::SIFT::create(options.maxFeatures);
    std::vector<PairMatches> result;
    Random random{options.seed};
    for (std::size_t ci = 0; ci < captures.size(); ++ci) {
        const RigCapture& capture = captures[ci];
        if (capture.size() != n)
            return fail(Errc::invalid_argument, "capture " + std::to_string(ci + 1) + " has " +
                                                    std::to_string(capture.size()) + " frames, the rig " +
                                                    std::to_string(n) + " cameras");
        std::vector<Features> features(n);
        for (std::size_t c = 0; c < n; ++c) {
            const GreyImage& im = capture[c];
            const Camera& camera = nominal.cameras[c];
            if (im.pixels.empty())
                continue;
            if (im.width != camera.width || im.height != camera.height ||
                im.pixels.size() != std::size_t(im.width) * std::size_t(im.height))
                return fail(Errc::invalid_argument, "capture " + std::to_string(ci + 1) + ": camera " + camera.id +
                                                        "'s frame is " + std::to_string(im.width) + "x" +
                                                        std::to_string(im.height) + ", the rig's camera " +
                                                        std::to_string(camera.width) + "x" + std::to_string(camera.height));
            // const_cast: cv::Mat wraps the pixels without copying; SIFT only reads them.
            const cv::Mat grey(im.height, im.width, CV_8UC1, const_cast<std::uint8_t*>(im.pixels.data()));
            // Only where the lens images the scene (inside the field of view): the rim of a
            // fisheye's image circle is a strong, meaningless edge.
            cv::Mat mask(im.height, im.width, CV_8UC1);
            const double cosHalf = std::cos(camera.fovRadians / 2 * 0.98);
            for (int y = 0; y < im.height; ++y)
                for (int x = 0; x < im.width; ++x) {
                    const Eigen::Vector3d d = camera.unprojectCameraFrame({x, y});
                    mask.at<std::uint8_t>(y, x) = d.allFinite() && d.z() > cosHalf ? 255 : 0;
                }
            Features& f = features[c];
            sift->detectAndCompute(grey, mask, f.keypoints, f.descriptors);
            for (const auto& k : f.keypoints)
                f.directions.push_back(camera.unproject({k.pt.x, k.pt.y}));
        }
        for (const auto& pair : pairs) {
            const Features& fa = features[pair.a];
            const Features& fb = features[pair.b];
            PairMatches pm;
            pm.pair = pair;
            pm.capture = ci;
            const auto ia = insideOther(fa, nominal.cameras[pair.b]);
            const auto ib = insideOther(fb, nominal.cameras[pair.a]);
            pm.candidates = ia.size();
            if (ia.size() < 2 || ib.size() < 2) {
                result.push_back(std::move(pm));
                continue;
            }
            cv::Mat da(int(ia.size()), fa.descriptors.cols, fa.descriptors.type());
            cv::Mat db(int(ib.size()), fb.descriptors.cols, fb.descriptors.type());
            for (std::size_t i = 0; i < ia.size(); ++i)
                fa.descriptors.row(ia[i]).copyTo(da.row(int(i)));
            for (std::size_t i = 0; i < ib.size(); ++i)
                fb.descriptors.row(ib[i]).copyTo(db.row(int(i)));
            cv::BFMatcher matcher(cv::NORM_L2);
            std::vector<std::vector<cv::DMatch>> knn;
            matcher.knnMatch(da, db, knn, 2);
            std::vector<Eigen::Vector3d> dirA, dirB;
            std::vector<FeatureMatch> candidates;
            for (const auto& m : knn) {
                if (m.size() < 2 || m[0].distance >= options.ratio * m[1].distance)
                    continue;
                ++pm.ratioKept;
                const int ka = ia[std::size_t(m[0].queryIdx)];
                const int kb = ib[std::size_t(m[0].trainIdx)];
                const Eigen::Vector3d& u = fa.directions[std::size_t(ka)];
                const Eigen::Vector3d& v = fb.directions[std::size_t(kb)];
                if (std::atan2(u.cross(v).norm(), u.dot(v)) * kDeg > options.gateDeg)
                    continue;
                dirA.push_back(u);
                dirB.push_back(v);
                const auto& pa = fa.keypoints[std::size_t(ka)].pt;
                const auto& pb = fb.keypoints[std::size_t(kb)].pt;
                candidates.push_back({{pa.x, pa.y}, {pb.x, pb.y}});
            }
            pm.geometryKept = candidates.size();
            // RANSAC: the relative rotation between the two cameras' nominal directions that
            // most matches agree with, from samples of three.
            const std::size_t m = candidates.size();
            std::vector<std::size_t> best;
            const double threshold = std::cos(options.ransacDeg / kDeg);
            for (int it = 0; it < options.ransacIterations && m >= 3; ++it) {
                std::vector<std::size_t> sample{random.next() % m, random.next() % m, random.next() % m};
                if (sample[0] == sample[1] || sample[1] == sample[2] || sample[0] == sample[2])
                    continue;
                const Eigen::Matrix3d q = bestRotation(dirA, dirB, sample);
                std::vector<std::size_t> inliers;
                for (std::size_t i = 0; i < m; ++i)
                    if ((q * dirA[i]).dot(dirB[i]) > threshold)
                        inliers.push_back(i);
                if (inliers.size() > best.size())
                    best = std::move(inliers);
            }
            if (best.size() >= 3) {
                // Refit on the inliers, take its inliers.
                const Eigen::Matrix3d q = bestRotation(dirA, dirB, best);
                best.clear();
                for (std::size_t i = 0; i < m; ++i)
                    if ((q * dirA[i]).dot(dirB[i]) > threshold)
                        best.push_back(i);
            }
            for (auto i : best)
                pm.matches.push_back(candidates[i]);
            result.push_back(std::move(pm));
        }
    }
    return result;
}

#else

bool featureMatchingAvailable() { return false; }

Result<std::vector<PairMatches>> matchFeatures(const Rig&, const std::vector<RigCapture>&, const std::vector<OverlapPair>&,
                                               const MatchOptions&)
{
    return fail(Errc::unsupported, "built without OpenCV (features2d): no feature matching for rig calibration in this build");
}

#endif

} // namespace camhead::calib
