# Compiler flags of a CAMHEAD_FUZZ build (included by the top-level CMakeLists.txt before
# any target, so the libraries the fuzzers link are instrumented too).
#
# Compiler: clang 16 (Debian clang-16, libclang-rt-16-dev). clang 14 cannot build this code
# base: libstdc++ 12's <expected> (camhead::Result) needs conditionally trivial special
# members (P0848), which clang implements from 16 on. Even clang 16 still reports
# __cpp_concepts 201907, below the 202002 that libstdc++ 12 checks before it declares
# std::expected, so the macro is raised here; what it guards works on clang 16.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    message(FATAL_ERROR "CAMHEAD_FUZZ needs clang 16 or newer (CC=clang-16 CXX=clang++-16), "
                        "not ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}: see tests/fuzz/flags.cmake")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                    -fno-sanitize-recover=all
                    "$<$<COMPILE_LANGUAGE:CXX>:SHELL:-U__cpp_concepts -D__cpp_concepts=202002L>")
add_link_options(-fsanitize=address,undefined)
