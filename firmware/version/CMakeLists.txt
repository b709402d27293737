# camhead_version: the one `--version` text of every program (project version,
# `git describe` of the source tree at build time, the PL designs it expects).
find_package(Git QUIET)
set(version_info ${CMAKE_CURRENT_BINARY_DIR}/generated/version_info.hpp)
# Always runs; rewrites the header only when `git describe` changed.
add_custom_target(camhead_version_info
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${version_info}
            -DVERSION=${PROJECT_VERSION} -DGIT=${GIT_EXECUTABLE}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/write_version_info.cmake
    BYPRODUCTS ${version_info}
    COMMENT "Checking git describe for --version"
    VERBATIM)

add_library(camhead_version src/version.cpp)
add_dependencies(camhead_version camhead_version_info)
target_include_directories(camhead_version
    PUBLIC include
    PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(camhead_version PUBLIC nlohmann_json::nlohmann_json PRIVATE camhead_regs camhead_warnings)
