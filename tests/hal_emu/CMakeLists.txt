camhead_add_test(test_hal_emu
    SOURCES test_virtual_clock.cpp test_mmio.cpp test_i2c.cpp test_spi.cpp test_gpio.cpp
            test_memory.cpp test_event.cpp test_sensor_render.cpp test_cmv12000_model.cpp
            test_output_models.cpp test_sysmon_model.cpp test_stitcher_model.cpp
            test_stitcher_adaptive.cpp
    LIBS camhead_hal_emu camhead_lut camhead_calib)
