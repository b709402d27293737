# What the cross toolchain files share. The including file sets
#   CAMHEAD_CROSS_TRIPLE      GNU triple of Debian's cross compiler and multiarch dirs
#   CAMHEAD_CROSS_PROCESSOR   CMAKE_SYSTEM_PROCESSOR
#   CAMHEAD_CROSS_CPU_FLAGS   -mcpu/-mfpu flags of the board's cores
#   CAMHEAD_CROSS_QEMU        the qemu-user binary that runs target programs
#
# Layout on a Debian host: the cross libc and libstdc++ live in /usr/<triple>
# (libc6-<arch>-cross, libstdc++6-<arch>-cross); multiarch target libraries in
# /usr/lib/<triple> with their .pc files in /usr/lib/<triple>/pkgconfig;
# arch-independent headers (Catch2, nlohmann-json, Eigen) in /usr/include, which
# the Debian cross compiler searches after its own. So the "sysroot" is the host
# root itself, restricted to the target's multiarch directories.

foreach(var CAMHEAD_CROSS_TRIPLE CAMHEAD_CROSS_PROCESSOR CAMHEAD_CROSS_CPU_FLAGS CAMHEAD_CROSS_QEMU)
    if(NOT DEFINED ${var})
        message(FATAL_ERROR "cross-common.cmake: ${var} must be set by the toolchain file")
    endif()
endforeach()

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR ${CAMHEAD_CROSS_PROCESSOR})
set(CMAKE_LIBRARY_ARCHITECTURE ${CAMHEAD_CROSS_TRIPLE})

set(CMAKE_C_COMPILER ${CAMHEAD_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${CAMHEAD_CROSS_TRIPLE}-g++)
set(CMAKE_C_FLAGS_INIT "${CAMHEAD_CROSS_CPU_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${CAMHEAD_CROSS_CPU_FLAGS}")

# Search the cross libc's tree first, then the host root (find_library and
# find_package only look in the .../${CAMHEAD_CROSS_TRIPLE} multiarch directories of it, so
# no host library is picked up). Programs (Python 3 for the register-map
# generator, dtc) are the host's.
set(CMAKE_FIND_ROOT_PATH /usr/${CAMHEAD_CROSS_TRIPLE} /)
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
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${CAMHEAD_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# ctest (and any custom command running a built tool) runs target binaries
# under qemu-user.
find_program(CAMHEAD_QEMU ${CAMHEAD_CROSS_QEMU})
if(NOT CAMHEAD_QEMU)
    set(CAMHEAD_QEMU ${CAMHEAD_CROSS_QEMU})
endif()
# Run with the multiarch libc6:<arch> (dynamic loader and libc.so.6 from the same
# package, in /lib/${CAMHEAD_CROSS_TRIPLE}): -L /usr/${CAMHEAD_CROSS_TRIPLE} would pair the cross
# package's ld.so with the multiarch libc.so.6 of another Debian revision, and
# pthread_create then hangs.
set(CMAKE_CROSSCOMPILING_EMULATOR ${CAMHEAD_QEMU} -L /)
