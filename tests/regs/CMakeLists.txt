camhead_add_test(test_regs
    SOURCES test_regmap_source.cpp test_fields.cpp test_lookup.cpp test_generator_errors.cpp
    LIBS camhead_regs nlohmann_json::nlohmann_json)
# The generator-error tests run the real generator on broken sources.
target_compile_definitions(test_regs PRIVATE
    CAMHEAD_PYTHON3="${Python3_EXECUTABLE}"
    CAMHEAD_REGMAP_GEN="${CMAKE_SOURCE_DIR}/tools/regmap/regmap_gen.py")
