camhead_add_test(test_flow_filter
    SOURCES test_flow_filter.cpp test_flow_viz.cpp test_spherepix.cpp
    LIBS camhead_flow camhead_flow_viz camhead_image)

# The flow IP through its driver on the emulated core.
camhead_add_test(test_flow_ip
    SOURCES test_flow_ip.cpp
    LIBS camhead_drivers camhead_hal_emu camhead_flow camhead_regs)
