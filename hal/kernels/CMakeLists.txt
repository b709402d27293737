# camhead_flow_kernel: the flow IP's fixed-point datapath (the flow-filter pipeline
# written once over an arithmetic policy, instantiated with the IP's integer
# arithmetic), shared by the golden model (firmware/flow: FixedFlowFilter, and its
# float reference through the same pipeline header) and the flow IP model (hal/emu).
# A leaf: the C++ standard library only (std::jthread for the row threads); no
# Eigen, the datapath is separable row passes over plain planes. Built at -O3 so
# the separable row passes vectorise, as camhead_flow.
find_package(Threads REQUIRED)

add_library(camhead_flow_kernel src/flow_fixed.cpp)
target_include_directories(camhead_flow_kernel PUBLIC include)
target_link_libraries(camhead_flow_kernel PUBLIC Threads::Threads PRIVATE camhead_warnings)
target_compile_options(camhead_flow_kernel PRIVATE -O3)

# camhead_demosaic: the receiver's bilinear Bayer demosaic, shared by the camrx IP model
# (hal/emu) and the import of kernel-camera frames (firmware/capture). A leaf like the flow
# kernel; -O3 for the same reason (it runs on every emulated frame).
add_library(camhead_demosaic src/demosaic.cpp)
target_include_directories(camhead_demosaic PUBLIC include)
target_link_libraries(camhead_demosaic PRIVATE camhead_warnings)
target_compile_options(camhead_demosaic PRIVATE -O3)

# camhead_multiband: the stitcher's multi-band blending datapath (Laplacian pyramids in fixed
# point, fpga-bitstreams/panohead/multiband.md), for the stitcher model (hal/emu) and the seam
# measurements. A leaf like the others; -O3 for its filter loops.
add_library(camhead_multiband src/multiband.cpp)
target_include_directories(camhead_multiband PUBLIC include)
target_link_libraries(camhead_multiband PRIVATE camhead_warnings)
target_compile_options(camhead_multiband PRIVATE -O3)
