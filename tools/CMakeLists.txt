# tools
add_subdirectory(lut)
add_subdirectory(calib)
add_subdirectory(flash)
add_subdirectory(diag)
