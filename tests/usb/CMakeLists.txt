# The USB control channel and DFU flashing: protocol frames, the head's service on the
# emulated head over the emulated link (refusals, stalls, timeouts, unplug), bundles
# pushed and interrupted at every block, the real backends' offline parts; [hw] cases
# (a real head on the bus) are hidden and need CAMHEAD_USB_DEVICE=VID:PID|SERIAL.
if(NOT TARGET camhead_usb)
    return()
endif()
set(usb_libs camhead_usb camhead_hal_emu)
set(usb_sources test_protocol.cpp test_control.cpp test_dfu.cpp test_functionfs.cpp)
if(TARGET camhead_usb_libusb)
    list(APPEND usb_sources test_libusb.cpp)
    list(APPEND usb_libs camhead_usb_libusb)
endif()
camhead_add_test(test_usb SOURCES ${usb_sources} LIBS ${usb_libs})

# camhead-flash push --usb: its arguments and errors without a head on the bus (the
# download itself is tested above through HostClient::push over the emulated link).
if(TARGET camhead-flash AND TARGET camhead_usb_libusb)
    camhead_add_test(test_usb_flash_cli SOURCES test_flash_push.cpp LIBS)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " usb_flash_emulator)
    target_compile_definitions(test_usb_flash_cli PRIVATE
        CAMHEAD_FLASH="$<TARGET_FILE:camhead-flash>" CAMHEAD_FLASH_EMULATOR="${usb_flash_emulator}")
    add_dependencies(test_usb_flash_cli camhead-flash)
endif()
