# Tests of camhead_pictures.
camhead_add_test(test_pictures
    SOURCES test_font.cpp test_legend.cpp test_chart.cpp test_lut_pictures.cpp test_flow_pictures.cpp
            test_exposure_charts.cpp
    LIBS camhead_pictures camhead_flow_viz camhead_lut camhead_calib camhead_image)

