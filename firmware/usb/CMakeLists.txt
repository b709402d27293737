# camhead_usb: the USB control channel and DFU-style flashing (PROTOCOL.md): protocol,
# the head's service and update state machine, the host client, an emulated link and
# the real backends (FunctionFS on the head, libusb-1.0 on the host).
if(NOT TARGET camhead_update)
    message(STATUS "camhead_usb: needs camhead_update (libsodium); not built")
    return()
endif()
find_package(Threads REQUIRED)

add_library(camhead_usb STATIC
    src/protocol.cpp
    src/emu_transport.cpp
    src/dfu_target.cpp
    src/device_service.cpp
    src/host_client.cpp
    src/functionfs_device.cpp)
target_include_directories(camhead_usb PUBLIC include)
target_link_libraries(camhead_usb
    PUBLIC camhead_hal camhead_regs camhead_update
    PRIVATE camhead_warnings Threads::Threads)

# The host backend: libusb-1.0 (libusb-1.0-0-dev).
pkg_check_modules(LIBUSB IMPORTED_TARGET libusb-1.0>=1.0.20)
if(LIBUSB_FOUND)
    add_library(camhead_usb_libusb STATIC src/libusb_transport.cpp)
    target_include_directories(camhead_usb_libusb PUBLIC include)
    target_link_libraries(camhead_usb_libusb
        PUBLIC camhead_usb
        PRIVATE camhead_warnings PkgConfig::LIBUSB)
else()
    message(STATUS "camhead_usb: libusb-1.0 not found (libusb-1.0-0-dev); no host USB backend")
endif()
