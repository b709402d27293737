# camhead-calib: radiometric calibration (camera response curves from exposure brackets, vignetting
# from flat-field frames) and
# truth rigs for the emulator (perturb).
add_executable(camhead-calib camhead_calib.cpp cli.cpp raw_frames.cpp)
target_link_libraries(camhead-calib PRIVATE camhead_calib camhead_exposure camhead_image camhead_pictures camhead_version
    nlohmann_json::nlohmann_json camhead_warnings)
