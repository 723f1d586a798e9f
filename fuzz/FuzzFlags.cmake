# Included by the top-level CMakeLists.txt when PCL_CAD_TRACKING_FUZZ is ON, before the library's subdirectory, so
# that every target defined after it (the library, the fuzz targets) gets coverage instrumentation for libFuzzer
# and AddressSanitizer + UndefinedBehaviorSanitizer. Only the fuzz targets link libFuzzer itself (fuzz/CMakeLists.txt).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PCL_CAD_TRACKING_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++ "
                      "(scripts/fuzz.sh does), got ${CMAKE_CXX_COMPILER_ID}")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
# Examples and tests are not needed to fuzz and are not meant to build instrumented.
set(PCL_CAD_TRACKING_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(PCL_CAD_TRACKING_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
