# camhead_version: the one `--version` text of every program (project version,
# `git describe` of the source tree at configure time, the PL designs it expects).
find_package(Git QUIET)
set(CAMHEAD_GIT_DESCRIBE "unknown")
if(GIT_FOUND)
    execute_process(
        COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
        WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
        OUTPUT_VARIABLE git_describe OUTPUT_STRIP_TRAILING_WHITESPACE
        ERROR_QUIET RESULT_VARIABLE git_rc)
    if(git_rc EQUAL 0 AND git_describe)
        set(CAMHEAD_GIT_DESCRIBE "${git_describe}")
    endif()
endif()
configure_file(src/version_info.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version_info.hpp @ONLY)

add_library(camhead_version src/version.cpp)
target_include_directories(camhead_version
    PUBLIC include
    PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(camhead_version PUBLIC nlohmann_json::nlohmann_json PRIVATE camhead_regs camhead_warnings)
