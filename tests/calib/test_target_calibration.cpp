// Intrinsics from a chessboard (camhead/calib/target_calibration.hpp): bad input refused. The fit
// on real photos (the shared chessboard set against the intrinsics OpenCV publishes for them) is
// checked end to end through camhead-calib intrinsics (tests/exposure/test_calib_cli.cpp).
#include "camhead/calib/target_calibration.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

using namespace camhead;
using namespace camhead::calib;

TEST_CASE("target calibration refuses what it cannot use", "[calib][target]")
{
    if (!haveTargetCalibration()) {
        CHECK_FALSE(findChessboard({4, 4, std::vector<std::uint8_t>(16)}, {}));
        return;
    }
    const ChessboardSpec board{4, 3, 10};
    GreyImage blank{64, 48, std::vector<std::uint8_t>(64 * 48, 128)};
    auto none = findChessboard(blank, board);
    REQUIRE(none);
    CHECK_FALSE(*none); // no board: nothing, not an error
    CHECK(findChessboard(blank, {2, 2, 10}).error().code() == Errc::invalid_argument);
    CHECK(findChessboard({64, 48, {}}, board).error().code() == Errc::invalid_argument);
    CHECK(findChessboard(blank, {4, 3, -1}).error().code() == Errc::invalid_argument);

    Camera cam;
    cam.id = "c";
    cam.width = 64;
    cam.height = 48;
    cam.fx = cam.fy = 60;
    cam.cx = 31.5;
    cam.cy = 23.5;
    TargetCorners grid;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            grid.emplace_back(20 + 8 * c, 16 + 8 * r);
    auto two = calibrateFromTarget(cam, {grid, grid}, board);
    REQUIRE_FALSE(two);
    CHECK(two.error().code() == Errc::invalid_argument);
    CHECK(two.error().message().find("at least 3") != std::string::npos);
    TargetCorners outside = grid;
    outside[5] = {70, 10};
    CHECK(calibrateFromTarget(cam, {grid, grid, outside}, board).error().code() == Errc::invalid_argument);
    TargetCorners shortView(grid.begin(), grid.end() - 1);
    CHECK(calibrateFromTarget(cam, {grid, grid, shortView}, board).error().code() == Errc::invalid_argument);
    Camera ftheta = cam;
    ftheta.model = LensModel::ftheta;
    CHECK(calibrateFromTarget(ftheta, {grid, grid, grid}, board).error().code() == Errc::invalid_argument);
    // Three identical views cannot determine a lens: refused or fitted, never a crash or a
    // camera outside the model's range.
    auto same = calibrateFromTarget(cam, {grid, grid, grid}, board);
    if (same) {
        CHECK(std::isfinite(same->camera.fx));
        CHECK(same->camera.fx > 0);
    } else {
        CHECK(same.error().code() == Errc::refused);
    }
}
