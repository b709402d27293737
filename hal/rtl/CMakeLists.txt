# camhead_hal_rtl: the RTL backend (header-only): MmioWindows over Verilator models of the
# PL cores in fpga-bitstreams/<design>/rtl, for tests/rtl.
add_library(camhead_hal_rtl INTERFACE)
target_include_directories(camhead_hal_rtl INTERFACE include)
target_link_libraries(camhead_hal_rtl INTERFACE camhead_hal)
