camhead_add_test(test_exposure
    SOURCES test_auto_exposure.cpp test_hdr_classes.cpp test_controller.cpp
    LIBS camhead_exposure camhead_lut camhead_calib)
