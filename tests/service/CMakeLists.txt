# camhead_service (sd_notify) against a listening NOTIFY_SOCKET; the unit file under systemd-analyze.
camhead_add_test(test_service_notify SOURCES test_notify.cpp LIBS camhead_service)

camhead_add_test(test_service_unit SOURCES test_unit.cpp LIBS)
add_dependencies(test_service_unit camheadd)
if(TARGET camhead-flash)
    set(service_flash "$<TARGET_FILE:camhead-flash>")
    add_dependencies(test_service_unit camhead-flash)
else()
    set(service_flash "/bin/true") # built without libsodium: ExecStartPre/Post only need to exist
endif()
target_compile_definitions(test_service_unit PRIVATE
    CAMHEADD="$<TARGET_FILE:camheadd>" CAMHEAD_FLASH="${service_flash}")
if(CMAKE_CROSSCOMPILING_EMULATOR) # camheadd --help runs under the same qemu-user as the test
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " service_run_prefix)
    target_compile_definitions(test_service_unit PRIVATE CAMHEAD_RUN_PREFIX="${service_run_prefix} ")
endif()

# camheadd itself under a listening NOTIFY_SOCKET (native builds: it is run directly).
if(NOT CMAKE_CROSSCOMPILING_EMULATOR)
    camhead_add_test(test_service_daemon SOURCES test_daemon_notify.cpp LIBS)
    add_dependencies(test_service_daemon camheadd)
    target_compile_definitions(test_service_daemon PRIVATE CAMHEADD="$<TARGET_FILE:camheadd>")
endif()
