# camhead_flow: the flow-filter golden model (float reference and the IP's fixed-point
# datapath), Spherepix-style patches and flow visualisation. No HAL interfaces: only the
# project's Result type. Built at -O3 so the separable row passes vectorise.
find_package(Threads REQUIRED)

add_library(camhead_flow src/flow_filter.cpp src/flow_viz.cpp)
target_include_directories(camhead_flow PUBLIC include)
target_link_libraries(camhead_flow PUBLIC camhead_hal camhead_image PRIVATE Threads::Threads camhead_warnings)
target_compile_options(camhead_flow PRIVATE -O3)
