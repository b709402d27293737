# The PL cores in RTL (fpga-bitstreams/<design>/rtl), verilated and driven through the RTL HAL
# backend by the unchanged drivers; plus a Yosys synthesis check of every core. Native builds
# only (Verilator's C++ is built for the host; the cross stages skip them).
if(CMAKE_CROSSCOMPILING OR NOT CAMHEAD_RTL)
    return()
endif()
find_package(verilator REQUIRED HINTS $ENV{VERILATOR_ROOT} /usr/share/verilator)

set(panohead_rtl ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead/rtl)
set(panohead_gen ${CAMHEAD_REGMAP_RTL_DIR}/panohead)

# camhead_add_rtl_test(NAME TOP top SOURCES a.sv ... REGS ip ...)
function(camhead_add_rtl_test name)
    cmake_parse_arguments(ARG "" "TOP" "SOURCES;REGS;TEST_SOURCES;LIBS" ${ARGN})
    set(sv)
    foreach(source IN LISTS ARG_SOURCES)
        list(APPEND sv ${panohead_rtl}/${source})
    endforeach()
    foreach(ip IN LISTS ARG_REGS)
        list(APPEND sv ${panohead_gen}/panohead_${ip}_regs.sv)
        set_source_files_properties(${panohead_gen}/panohead_${ip}_regs.sv
            ${panohead_gen}/${ip}_defs.svh PROPERTIES GENERATED TRUE)
    endforeach()
    camhead_add_test(${name} SOURCES ${ARG_TEST_SOURCES} LIBS camhead_hal_rtl ${ARG_LIBS})
    add_dependencies(${name} camhead_regs_generated)
    verilate(${name} SOURCES ${sv} TOP_MODULE ${ARG_TOP} PREFIX V${ARG_TOP}
        INCLUDE_DIRS ${panohead_gen}
        VERILATOR_ARGS -Wall --x-assign unique --x-initial unique)
    # Verilator's runtime headers and generated C++ are not ours: system includes, no warnings.
    target_include_directories(${name} SYSTEM PRIVATE ${VERILATOR_ROOT}/include
        ${VERILATOR_ROOT}/include/vltstd ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/${name}.dir/V${ARG_TOP}.dir)
    camhead_quiet_foreign_sources(${name} -w)
endfunction()

camhead_add_rtl_test(test_rtl_sysid TOP sysid SOURCES sysid.sv REGS sysid
    TEST_SOURCES test_rtl_sysid.cpp LIBS camhead_drivers camhead_hal_emu camhead_regs)
camhead_add_rtl_test(test_rtl_vtc TOP vtc SOURCES vtc.sv REGS vtc
    TEST_SOURCES test_rtl_vtc.cpp LIBS camhead_hal_emu camhead_regs)
camhead_add_rtl_test(test_rtl_scanout TOP scanout SOURCES scanout.sv REGS scanout
    TEST_SOURCES test_rtl_scanout.cpp LIBS camhead_hal_emu camhead_regs)
camhead_add_rtl_test(test_rtl_camrx TOP camrx SOURCES camrx.sv camrx_linebuf.sv REGS camrx
    TEST_SOURCES test_rtl_camrx.cpp LIBS camhead_drivers camhead_hal_emu camhead_regs)
camhead_add_rtl_test(test_rtl_stitcher TOP stitcher SOURCES stitcher.sv stitcher_gamma_rom.sv stitcher_range_rom.sv stitcher_log2_rom.sv REGS stitcher
    TEST_SOURCES test_rtl_stitcher.cpp LIBS camhead_drivers camhead_hal_emu camhead_regs camhead_lut camhead_calib camhead_board)

# Synthesis: every core through Yosys' synth_xilinx (7-series), no latches, resources printed.
find_program(YOSYS_PROGRAM yosys REQUIRED)
add_test(NAME rtl_synth_yosys
    COMMAND ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead/synth/yosys_check.sh
            ${YOSYS_PROGRAM} ${panohead_rtl} ${panohead_gen} ${CMAKE_CURRENT_BINARY_DIR}/synth)
set_tests_properties(rtl_synth_yosys PROPERTIES TIMEOUT 600)

# The top level (panohead_top) and its tests live in their own file.
include(${CMAKE_CURRENT_SOURCE_DIR}/top.cmake OPTIONAL)
