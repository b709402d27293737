# Benchmarks (Google Benchmark), built only with -DCAMHEAD_BENCH=ON and run by
# `tools/camhead bench`, never by ctest. Each executable is named bench_* and
# registers pairs "<entry>/ours" + "<entry>/baseline" (see bench_pair.hpp);
# tools/bench_report.py turns their JSON output into build/bench/results.json.
find_package(benchmark REQUIRED)

# camhead_add_bench(NAME SOURCES a.cpp LIBS lib1 lib2)
function(camhead_add_bench name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE benchmark::benchmark camhead_warnings ${ARG_LIBS})
endfunction()

camhead_add_bench(bench_mmio SOURCES bench_mmio.cpp LIBS camhead_hal camhead_hal_emu camhead_hal_linux)

# LUT build against OpenCV's warper maps + feather weights (libopencv-stitching-dev,
# a benchmark-only dependency).
find_package(OpenCV REQUIRED COMPONENTS core imgproc stitching)
camhead_add_bench(bench_lut SOURCES bench_lut.cpp LIBS camhead_lut camhead_calib ${OpenCV_LIBS})
target_include_directories(bench_lut SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(bench_lut PRIVATE CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Golden stitcher throughput against OpenCV remap + weighted accumulation, and
# the machine's memory bandwidth in the same run.
camhead_add_bench(bench_stitch SOURCES bench_stitch.cpp
    LIBS camhead_hal_emu camhead_lut camhead_calib ${OpenCV_LIBS})
target_include_directories(bench_stitch SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(bench_stitch PRIVATE CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Flow-filter against OpenCV DIS and Farneback (libopencv-video-dev, benchmark-only).
find_package(OpenCV REQUIRED COMPONENTS core imgproc video)
camhead_add_bench(bench_flow SOURCES bench_flow.cpp LIBS camhead_flow camhead_image ${OpenCV_LIBS})
target_include_directories(bench_flow SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(bench_flow PRIVATE CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}")

# HDR: response recovery vs cv::createCalibrateDebevec, merge + tone map vs cv::MergeDebevec +
# TonemapReinhard (libopencv-photo-dev, pulled in by libopencv-stitching-dev).
find_package(OpenCV REQUIRED COMPONENTS core imgproc photo)
camhead_add_bench(bench_hdr SOURCES bench_hdr.cpp
    LIBS camhead_exposure camhead_lut camhead_calib camhead_hal_emu camhead_drivers camhead_image
         camhead_platform camhead_regs ${OpenCV_LIBS})
target_include_directories(bench_hdr SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(bench_hdr PRIVATE CAMHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}")

# camheadd with one web viewer attached against the same run without --http (issue 23: within 5 %).
camhead_add_bench(bench_web SOURCES bench_web.cpp LIBS PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json)
add_dependencies(bench_web camheadd)
target_compile_definitions(bench_web PRIVATE CAMHEAD_CAMHEADD="$<TARGET_FILE:camheadd>"
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}")

# The emulated head's main job (issue 19): the receiver model against capture::importFrame,
# and camheadd's frame time and first panorama against CAMHEAD_BENCH_BASELINE_DAEMON.
camhead_add_bench(bench_emu_stream SOURCES bench_emu_stream.cpp
    LIBS camhead_hal_emu camhead_capture camhead_regs nlohmann_json::nlohmann_json)
add_dependencies(bench_emu_stream camheadd)
target_compile_definitions(bench_emu_stream PRIVATE CAMHEAD_CAMHEADD="$<TARGET_FILE:camheadd>"
    CAMHEAD_DATA_DIR="${CAMHEAD_DATA_DIR}")
