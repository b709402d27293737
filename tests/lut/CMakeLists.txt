camhead_add_test(test_lut
    SOURCES test_panorama_grid.cpp test_lut_builder.cpp test_lut_file.cpp test_lut_reference.cpp
        test_lat_range.cpp test_lut_mesh.cpp
    LIBS camhead_lut camhead_calib)

# camhead-lut end to end (tools/lut); in a cross build it runs through the
# emulator (CMAKE_CROSSCOMPILING_EMULATOR is a list; empty natively).
if(TARGET camhead-lut)
    camhead_add_test(test_lut_cli SOURCES test_lut_cli.cpp LIBS)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " lut_emulator)
    target_compile_definitions(test_lut_cli PRIVATE
        CAMHEAD_LUT="$<TARGET_FILE:camhead-lut>" CAMHEAD_LUT_EMULATOR="${lut_emulator}")
    add_dependencies(test_lut_cli camhead-lut)
endif()

# lut-format.md's layout tables are generated from fpga-bitstreams/panohead/lut-header.json
# (tools/regmap/lutfmt_gen.py --doc): fails when the prose page has drifted from the JSON.
add_test(NAME test_lut_format_doc
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/regmap/lutfmt_gen.py
        ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead/lut-header.json
        --check-doc ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead/lut-format.md)

# The generated LUT layout against lut-header.json, and serializeLut's bytes through it.
camhead_add_test(test_lut_format
    SOURCES test_lut_format.cpp
    LIBS camhead_lut camhead_regs nlohmann_json::nlohmann_json)

# Partitioned LUTs (issue #22, docs/lut-partition.md): coverage, determinism, the partitioned
# golden stitch against StitcherModel (the comparison is here, not in firmware/lut: layering),
# verifyPartition's refusals and, when the tool is built, camhead-lut partition / verify.
camhead_add_test(test_lut_partition
    SOURCES test_lut_partition.cpp
    LIBS camhead_lut camhead_calib camhead_hal_emu camhead_regs nlohmann_json::nlohmann_json)
if(TARGET camhead-lut)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " partition_emulator)
    target_compile_definitions(test_lut_partition PRIVATE
        CAMHEAD_LUT="$<TARGET_FILE:camhead-lut>" CAMHEAD_LUT_EMULATOR="${partition_emulator}")
    add_dependencies(test_lut_partition camhead-lut)
endif()

# LUT v2 (mesh) against v1 on the shared photo through the stitcher golden model (issue #19):
# run by hand, not by ctest (renders the ring's 8 sensors): build/tests/lut/lut_mesh_psnr.
add_executable(lut_mesh_psnr lut_mesh_psnr.cpp)
target_link_libraries(lut_mesh_psnr PRIVATE camhead_warnings camhead_hal_emu camhead_lut camhead_calib camhead_image)
target_include_directories(lut_mesh_psnr PRIVATE ${CMAKE_SOURCE_DIR}/tests/hal_emu)
target_compile_definitions(lut_mesh_psnr PRIVATE
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}" CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
