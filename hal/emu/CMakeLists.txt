# camhead_hal_emu: emulated backends and device models, deterministic in virtual time.
add_library(camhead_hal_emu
    src/virtual_clock.cpp
    src/mmio_model.cpp
    src/register_file.cpp
    src/i2c_model.cpp
    src/pca9548.cpp
    src/spi_model.cpp
    src/gpio_sim.cpp
    src/memory.cpp
    src/event.cpp
    src/sensor_renderer.cpp
    src/imx219_model.cpp
    src/cmv12000_model.cpp
    src/scene.cpp
    src/camrx_model.cpp
    src/stitcher_model.cpp
    src/vtc_model.cpp
    src/scanout_model.cpp
    src/sysmon_model.cpp
    src/flow_model.cpp
    src/adv7511_model.cpp
    src/capture_sink.cpp)
target_include_directories(camhead_hal_emu PUBLIC include)
target_link_libraries(camhead_hal_emu PUBLIC camhead_hal camhead_regs camhead_chip_regs PRIVATE camhead_warnings)
# The flow IP model runs the fixed-point datapath of the golden model, the leaf
# camhead_flow_kernel (hal/kernels), not firmware/flow; camrx demosaics with camhead_demosaic;
# the stitcher blends multi-band with camhead_multiband.
target_link_libraries(camhead_hal_emu PUBLIC camhead_flow_kernel camhead_multiband PRIVATE camhead_demosaic)
