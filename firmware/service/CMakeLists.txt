# camhead_service: systemd notifications of a Type=notify service (READY, WATCHDOG, STATUS,
# STOPPING) through libsystemd's sd_notify; no-ops outside systemd.
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(camhead_service STATIC src/notify.cpp)
target_include_directories(camhead_service PUBLIC include)
target_link_libraries(camhead_service PRIVATE camhead_warnings PkgConfig::SYSTEMD)
