# camhead_control: the daemon's JSON-lines control socket (Unix stream socket, poll-based).
add_library(camhead_control src/server.cpp)
target_include_directories(camhead_control PUBLIC include)
target_link_libraries(camhead_control PUBLIC camhead_hal nlohmann_json::nlohmann_json PRIVATE camhead_warnings)
