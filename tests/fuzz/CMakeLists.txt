# libFuzzer targets, one per parser (configure with -DCAMHEAD_FUZZ=ON and clang; see
# README.md here and `tools/camhead fuzz`). Each target's seeds are seeds/<name without fuzz_>/.
# `fuzz_all` builds every target and only the libraries they need.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAMHEAD_FUZZ needs clang (libFuzzer): CC=clang-16 CXX=clang++-16")
endif()

add_custom_target(fuzz_all)

# camhead_add_fuzzer(NAME SOURCES a.cpp LIBS lib...)
function(camhead_add_fuzzer name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE camhead_warnings ${ARG_LIBS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all ${name})
endfunction()

camhead_add_fuzzer(fuzz_control_line SOURCES fuzz_control_line.cpp LIBS camhead_control)
camhead_add_fuzzer(fuzz_board SOURCES fuzz_board.cpp LIBS camhead_board)
foreach(format camhead opencv kalibr surround360)
    camhead_add_fuzzer(fuzz_rig_${format} SOURCES fuzz_rig_${format}.cpp LIBS camhead_calib)
endforeach()
# options.cpp and the tone-map names it uses are compiled into camheadd only, so here too.
camhead_add_fuzzer(fuzz_config SOURCES fuzz_config.cpp ${CMAKE_SOURCE_DIR}/firmware/app/options.cpp
    ${CMAKE_SOURCE_DIR}/firmware/app/tonemap_names.cpp
    LIBS camhead_pipeline camhead_exposure camhead_hal camhead_web nlohmann_json::nlohmann_json)
target_include_directories(fuzz_config PRIVATE ${CMAKE_SOURCE_DIR}/firmware/app)
camhead_add_fuzzer(fuzz_lut SOURCES fuzz_lut.cpp LIBS camhead_lut)
camhead_add_fuzzer(fuzz_edid SOURCES fuzz_edid.cpp LIBS camhead_edid)
camhead_add_fuzzer(fuzz_bundle SOURCES fuzz_bundle.cpp LIBS camhead_update)
camhead_add_fuzzer(fuzz_manifest SOURCES fuzz_manifest.cpp LIBS camhead_update)
camhead_add_fuzzer(fuzz_usb SOURCES fuzz_usb.cpp LIBS camhead_usb camhead_hal_emu)
# The concentrator's end of the tile link (firmware/cluster) against hostile cluster boards.
camhead_add_fuzzer(fuzz_tile_link SOURCES fuzz_tile_link.cpp LIBS camhead_cluster camhead_lut camhead_calib)
target_compile_definitions(fuzz_tile_link PRIVATE CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
foreach(format png jpeg exr)
    camhead_add_fuzzer(fuzz_${format} SOURCES fuzz_image.cpp LIBS camhead_image)
endforeach()
