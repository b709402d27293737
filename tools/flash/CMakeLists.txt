# camhead-flash (bundles, A/B install) and the boards' device-tree overlays.

# Overlays: generated from the design manifest + board files (gen_overlay.py), compiled by dtc.
find_program(CAMHEAD_DTC dtc)
set(CAMHEAD_OVERLAY_BOARDS zed-ring8 zcu104-ring8 CACHE INTERNAL "boards with a PL overlay")
set(CAMHEAD_OVERLAY_DIR ${CMAKE_BINARY_DIR}/bsp/overlays CACHE INTERNAL "generated overlays")
set(gen ${CMAKE_CURRENT_SOURCE_DIR}/gen_overlay.py)
set(design ${CMAKE_SOURCE_DIR}/fpga-bitstreams/panohead)
set(outputs)
foreach(board IN LISTS CAMHEAD_OVERLAY_BOARDS)
    set(bdir ${CMAKE_SOURCE_DIR}/bsp/${board})
    set(dtso ${CAMHEAD_OVERLAY_DIR}/${board}/camhead-panohead.dtso)
    add_custom_command(OUTPUT ${dtso}
        COMMAND ${Python3_EXECUTABLE} ${gen} --root ${CMAKE_SOURCE_DIR}
                --design ${design} --board ${bdir} --out ${dtso}
        DEPENDS ${gen} ${design}/design.json ${bdir}/board.json ${bdir}/overlay.json
        COMMENT "Generating the ${board} overlay from the panohead manifest" VERBATIM)
    list(APPEND outputs ${dtso})
    if(CAMHEAD_DTC)
        set(dtbo ${CAMHEAD_OVERLAY_DIR}/${board}/camhead-panohead.dtbo)
        # Nodes inherit interrupt-parent from the base tree's /axi, which dtc cannot see.
        add_custom_command(OUTPUT ${dtbo}
            COMMAND ${CAMHEAD_DTC} -@ -q -I dts -O dtb -o ${dtbo} ${dtso}
            DEPENDS ${dtso} VERBATIM)
        list(APPEND outputs ${dtbo})
    endif()
endforeach()
add_custom_target(camhead_overlays ALL DEPENDS ${outputs})

if(NOT TARGET camhead_update)
    return()
endif()

add_executable(camhead-flash camhead_flash.cpp)
# camhead_usb is built whenever camhead_update is (serve-usb, the head side of push).
target_link_libraries(camhead-flash PRIVATE camhead_update camhead_usb camhead_board camhead_version
    camhead_hal nlohmann_json::nlohmann_json camhead_warnings)
if(TARGET camhead_usb_libusb)
    target_link_libraries(camhead-flash PRIVATE camhead_usb_libusb)
    target_compile_definitions(camhead-flash PRIVATE CAMHEAD_FLASH_USB=1)
endif()
