# Cross build for Zynq-7000 (dual Cortex-A9 with NEON, armhf) with Debian's cross toolchain
# (g++-arm-linux-gnueabihf) and Debian multiarch target libraries
# (dpkg --add-architecture armhf; apt-get install libgpiod-dev:armhf libstdc++6:armhf ...).
#
#   cmake -S . -B build-armhf -G Ninja -DCMAKE_TOOLCHAIN_FILE=bsp/toolchains/arm-linux-gnueabihf.cmake
#   cmake --build build-armhf
#   ctest --test-dir build-armhf     # every test binary runs under qemu-arm-static
#
# tools/camhead cross armhf [--test] does all of this.
#
set(CAMHEAD_CROSS_TRIPLE arm-linux-gnueabihf)
set(CAMHEAD_CROSS_PROCESSOR arm)
set(CAMHEAD_CROSS_CPU_FLAGS "-mcpu=cortex-a9 -mfpu=neon -mfloat-abi=hard")
set(CAMHEAD_CROSS_QEMU qemu-arm-static)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
