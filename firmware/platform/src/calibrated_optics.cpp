// Rig camera model to sensor optics: pixel centres at +0.5 here, at integers in calib.
#include "camhead/platform/calibrated_optics.hpp"

namespace camhead::platform {

bool CalibratedOptics::pixelRay(double px, double py, hal::emu::Direction& direction) const
{
    const Eigen::Vector3d d = camera_.unproject({px - 0.5, py - 0.5});
    direction = {d.x(), d.y(), d.z()};
    return d.allFinite() && camera_.inFieldOfView(d);
}

double CalibratedOptics::vignetting(double px, double py) const
{
    const double gain = camera_.vignettingGain({px - 0.5, py - 0.5});
    return gain > 0 ? 1.0 / gain : 1.0;
}

std::array<double, 3> CalibratedOptics::channelSensitivity() const
{
    return {camera_.gain * camera_.colour[0], camera_.gain * camera_.colour[1], camera_.gain * camera_.colour[2]};
}

} // namespace camhead::platform
