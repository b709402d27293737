# Device-tree overlays: compiled with dtc -@, applied onto the real base trees, checked with fdtget.
find_program(CAMHEAD_FDTOVERLAY fdtoverlay)
find_program(CAMHEAD_FDTGET fdtget)
if(NOT CAMHEAD_DTC OR NOT CAMHEAD_FDTOVERLAY OR NOT CAMHEAD_FDTGET)
    message(STATUS "tests/bsp: device-tree-compiler (dtc, fdtoverlay, fdtget) not found; overlay tests skipped")
    return()
endif()
camhead_add_test(test_bsp_overlays SOURCES test_overlays.cpp
    LIBS camhead_board camhead_budget camhead_calib camhead_regs nlohmann_json::nlohmann_json)
target_compile_definitions(test_bsp_overlays PRIVATE
    CAMHEAD_DTC="${CAMHEAD_DTC}" CAMHEAD_FDTOVERLAY="${CAMHEAD_FDTOVERLAY}"
    CAMHEAD_FDTGET="${CAMHEAD_FDTGET}" CAMHEAD_PYTHON="${Python3_EXECUTABLE}")
add_dependencies(test_bsp_overlays camhead_overlays)
