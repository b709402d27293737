# camhead_json: the path-tracking JSON field reader every JSON input is read with.
add_library(camhead_json STATIC src/reader.cpp)
target_include_directories(camhead_json PUBLIC include)
target_link_libraries(camhead_json PUBLIC camhead_hal nlohmann_json::nlohmann_json PRIVATE camhead_warnings)
