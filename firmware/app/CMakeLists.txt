# camheadd, the camera-head daemon.
add_executable(camheadd camheadd.cpp)
target_link_libraries(camheadd PRIVATE camhead_pipeline camhead_platform camhead_board camhead_calib camhead_lut camhead_image camhead_warnings)
