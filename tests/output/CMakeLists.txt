camhead_add_test(test_edid SOURCES test_edid.cpp LIBS camhead_edid)
