# camhead-calib: radiometric calibration (camera response curves from exposure brackets, vignetting
# from flat-field frames, per-camera gain and colour from overlaps), geometric rig calibration from
# captures of a natural scene (rig), each camera's lens from chessboard views (intrinsics) — both
# need OpenCV, see firmware/calib/CMakeLists.txt — and truth rigs for the emulator (perturb).
add_executable(camhead-calib camhead_calib.cpp cli.cpp raw_frames.cpp photometric_command.cpp rig_command.cpp
    intrinsics_command.cpp)
target_link_libraries(camhead-calib PRIVATE camhead_calib camhead_rig_calibration camhead_exposure camhead_image camhead_pictures camhead_version
    nlohmann_json::nlohmann_json camhead_warnings)
