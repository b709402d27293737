# camhead_budget: the DDR bandwidth and memory a board and mode need (camhead-diag budget,
# camheadd's start-up check, the DMA pool of each board's overlay).
add_library(camhead_budget src/budget.cpp)
target_include_directories(camhead_budget PUBLIC include)
target_link_libraries(camhead_budget
    PUBLIC camhead_board camhead_calib camhead_regs camhead_hal
    PRIVATE camhead_drivers camhead_lut camhead_warnings)
