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
# Layout on a Debian host: the cross libc and libstdc++ live in /usr/aarch64-linux-gnu
# (libc6-arm64-cross, libstdc++6-arm64-cross); multiarch target libraries in
# /usr/lib/aarch64-linux-gnu with their .pc files in /usr/lib/aarch64-linux-gnu/pkgconfig;
# arch-independent headers (Catch2, nlohmann-json, Eigen) in /usr/include, which
# the Debian cross compiler searches after its own. So the "sysroot" is the host
# root itself, restricted to the target's multiarch directories.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a53")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a53")

# Search the cross libc's tree first, then the host root (find_library and
# find_package only look in the .../aarch64-linux-gnu multiarch directories of it, so
# no host library is picked up). Programs (Python 3 for the register-map
# generator, dtc) are the host's.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /)
# -dev packages that are not co-installable with the native ones (Debian does
# not mark them Multi-Arch: same) are unpacked into an overlay tree by
# tools/camhead cross; search it before the host root.
if(CAMHEAD_MULTIARCH_OVERLAY)
    list(INSERT CMAKE_FIND_ROOT_PATH 1 ${CAMHEAD_MULTIARCH_OVERLAY})
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# The build's Python 3 (register-map generator) is Debian's, as installed by
# tools/camhead setup, unless the caller names another one.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Host Python 3 for code generators")
endif()

# pkg-config reads only the target's .pc files (and the arch-independent ones).
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# ctest (and any custom command running a built tool) runs target binaries
# under qemu-user.
find_program(CAMHEAD_QEMU qemu-aarch64-static)
if(NOT CAMHEAD_QEMU)
    set(CAMHEAD_QEMU qemu-aarch64-static)
endif()
# Run with the multiarch libc6:<arch> (dynamic loader and libc.so.6 from the same
# package, in /lib/aarch64-linux-gnu): -L /usr/aarch64-linux-gnu would pair the cross
# package's ld.so with the multiarch libc.so.6 of another Debian revision, and
# pthread_create then hangs.
set(CMAKE_CROSSCOMPILING_EMULATOR ${CAMHEAD_QEMU} -L /)
