# camhead_lut: panorama grids, the LUT builder (camera selection, projection, blending
# weights in fixed point) and the binary LUT format of fpga-bitstreams/panohead/lut-format.md.
find_package(Threads REQUIRED)

add_library(camhead_lut
    src/panorama_grid.cpp
    src/unity_weights.cpp
    src/lut.cpp
    src/lut_file.cpp
    src/lut_builder.cpp
    src/partition.cpp
    src/lut_mesh.cpp)
target_include_directories(camhead_lut PUBLIC include)
target_link_libraries(camhead_lut
    PUBLIC camhead_calib camhead_base camhead_lutfmt
    PRIVATE Threads::Threads nlohmann_json::nlohmann_json camhead_warnings)
