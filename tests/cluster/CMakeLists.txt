# The tile link (issue #22, docs/tile-link.md): framing and its refusals, the concentrator's
# assembly against lut::stitchPartitioned (byte for byte), frame order, a late and a missing
# cluster, hostile peers on a real socket.
camhead_add_test(test_tile_link
    SOURCES test_tile_link.cpp
    LIBS camhead_cluster camhead_lut camhead_calib)
