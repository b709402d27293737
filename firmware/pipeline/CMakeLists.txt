# camhead_pipeline: bring-up, streaming, degraded modes.
add_library(camhead_pipeline src/bringup.cpp)
target_include_directories(camhead_pipeline PUBLIC include)
target_link_libraries(camhead_pipeline PUBLIC camhead_platform camhead_drivers PRIVATE camhead_warnings)
