# camhead-diag: register-level diagnostics on a board's HAL or through camheadd's control socket.

# The control-socket client on its own, so tests can drive it against a fake daemon.
add_library(camhead_diag_client STATIC control_client.cpp)
target_include_directories(camhead_diag_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(camhead_diag_client PUBLIC camhead_hal nlohmann_json::nlohmann_json
    PRIVATE camhead_warnings)

add_executable(camhead-diag camhead_diag.cpp session.cpp emu_faults.cpp regs_cmd.cpp bus_cmd.cpp edid_cmd.cpp phys_mem.cpp
    info_cmd.cpp selftest.cpp)
target_link_libraries(camhead-diag PRIVATE camhead_diag_client camhead_pipeline camhead_platform
    camhead_drivers camhead_board camhead_lut camhead_edid camhead_regs camhead_warnings)
