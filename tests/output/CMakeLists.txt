camhead_add_test(test_edid SOURCES test_edid.cpp LIBS camhead_edid)
# GCC 12 reports a false -Wmaybe-uninitialized inside libstdc++'s <regex> (std::function
# moves in the NFA) when the sanitizers are on; the test parses edid-decode's output with it.
target_compile_options(test_edid PRIVATE -Wno-maybe-uninitialized)
camhead_add_test(test_mode_select SOURCES test_mode_select.cpp LIBS camhead_output)
camhead_add_test(test_adv7511 SOURCES test_adv7511.cpp LIBS camhead_drivers camhead_hal_emu camhead_edid)
camhead_add_test(test_hdmi_output SOURCES test_hdmi_output.cpp
    LIBS camhead_output camhead_drivers camhead_hal_emu camhead_image camhead_lut)
target_include_directories(test_hdmi_output PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../hal_linux)
camhead_add_test(test_vtc_scanout SOURCES test_vtc_scanout.cpp LIBS camhead_drivers camhead_hal_emu)
camhead_add_test(test_hdmi_sink SOURCES test_hdmi_sink.cpp LIBS camhead_output_sinks camhead_board)
target_include_directories(test_hdmi_sink PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../hal_linux)
camhead_add_test(test_uvc SOURCES test_uvc.cpp LIBS camhead_uvc)
target_include_directories(test_uvc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../hal_linux)
camhead_add_test(test_uvc_stream SOURCES test_uvc_stream.cpp LIBS camhead_uvc)
camhead_add_test(test_frame_sink SOURCES test_frame_sink.cpp LIBS camhead_pipeline camhead_image)
