# Linux backends against memfds, temp files and fake sysfs trees; [hw] cases
# run only where the device exists.
camhead_add_test(test_hal_linux
    SOURCES
        test_sysfs.cpp
        test_mapped_window.cpp
        test_uio.cpp
        test_udmabuf.cpp
        test_fpga_manager.cpp
        test_i2c_dev.cpp
        test_spi_dev.cpp
        test_gpiod.cpp
    LIBS camhead_hal_linux)
# The sysfs helper is internal to the library; its test reaches into src/.
target_include_directories(test_hal_linux PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../hal/linux/src)
