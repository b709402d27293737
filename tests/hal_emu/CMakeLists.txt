camhead_add_test(test_hal_emu
    SOURCES test_virtual_clock.cpp test_mmio.cpp test_i2c.cpp test_spi.cpp test_gpio.cpp
            test_memory.cpp test_event.cpp test_sensor_render.cpp test_cmv12000_model.cpp
            test_output_models.cpp test_sysmon_model.cpp test_stitcher_model.cpp
            test_stitcher_adaptive.cpp test_multiband_kernel.cpp test_view_quality.cpp
    LIBS camhead_hal_emu camhead_lut camhead_calib camhead_multiband camhead_image)
# The chip register maps against the emulated chips, and the generator on broken maps.
camhead_add_test(test_chip_regs SOURCES test_chip_regs.cpp
    LIBS camhead_hal_emu camhead_chip_regs nlohmann_json::nlohmann_json)
target_compile_definitions(test_chip_regs PRIVATE
    CAMHEAD_PYTHON3="${Python3_EXECUTABLE}"
    CAMHEAD_CHIPMAP_GEN="${CAMHEAD_CHIPMAP_GEN}"
    CAMHEAD_CHIPMAP_DIR="${CAMHEAD_CHIPMAP_DIR}")

# Seam visibility of feather, Gaussian and multi-band blending on the shared photo (issue 21):
# run by hand, not by ctest (CPU budget).
add_executable(blend_seams blend_seams.cpp)
target_link_libraries(blend_seams PRIVATE camhead_warnings camhead_hal_emu camhead_lut camhead_calib camhead_image)
target_compile_definitions(blend_seams PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# ROI views against the panorama's crop on the shared photo (issue 21 item 4): run by hand, not
# by ctest (full size: 8 sensors of 1640x1232 rendered); test_hal_emu [view] is the reduced check.
add_executable(view_sharpness view_sharpness.cpp)
target_link_libraries(view_sharpness PRIVATE camhead_warnings camhead_hal_emu camhead_lut camhead_calib camhead_image)
target_compile_definitions(view_sharpness PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
