camhead_add_test(test_hal SOURCES test_result.cpp test_bus_checks.cpp test_file_io.cpp LIBS camhead_hal)
