# Run at every build (cmake -P): writes version_info.hpp from `git describe`, touching it only
# when the text changes, so every program of one build prints the same version and a rebuild
# without a new commit recompiles nothing.
#   -DSOURCE_DIR=... -DOUT=... -DVERSION=... [-DGIT=...]
set(describe "unknown")
if(GIT)
    execute_process(COMMAND ${GIT} describe --always --dirty --tags
        WORKING_DIRECTORY ${SOURCE_DIR}
        OUTPUT_VARIABLE git_describe OUTPUT_STRIP_TRAILING_WHITESPACE
        ERROR_QUIET RESULT_VARIABLE git_rc)
    if(git_rc EQUAL 0 AND git_describe)
        set(describe "${git_describe}")
    endif()
endif()
set(text "// Generated at build time by firmware/version/write_version_info.cmake.
#pragma once
#define CAMHEAD_VERSION_STRING \"${VERSION}\"
#define CAMHEAD_GIT_DESCRIBE \"${describe}\"
")
set(old "")
if(EXISTS ${OUT})
    file(READ ${OUT} old)
endif()
if(NOT old STREQUAL text)
    file(WRITE ${OUT} "${text}")
endif()
