# camhead-lut: build, inspect and verify stitcher LUTs; coverage and seam maps as PNG.
add_executable(camhead-lut camhead_lut.cpp)
target_link_libraries(camhead-lut PRIVATE camhead_lut camhead_calib camhead_pictures camhead_image
    camhead_version nlohmann_json::nlohmann_json camhead_warnings)
