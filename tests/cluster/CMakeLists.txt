# The tile link (issue #22, docs/tile-link.md): framing and its refusals, the concentrator's
# assembly against lut::stitchPartitioned (byte for byte), frame order, a late and a missing
# cluster, hostile peers on a real socket; PTP's board keys, config files and pmc parser.
camhead_add_test(test_tile_link
    SOURCES test_tile_link.cpp test_ptp.cpp
    LIBS camhead_cluster camhead_lut camhead_calib camhead_board nlohmann_json::nlohmann_json)

# The unchanged camheadd as two clusters and a concentrator (several small processes), one
# ctest entry per case (each about 1.2-1.7 s natively).
add_executable(test_cluster_daemon test_cluster_daemon.cpp)
target_link_libraries(test_cluster_daemon PRIVATE camhead_catch_main camhead_warnings camhead_lut camhead_calib
    camhead_image nlohmann_json::nlohmann_json)
add_dependencies(test_cluster_daemon camheadd)
foreach(tag run fault refuse)
    add_test(NAME test_cluster_daemon_${tag} COMMAND test_cluster_daemon "[${tag}]")
    set_tests_properties(test_cluster_daemon_${tag} PROPERTIES TIMEOUT 300)
endforeach()
if(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " cluster_run_prefix)
    target_compile_definitions(test_cluster_daemon PRIVATE CAMHEAD_RUN_PREFIX="${cluster_run_prefix} ")
endif()

# Byte-identity of an assembled panorama with the single-board golden stitch at any size
# (bsp/emu-gigaeye/run.sh GOLDEN=1): run by hand, not by ctest.
add_executable(gigaeye_golden gigaeye_golden.cpp)
target_link_libraries(gigaeye_golden PRIVATE camhead_warnings camhead_lut camhead_image nlohmann_json::nlohmann_json)
