# camhead_pipeline: bring-up, streaming, degraded modes.
add_library(camhead_pipeline src/bringup.cpp src/camera_port.cpp src/lut_manager.cpp src/streamer.cpp src/views.cpp src/frame_sink.cpp src/exposure.cpp)
target_include_directories(camhead_pipeline PUBLIC include)
target_link_libraries(camhead_pipeline PUBLIC camhead_platform camhead_drivers camhead_calib camhead_lut camhead_image camhead_exposure PRIVATE nlohmann_json::nlohmann_json camhead_warnings)

# The daemon's exposure modes (--ae on|global, --hdr pairs) on the pipeline's ExposureController
# interface: camhead_exposure's controllers driven by the streamer's statistics.
add_library(camhead_exposure_pipeline src/exposure_modes.cpp)
target_include_directories(camhead_exposure_pipeline PUBLIC include)
target_link_libraries(camhead_exposure_pipeline
    PUBLIC camhead_exposure camhead_pipeline camhead_drivers nlohmann_json::nlohmann_json
    PRIVATE camhead_warnings)
