# camhead_edid: EDID parsing and the CTA-861/VESA DMT timing tables (no HAL use; the
# diagnostics CLI links it on its own).
add_library(camhead_edid src/timing.cpp src/edid.cpp)
target_include_directories(camhead_edid PUBLIC include)
target_link_libraries(camhead_edid PUBLIC camhead_hal PRIVATE camhead_warnings)

# camhead_output: mode selection, display layout and the output sinks.
add_library(camhead_output src/mode_select.cpp src/layout.cpp src/hdmi_output.cpp)
target_include_directories(camhead_output PUBLIC include)
target_link_libraries(camhead_output
    PUBLIC camhead_edid camhead_drivers camhead_image camhead_lut
    PRIVATE camhead_warnings)

# camhead_output_sinks: the hdmi and uvc outputs of camheadd --output (pipeline FrameSink registry).
add_library(camhead_output_sinks src/sinks.cpp)
target_include_directories(camhead_output_sinks PUBLIC include)
target_link_libraries(camhead_output_sinks
    PUBLIC camhead_output camhead_uvc camhead_pipeline camhead_platform
    PRIVATE camhead_warnings)

# camhead_uvc: the USB UVC gadget (configfs), bandwidth check and YUYV/MJPEG payloads.
find_package(JPEG REQUIRED)
add_library(camhead_uvc src/uvc_gadget.cpp src/uvc_payload.cpp src/uvc_stream.cpp src/uvc_v4l2.cpp)
target_include_directories(camhead_uvc PUBLIC include)
target_link_libraries(camhead_uvc PUBLIC camhead_image camhead_hal PRIVATE JPEG::JPEG camhead_warnings)
