# Tests of camhead_pictures.
camhead_add_test(test_pictures
    SOURCES test_font.cpp test_legend.cpp test_chart.cpp test_lut_pictures.cpp test_flow_pictures.cpp
            test_exposure_charts.cpp
    LIBS camhead_pictures camhead_flow_viz camhead_lut camhead_calib camhead_image)

# camhead-calib response --plot end to end (tools/calib), through the emulator in a cross build.
if(TARGET camhead-calib)
    camhead_add_test(test_calib_plot_cli SOURCES test_calib_plot_cli.cpp LIBS camhead_image)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " calib_emulator)
    target_compile_definitions(test_calib_plot_cli PRIVATE
        CAMHEAD_CALIB="$<TARGET_FILE:camhead-calib>" CAMHEAD_CALIB_EMULATOR="${calib_emulator}")
    add_dependencies(test_calib_plot_cli camhead-calib)
endif()
