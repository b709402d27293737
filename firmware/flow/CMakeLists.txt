# camhead_flow: the flow-filter golden model (float reference and the IP's fixed-point
# datapath) and Spherepix-style patches. No HAL interfaces, only the project's Result
# type, so the flow IP model in hal/emu can run it. Built at -O3 so the separable row
# passes vectorise.
find_package(Threads REQUIRED)

add_library(camhead_flow src/flow_filter.cpp src/spherepix.cpp)
target_include_directories(camhead_flow PUBLIC include)
target_link_libraries(camhead_flow PUBLIC camhead_hal PRIVATE Threads::Threads camhead_warnings)
target_compile_options(camhead_flow PRIVATE -O3)

# camhead_flow_viz: colour-wheel and magnitude images, per-region statistics.
add_library(camhead_flow_viz src/flow_viz.cpp)
target_link_libraries(camhead_flow_viz PUBLIC camhead_flow camhead_image PRIVATE camhead_warnings)
