# camhead_cluster (issue #22): the tile link between cluster boards and the concentrator
# (docs/tile-link.md): framing, sockets, the partition folder as both ends read it, and the
# concentrator's per-frame assembly; PTP's config files and offset (linuxptp's ptp4l, phc2sys and
# pmc, run on the board, not linked). POSIX sockets only (no GStreamer this round).
add_library(camhead_cluster
    src/tile_link.cpp
    src/assembly.cpp
    src/link.cpp
    src/ptp.cpp)
target_include_directories(camhead_cluster PUBLIC include)
target_link_libraries(camhead_cluster
    PUBLIC camhead_lut camhead_base camhead_board
    PRIVATE nlohmann_json::nlohmann_json camhead_warnings)
