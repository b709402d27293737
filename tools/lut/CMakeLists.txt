# camhead-lut: build, inspect and verify stitcher LUTs; coverage and seam maps as PNG.
find_package(PNG REQUIRED)

add_executable(camhead-lut camhead_lut.cpp lut_images.cpp png_writer.cpp)
target_link_libraries(camhead-lut PRIVATE camhead_lut camhead_calib camhead_version nlohmann_json::nlohmann_json
    PNG::PNG camhead_warnings)
