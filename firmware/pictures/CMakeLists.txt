# camhead_pictures: text, legends, charts and annotated maps drawn into images (see include/).
add_library(camhead_pictures
    src/draw.cpp
    src/font.cpp
    src/ticks.cpp
    src/legend.cpp
    src/chart.cpp
    src/lut_pictures.cpp
    src/flow_pictures.cpp
    src/exposure_charts.cpp)
target_include_directories(camhead_pictures PUBLIC include)
target_link_libraries(camhead_pictures
    PUBLIC camhead_image camhead_lut camhead_flow camhead_exposure
    PRIVATE camhead_flow_viz camhead_warnings)
