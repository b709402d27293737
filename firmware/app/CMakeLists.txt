# camheadd, the camera-head daemon.
add_executable(camheadd camheadd.cpp options.cpp tonemap_names.cpp preflight.cpp inventory.cpp stop_signal.cpp
    daemon.cpp daemon_commands.cpp daemon_stats.cpp daemon_pictures.cpp daemon_web.cpp daemon_cluster.cpp)
target_link_libraries(camheadd PRIVATE camhead_pipeline camhead_output_sinks camhead_control camhead_platform camhead_board camhead_budget camhead_calib camhead_lut camhead_cluster camhead_image camhead_hal camhead_version camhead_service nlohmann_json::nlohmann_json camhead_warnings)
target_link_libraries(camheadd PRIVATE camhead_exposure_pipeline) # --ae on|global
target_link_libraries(camheadd PRIVATE camhead_hal_emu camhead_capture_emu) # emulated boards (EmuOptions)
target_link_libraries(camheadd PRIVATE camhead_flow_viz) # --flow on
target_link_libraries(camheadd PRIVATE camhead_web camhead_pictures) # --http; legends on the LUT maps, flow pictures, exposure chart
