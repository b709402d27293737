// Truth rigs for the emulator: a nominal rig perturbed the way a real build differs from its
// CAD numbers (each camera turned about a random axis, moved, its focal length, principal
// point, distortion and vignetting off), reproducibly from a seed. The emulated sensors render
// through the truth rig while the firmware keeps the nominal one, as on a real head; rig
// calibration (issue #20) has to find the truth again.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/base/result.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace camhead::calib {

struct PerturbOptions {
    std::uint64_t seed = 1;
    double rotationDeg = 0.5;     // every camera turned by exactly this angle, about a random axis
    double positionMm = 2.0;      // moved by up to this distance, in a random direction
    double focalFraction = 0.01;  // fx and fy scaled by 1 + u, |u| <= this (the same u for both)
    double principalPx = 2.0;     // cx, cy each moved by up to this many pixels
    double distortion = 0.002;    // each distortion coefficient the model uses moved by up to this
    double vignetting = 0.05;     // each vignetting coefficient moved by up to this
    // Photometric (off by default, so a seed names the same truth rig as before they existed):
    double gainFraction = 0;      // gain scaled by 1 + u, |u| <= this
    double colourFraction = 0;    // each of the colour gains scaled by 1 + u, |u| <= this
};

// What was done to one camera, for the report and for tests that check a calibration.
struct CameraPerturbation {
    std::string id;
    double rotationDeg = 0;     // angle between nominal and truth orientation
    Eigen::Vector3d axis;       // unit rotation axis, world frame
    double positionMm = 0;
    double focalFraction = 0;
    Eigen::Vector2d principalPx = Eigen::Vector2d::Zero();
    double gainFraction = 0;
    std::array<double, 3> colourFraction{};
};

struct PerturbedRig {
    Rig truth;
    std::vector<CameraPerturbation> changes;
};

// Refuses negative or non-finite amounts, and a result that does not validate (an amount so
// large that a focal length or the field of view leaves what the lens model can image).
Result<PerturbedRig> perturbRig(const Rig& nominal, const PerturbOptions& options);

// A truth rig can stand for the nominal one when it has the same cameras in the same order:
// sizes and lens models (the sensors' modes come from the board). `source` names the truth
// rig in the error (mismatch).
Status checkTruthRig(const Rig& nominal, const Rig& truth, const std::string& source);

// Angle between two orientations, degrees.
double rotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

} // namespace camhead::calib
