# camhead_update: signed firmware bundles and the A/B slot installer (libsodium ed25519).
pkg_check_modules(SODIUM IMPORTED_TARGET libsodium>=1.0.16)
if(NOT SODIUM_FOUND)
    message(STATUS "camhead_update: libsodium not found (libsodium-dev for the target); "
                   "camhead-flash and its tests are not built")
    return()
endif()

add_library(camhead_update STATIC
    src/sha256.cpp
    src/signing_key.cpp
    src/verify_key.cpp
    src/version.cpp
    src/tar_writer.cpp
    src/tar_reader.cpp
    src/bundle_manifest.cpp
    src/bundle.cpp
    src/uboot_env.cpp
    src/install_steps.cpp
    src/slot_store.cpp)
target_include_directories(camhead_update PUBLIC include)
target_link_libraries(camhead_update
    PUBLIC camhead_hal
    PRIVATE camhead_warnings PkgConfig::SODIUM nlohmann_json::nlohmann_json)
