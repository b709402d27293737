# Cross build for Zynq UltraScale+ MPSoC (quad Cortex-A53, aarch64) with Debian's cross toolchain
# (g++-aarch64-linux-gnu) and Debian multiarch target libraries
# (dpkg --add-architecture arm64; apt-get install libgpiod-dev:arm64 libstdc++6:arm64 ...).
#
#   cmake -S . -B build-aarch64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=bsp/toolchains/aarch64-linux-gnu.cmake
#   cmake --build build-aarch64
#   ctest --test-dir build-aarch64     # every test binary runs under qemu-aarch64-static
#
# tools/camhead cross aarch64 [--test] does all of this.
#
set(CAMHEAD_CROSS_TRIPLE aarch64-linux-gnu)
set(CAMHEAD_CROSS_PROCESSOR aarch64)
set(CAMHEAD_CROSS_CPU_FLAGS "-mcpu=cortex-a53")
set(CAMHEAD_CROSS_QEMU qemu-aarch64-static)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
