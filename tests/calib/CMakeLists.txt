camhead_add_test(test_calib
    SOURCES test_camera_models.cpp test_rig_validation.cpp test_importers.cpp test_rig_perturb.cpp
            test_photometric_fit.cpp
    LIBS camhead_calib camhead_lut camhead_hal_emu nlohmann_json::nlohmann_json)

# The photometric fit over many seeded truth rigs: run by hand, not by ctest (CPU budget).
# --capture reads camheadd's raw frames with camhead-calib's reader.
add_executable(photometric_sweep photometric_sweep.cpp ${CMAKE_SOURCE_DIR}/tools/calib/raw_frames.cpp
    ${CMAKE_SOURCE_DIR}/tools/calib/cli.cpp)
target_include_directories(photometric_sweep PRIVATE ${CMAKE_SOURCE_DIR}/tools/calib)
target_compile_definitions(photometric_sweep PRIVATE CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(photometric_sweep PRIVATE camhead_warnings camhead_calib camhead_image nlohmann_json::nlohmann_json)

# Rig calibration (issue #20 item 3) over seeded truth rigs at full size: run by hand, not by
# ctest (CPU budget). The header comment of rig_calibration_sweep.cpp says how.
add_executable(rig_calibration_sweep rig_calibration_sweep.cpp)
target_link_libraries(rig_calibration_sweep PRIVATE camhead_warnings camhead_rig_calibration camhead_calib
    camhead_hal_emu camhead_image)
target_compile_definitions(rig_calibration_sweep PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Rig calibration on the emulator's frames (quarter-size ring8, one seed; about 1.2 s) and intrinsics
# from a chessboard (the shared real photos against their published intrinsics).
camhead_add_test(test_rig_calibration SOURCES test_rig_calibration.cpp test_target_calibration.cpp
    LIBS camhead_rig_calibration camhead_calib camhead_hal_emu camhead_image)
target_compile_definitions(test_rig_calibration PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Rig calibration judged end to end through camheadd's panoramas (issue #20 item 5): run by hand;
# the header comment of calibration_stream_check.cpp says how.
add_executable(calibration_stream_check calibration_stream_check.cpp)
target_link_libraries(calibration_stream_check PRIVATE camhead_warnings camhead_rig_calibration camhead_calib
    camhead_lut camhead_hal_emu camhead_image)
