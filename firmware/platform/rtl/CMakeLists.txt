# camhead_platform_rtl: the Verilator co-simulation backend of the emulated head (boards with
# "cosim": "verilator", bsp/rtl-ring8): camrx and stitcher verilated from
# fpga-bitstreams/panohead/rtl, their AXI masters served from the emulated DDR. A library of its
# own so that only it links Verilator's runtime and generated C++; camhead_platform links it
# PRIVATE and reaches it through hal/rtl's Verilator-free cosim.hpp. Native builds with
# CAMHEAD_RTL only (firmware/platform/CMakeLists.txt decides).
find_package(verilator REQUIRED HINTS $ENV{VERILATOR_ROOT} /usr/share/verilator)

set(panohead_rtl ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead/rtl)
set(panohead_gen ${CAMHEAD_REGMAP_RTL_DIR}/panohead)

add_library(camhead_platform_rtl STATIC src/verilator_backend.cpp)
target_include_directories(camhead_platform_rtl PUBLIC include)
target_link_libraries(camhead_platform_rtl
    PUBLIC camhead_hal_rtl camhead_hal_emu camhead_regs camhead_board
    PRIVATE camhead_warnings)
add_dependencies(camhead_platform_rtl camhead_regs_generated)

foreach(core IN ITEMS camrx stitcher)
    set(sv)
    file(GLOB core_sv CONFIGURE_DEPENDS ${panohead_rtl}/${core}*.sv)
    set_source_files_properties(${panohead_gen}/panohead_${core}_regs.sv ${panohead_gen}/${core}_defs.svh
        PROPERTIES GENERATED TRUE)
    verilate(camhead_platform_rtl SOURCES ${core_sv} ${panohead_gen}/panohead_${core}_regs.sv
        TOP_MODULE ${core} PREFIX V${core}
        INCLUDE_DIRS ${panohead_gen}
        VERILATOR_ARGS --x-assign unique --x-initial unique)
    target_include_directories(camhead_platform_rtl SYSTEM PRIVATE
        ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/camhead_platform_rtl.dir/V${core}.dir)
endforeach()
# Verilator's runtime headers and generated C++ are not ours: system includes, no warnings,
# no debug info (it only slows their build).
target_include_directories(camhead_platform_rtl SYSTEM PRIVATE ${VERILATOR_ROOT}/include ${VERILATOR_ROOT}/include/vltstd)
camhead_quiet_foreign_sources(camhead_platform_rtl -w -g0)
