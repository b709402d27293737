camhead_add_test(test_hal SOURCES test_result.cpp test_bus_checks.cpp LIBS camhead_hal)
