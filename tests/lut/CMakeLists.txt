camhead_add_test(test_lut
    SOURCES test_panorama_grid.cpp test_lut_builder.cpp test_lut_file.cpp
    LIBS camhead_lut camhead_calib)
