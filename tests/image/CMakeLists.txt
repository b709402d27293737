camhead_add_test(test_image SOURCES test_image.cpp LIBS camhead_image)
