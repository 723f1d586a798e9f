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
include(GNUInstallDirs)
# Headers install beside PCL's own versioned folder (include/pcl-1.13/pcl/...): include/pcl_cad_tracking-0.1/pcl/...
set(PCL_CAD_TRACKING_INSTALL_INCLUDEDIR
    ${CMAKE_INSTALL_INCLUDEDIR}/pcl_cad_tracking-${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# Installed programs find the installed library wherever the prefix is (a .deb's /usr or a user's folder).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(PclCadTrackingDependencies)
include(PclCadTrackingWarnings)

# libFuzzer targets for every reader (fuzz/, scripts/fuzz.sh); instruments the library, so before its subdirectory.
option(PCL_CAD_TRACKING_FUZZ "build the libFuzzer targets (clang only)" OFF)
if(PCL_CAD_TRACKING_FUZZ)
  include(fuzz/FuzzFlags.cmake)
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
