camhead_add_test(test_exposure
    SOURCES test_auto_exposure.cpp test_hdr_classes.cpp test_controller.cpp test_response.cpp
    LIBS camhead_exposure camhead_lut camhead_calib camhead_hal_emu)

# The daemon's exposure modes on the pipeline interface.
camhead_add_test(test_exposure_pipeline SOURCES test_pipeline_modes.cpp
    LIBS camhead_exposure_pipeline camhead_lut camhead_calib)

# HDR pairs vs global exposure on the shared HDR maps, through the stitcher model and driver.
camhead_add_test(test_hdr_maps SOURCES test_hdr_maps.cpp
    LIBS camhead_exposure camhead_lut camhead_calib camhead_hal_emu camhead_drivers camhead_image
         camhead_platform camhead_regs)

# HDR placement over >= 20 generated scenes (issue 21): run by hand, not by ctest (CPU budget).
add_executable(hdr_scene_sweep hdr_scene_sweep.cpp)
target_link_libraries(hdr_scene_sweep PRIVATE camhead_warnings camhead_exposure camhead_lut camhead_calib
    camhead_hal_emu camhead_drivers camhead_image camhead_platform camhead_regs)
target_compile_definitions(hdr_scene_sweep PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# camhead-calib end to end (tools/calib), through the emulator in a cross build.
if(TARGET camhead-calib)
    camhead_add_test(test_calib_cli SOURCES test_calib_cli.cpp
        LIBS camhead_exposure camhead_hal_emu camhead_image nlohmann_json::nlohmann_json)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " calib_emulator)
    target_compile_definitions(test_calib_cli PRIVATE
        CAMHEAD_CALIB="$<TARGET_FILE:camhead-calib>" CAMHEAD_CALIB_EMULATOR="${calib_emulator}"
        CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}")
    add_dependencies(test_calib_cli camhead-calib)
endif()
