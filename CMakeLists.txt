cmake_minimum_required(VERSION 3.20)
project(pcl_cad_tracking VERSION 0.1.0 LANGUAGES C CXX)

# Real-time depth camera tracking against CAD models (Korkalo & Kahn 2016) as a PCL-style module.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PCL_CAD_TRACKING_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCL_CAD_TRACKING_BUILD_EXAMPLES "Build the example programs and benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
# Debian's layout: libraries in the multiarch folder (lib/x86_64-linux-gnu), under any prefix, as Debian policy asks of
# a .deb and as GNUInstallDirs does only for the prefix /usr.
if(CMAKE_LIBRARY_ARCHITECTURE AND NOT DEFINED CACHE{CMAKE_INSTALL_LIBDIR})
  set(CMAKE_INSTALL_LIBDIR lib/${CMAKE_LIBRARY_ARCHITECTURE} CACHE PATH "object code libraries (lib/<multiarch triplet>)")
endif()
include(GNUInstallDirs)
# Headers install beside PCL's own versioned folder (include/pcl-1.13/pcl/...): include/pcl_cad_tracking-0.1/pcl/...
set(PCL_CAD_TRACKING_INSTALL_INCLUDEDIR
    ${CMAKE_INSTALL_INCLUDEDIR}/pcl_cad_tracking-${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# Installed programs find the installed library wherever the prefix is (a .deb's /usr or a user's folder).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(PclCadTrackingDependencies)
include(PclCadTrackingWarnings)
# The library's components and the files of each (pcl_cad_tracking/components.txt), for the library and its package.
include(PclCadTrackingComponents)
pcl_cad_tracking_read_components(${PROJECT_SOURCE_DIR}/pcl_cad_tracking/components.txt
                                 ${PROJECT_SOURCE_DIR}/pcl_cad_tracking)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/pcl_cad_tracking/components.txt)
set(PCL_CAD_TRACKING_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

# libFuzzer targets for every reader (fuzz/, scripts/fuzz.sh); instruments the library, so before its subdirectory.
option(PCL_CAD_TRACKING_FUZZ "build the libFuzzer targets (clang only)" OFF)
if(PCL_CAD_TRACKING_FUZZ)
  include(fuzz/FuzzFlags.cmake)
endif()
# The whole project (library, programs, tests) built with AddressSanitizer + UndefinedBehaviorSanitizer, for
# scripts/sanitize.sh (which CI runs); any finding ends the process that made it, so a test with one fails.
option(PCL_CAD_TRACKING_SANITIZE "build everything with -fsanitize=address,undefined" OFF)
if(PCL_CAD_TRACKING_SANITIZE AND NOT PCL_CAD_TRACKING_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The instrumented -O1 code cannot always honour `#pragma omp simd`; clang says so as a warning, which -Werror
  # would make an error. Vectorization is a matter of speed, not of what the sanitizers check.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(-Wno-pass-failed)
  endif()
endif()
add_subdirectory(pcl_cad_tracking)
if(PCL_CAD_TRACKING_FUZZ)
  add_subdirectory(fuzz)
endif()
if(PCL_CAD_TRACKING_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PCL_CAD_TRACKING_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

include(PclCadTrackingPackaging)
