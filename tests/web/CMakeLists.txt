# Tests of camheadd --http: the server against a stand-in frame loop (C++, every build), and
# the page in headless Chromium against camheadd on the emulated head (native builds).
camhead_add_test(test_web_server SOURCES test_web_server.cpp LIBS camhead_web PkgConfig::CPP_HTTPLIB)
# Under qemu-user the server cases ([socket]) hang in cpp-httplib's start/stop (seen with
# qemu-aarch64-static 7.2 and Debian's libcpp-httplib 0.11 for arm64; not yet understood): the
# cross stage runs the rest, the native and sanitizer stages all of them.
if(CMAKE_CROSSCOMPILING_EMULATOR)
    set_tests_properties(test_web_server PROPERTIES TIMEOUT 120)
    add_test(NAME test_web_server_qemu COMMAND test_web_server "~[socket]")
    set_tests_properties(test_web_server PROPERTIES DISABLED TRUE)
endif()

if(NOT CMAKE_CROSSCOMPILING AND CAMHEAD_WEB_BROWSER_TEST)
    find_program(CAMHEAD_NODE node)
    find_program(CAMHEAD_CHROMIUM chromium)
    if(NOT CAMHEAD_NODE OR NOT CAMHEAD_CHROMIUM)
        message(FATAL_ERROR "the web page's browser test needs node and chromium (tools/camhead setup installs them; "
                            "-DCAMHEAD_WEB_BROWSER_TEST=OFF leaves the test out)")
    endif()
    # ES modules resolve packages next to the script: it runs from the npm directory.
    configure_file(page_test.mjs ${CAMHEAD_WEB_NODE_MODULES}/../page_test.mjs COPYONLY)
    add_test(NAME test_web_page
        COMMAND ${CAMHEAD_NODE} ${CAMHEAD_WEB_NODE_MODULES}/../page_test.mjs
            --camheadd $<TARGET_FILE:camheadd>
            --scene ${CAMHEAD_DATA_DIR}/scenes/pannellum_examplepano.jpg
            --out ${CMAKE_CURRENT_BINARY_DIR}/page
            --chromium ${CAMHEAD_CHROMIUM})
    set_tests_properties(test_web_page PROPERTIES TIMEOUT 600)
endif()
