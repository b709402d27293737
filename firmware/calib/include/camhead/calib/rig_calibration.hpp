// Geometric rig calibration from the head's own frames of a natural scene (issue #20 item 3):
// features matched between neighbouring cameras and a bundle adjustment over every camera in
// the rig's own parametrisation.
//
// The model. The scene is far (a room or a landscape, metres away, against a rig of a few
// centimetres): every scene point is a direction at infinity, so camera positions do not enter
// and are kept from the nominal rig. Per camera the adjustment can move
//   rotation   a small rotation w (3, radians) on the world side: R = exp([w]x) R_nominal;
//   focal      fx and fy scaled together by (1 + s) (one number: the emulator's truth rigs and
//              real lenses change both alike; their ratio is the pixel aspect, kept);
//   principal  cx, cy shifted (2, pixels);
//   distortion the coefficients the lens model uses, added to (pinhole 5, fisheye 4, ftheta 2).
// Each matched feature pair is one scene direction (2 parameters on its tangent plane) seen by
// two cameras; the residual is the pixel distance between where the camera projects it and where
// the feature was found, with a Huber loss. Levenberg-Marquardt on dense normal equations with the
// scene directions eliminated (Schur complement): a 49-camera rig has at most 539 camera unknowns.
// A weak prior holds the lens near the nominal (focal scale sigma 2 %, each distortion coefficient
// 0.01): well-observed cameras do not feel it; a camera with a narrow overlap cannot trade focal
// length against distortion (one hemisphere camera went 30 % off without it).
//
// The gauge. Overlaps see only how the cameras point relative to each other: turning the whole
// rig and the scene together changes no residual. The adjustment fixes it by holding the mean
// rotation correction at zero (a penalty on the sum of the w's): the calibrated rig keeps the
// nominal rig's average orientation. Errors against a truth rig are therefore reported both as
// they are and after removing the best common rotation (compareToTruth).
//
// Observability. For a camera that only rotates, shifting the principal point by d pixels looks
// almost like turning it by d / f radians; only the lens's non-linearity away from the centre
// tells them apart. The adjustment reports each parameter's standard deviation from the final
// normal equations; a camera whose principal point is worse determined than
// CalibrationOptions::maxPrincipalSigmaPx keeps the nominal principal point (principalHeld).
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/base/result.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace camhead::calib {

// One camera's frame as 8-bit grey (what the feature detector reads). Empty: not captured.
struct GreyImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> pixels; // row-major, width * height
};

// One capture: a frame per rig camera, in rig order.
using RigCapture = std::vector<GreyImage>;

// Two cameras whose fields of view overlap under the nominal rig.
struct OverlapPair {
    unsigned a = 0, b = 0;  // rig camera indices, a < b
    double fraction = 0;    // of a's sensor samples that b also images
};

// Pairs whose overlap is at least `minFraction` of camera a's or b's sensor (sampled on a grid).
std::vector<OverlapPair> overlappingPairs(const Rig& nominal, double minFraction = 0.02);

// A feature seen by two cameras: the same scene direction at pixel pa of camera a and pb of b.
struct FeatureMatch {
    Eigen::Vector2d pa, pb;
};

struct PairMatches {
    OverlapPair pair;
    std::size_t capture = 0;     // which capture the matches come from
    std::size_t candidates = 0;  // a's keypoints inside the overlap
    std::size_t ratioKept = 0;   // after the ratio test
    std::size_t geometryKept = 0; // after the nominal-geometry gate
    std::vector<FeatureMatch> matches; // RANSAC inliers: what the adjustment uses
};

struct MatchOptions {
    int maxFeatures = 4000;      // per camera frame (SIFT, strongest first)
    double ratio = 0.8;          // Lowe's ratio test
    double gateDeg = 3.0;        // nominal directions of a match at most this far apart
    double ransacDeg = 1.0;      // inlier distance to the pair's best relative rotation
    int ransacIterations = 300;
    std::uint64_t seed = 1;      // RANSAC's samples (the result is reproducible)
};

// Whether this build has a feature detector (OpenCV features2d); matchFeatures fails with
// Errc::unsupported without it.
bool featureMatchingAvailable();

