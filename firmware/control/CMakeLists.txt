# camhead_control: the daemon's JSON-lines control socket (Unix stream socket, poll-based).
# reg.write's guard is register map data (regs::Register::guarded).
add_library(camhead_control src/server.cpp)
target_include_directories(camhead_control PUBLIC include)
target_link_libraries(camhead_control PUBLIC camhead_hal camhead_regs nlohmann_json::nlohmann_json PRIVATE camhead_json camhead_warnings)
