camhead_add_test(test_flow_filter
    SOURCES test_flow_filter.cpp test_flow_viz.cpp
    LIBS camhead_flow camhead_image)