// Detects SIFT features in every frame and matches every overlapping pair in every capture:
// keypoints of a that the nominal rig puts inside b's frame, Lowe's ratio test, the gate on the
// nominal directions, then a RANSAC on the pair's relative rotation. Errors: invalid_argument
// for a capture whose frames do not fit the rig (count or size), unsupported without OpenCV.
Result<std::vector<PairMatches>> matchFeatures(const Rig& nominal, const std::vector<RigCapture>& captures,
                                               const std::vector<OverlapPair>& pairs, const MatchOptions& options = {});

struct RefineSet {
    bool rotation = true;
    bool focal = true;
    bool principal = false;
    bool distortion = false;
};

struct CalibrationOptions {
    RefineSet refine;
    double huberPx = 1.0;            // the loss is quadratic up to this residual
    int maxIterations = 50;
    double maxPrincipalSigmaPx = 0.5; // principal points determined worse than this stay nominal
    std::size_t minMatchesPerPair = 12; // a pair with fewer inliers is not used
    // A camera left in no used pair (it sees only sky or a blank wall): false, a failure; true,
    // it keeps the nominal parameters (CameraCalibration::unmatched) and the others are adjusted.
    bool holdUnmatched = false;
};

struct CameraCalibration {
    std::string id;
    std::size_t observations = 0;
    double rmsPx = 0;            // reprojection RMS of its observations, calibrated rig
    double rotationDeg = 0;      // correction against the nominal
    double focalPercent = 0;     // (f - f_nominal) / f_nominal
    Eigen::Vector2d principalPx = Eigen::Vector2d::Zero(); // (cx, cy) - nominal
    // One standard deviation from the normal equations (scaled by the residual variance); 0 for
    // a parameter that was not refined.
    double sigmaRotationDeg = 0; // the largest of the three axes
    double sigmaFocalPercent = 0;
    double sigmaPrincipalPx = 0; // the larger of cx, cy
    bool principalHeld = false;  // refined, but held at nominal (sigma above the bound)
    bool unmatched = false;      // in no used pair: kept nominal (CalibrationOptions::holdUnmatched)
};

// Disagreement of the matched features between the two cameras that saw them: the angle between
// the directions the two cameras give each feature, and the pixel distance in camera b between
// the feature and where camera a's direction lands.
struct SeamError {
    double rmsDeg = 0;
    double rmsPx = 0;
    std::size_t features = 0;
};

struct PairReport {
    OverlapPair pair;
    std::size_t matches = 0; // inliers over all captures
    bool used = false;       // at least minMatchesPerPair: in the adjustment
    SeamError nominal, calibrated;
};

struct RigCalibration {
    Rig rig; // the calibrated rig: the nominal one with the refined parameters changed
    std::vector<CameraCalibration> cameras;
    std::vector<PairReport> pairs;
    SeamError seamNominal, seamCalibrated; // over every pair used
    int iterations = 0;
    double residualSigmaPx = 0;  // per residual component, after the adjustment
};

// Bundle adjustment of `nominal` on the matches of the pairs with at least minMatchesPerPair
// inliers. Errors: refused when a camera is left in no such pair (the message names it and its
// pairs' counts; unless holdUnmatched) or the result does not validate; invalid_argument when a camera is in no pair
// at all (it cannot be calibrated from overlaps).
Result<RigCalibration> calibrateRig(const Rig& nominal, const std::vector<PairMatches>& matches,
                                    const CalibrationOptions& options = {});

// Seam error of `rig` on the matches of one pair (or all pairs).
SeamError seamError(const Rig& rig, const std::vector<PairMatches>& matches);

// A calibrated (or nominal) rig against the truth, per camera and in summary.
struct TruthError {
    std::vector<double> rotationDeg;          // angle between the rig's and the truth's orientation
    std::vector<double> rotationAlignedDeg;   // the same after the best common rotation
    std::vector<double> focalPercent;         // |f - f_truth| / f_truth (fx)
    std::vector<double> principalPx;          // |(cx, cy) - truth|
    double commonRotationDeg = 0;             // the common rotation removed
};

// The best common rotation Q minimises sum |Q R_i - T_i|^2 (orthogonal Procrustes).
TruthError compareToTruth(const Rig& rig, const Rig& truth);

} // namespace camhead::calib
