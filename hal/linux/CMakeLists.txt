# camhead_hal_linux: the HAL on a real board (UIO, /dev/mem, i2c-dev, spidev,
# libgpiod 1.6, u-dma-buf, fpga_manager).
add_library(camhead_hal_linux
    src/os_error.cpp
    src/sysfs.cpp
    src/unique_fd.cpp
    src/mapped_region.cpp
    src/mapped_window.cpp
    src/dev_mem_window.cpp
    src/uio_window.cpp
    src/uio_event.cpp
    src/uio_device.cpp
    src/i2c_dev_bus.cpp
    src/spi_dev_device.cpp
    src/gpiod_line.cpp
    src/gpiod_provider.cpp
    src/udmabuf_pool.cpp
    src/udmabuf_buffer.cpp
    src/udmabuf_allocator.cpp
    src/fpga_manager.cpp)
target_include_directories(camhead_hal_linux PUBLIC include PRIVATE src)
# 64-bit off_t on 32-bit ARM too (Zynq-7000), so mmap offsets above 2 GiB work.
target_compile_definitions(camhead_hal_linux PRIVATE _FILE_OFFSET_BITS=64)
target_link_libraries(camhead_hal_linux
    PUBLIC camhead_hal
    PRIVATE camhead_warnings PkgConfig::GPIOD)
