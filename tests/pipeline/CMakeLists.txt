# Camera ports: both sensor drivers through the same port code on emu-mixed4 (three IMX219 on
# I2C behind two switches, a CMV12000 on SPI).
camhead_add_test(test_camera_ports SOURCES test_camera_ports.cpp
    LIBS camhead_pipeline camhead_board camhead_hal_emu nlohmann_json::nlohmann_json)

# camheadd on emu-mixed4: the inventory, a degraded stream with the CMV12000 dropped.
camhead_add_test(test_camheadd_mixed SOURCES test_camheadd_mixed.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_camheadd_mixed camheadd)
if(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " camhead_run_prefix)
    target_compile_definitions(test_camheadd_mixed PRIVATE CAMHEAD_RUN_PREFIX="${camhead_run_prefix} ")
endif()

# camheadd and camhead-diag on rtl-ring8 (the receivers and the stitcher verilated under the
# unchanged firmware) against the emulated twin emu-ring8-small: panoramas byte for byte, the
# lut-crc fault, a register read. Only where the co-simulation backend is built.
if(CAMHEAD_RTL AND NOT CMAKE_CROSSCOMPILING)
    camhead_add_test(test_camheadd_rtl SOURCES test_camheadd_rtl.cpp LIBS nlohmann_json::nlohmann_json)
    add_dependencies(test_camheadd_rtl camheadd camhead-diag)
    target_compile_definitions(test_camheadd_rtl PRIVATE CAMHEAD_DIAG="$<TARGET_FILE:camhead-diag>")
endif()
camhead_add_test(test_lut_cache SOURCES test_lut_cache.cpp LIBS camhead_pipeline)
