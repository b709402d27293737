# camhead-flash end to end: bundles, signatures, A/B install, rollback, power loss at every step.
if(NOT TARGET camhead-flash)
    return()
endif()
camhead_add_test(test_flash SOURCES test_flash.cpp LIBS camhead_update nlohmann_json::nlohmann_json)
# The binary under test; in a cross build it runs through the emulator (a list; empty natively).
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " flash_emulator)
target_compile_definitions(test_flash PRIVATE
    CAMHEAD_FLASH="$<TARGET_FILE:camhead-flash>" CAMHEAD_FLASH_EMULATOR="${flash_emulator}")
add_dependencies(test_flash camhead-flash)
