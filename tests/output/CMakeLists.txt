camhead_add_test(test_edid SOURCES test_edid.cpp LIBS camhead_edid)
camhead_add_test(test_mode_select SOURCES test_mode_select.cpp LIBS camhead_output)
camhead_add_test(test_adv7511 SOURCES test_adv7511.cpp LIBS camhead_drivers camhead_hal_emu camhead_edid)
