# tools
add_subdirectory(lut)
add_subdirectory(flash)
