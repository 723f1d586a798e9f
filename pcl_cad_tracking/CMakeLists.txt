# The library. Sources are grouped by the stage of the paper's block diagram they implement (see README).
file(GLOB_RECURSE PCL_CAD_TRACKING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE PCL_CAD_TRACKING_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/*.hpp)

add_library(pcl_cad_tracking SHARED ${PCL_CAD_TRACKING_SOURCES} ${PCL_CAD_TRACKING_HEADERS})
add_library(pcl_cad_tracking::pcl_cad_tracking ALIAS pcl_cad_tracking)
target_include_directories(pcl_cad_tracking PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:${PCL_CAD_TRACKING_INSTALL_INCLUDEDIR}>)
target_compile_features(pcl_cad_tracking PUBLIC cxx_std_17)
# 0.x: every minor release may change the ABI, so the SONAME carries major.minor (libpcl_cad_tracking.so.0.1).
set_target_properties(pcl_cad_tracking PROPERTIES VERSION ${PROJECT_VERSION}
                                                  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
pcl_cad_tracking_strict_warnings(pcl_cad_tracking)
# Where scripts/setup.sh puts fetched models (the Stanford bunny): the simulation's benchmark scenes read them there.
set_source_files_properties(src/simulation/benchmark_sequences.cpp PROPERTIES COMPILE_DEFINITIONS
                            PCL_CAD_TRACKING_BUILD_DATA_DIR="${CMAKE_BINARY_DIR}/datasets")
# PCL's imported component targets carry its include directories and definitions. They are PUBLIC because the
# PCL-facing headers (registration/, depth_frame_conversions.h) name pcl::PointCloud and friends; VTK, libpng,
# yaml-cpp and Boost stay out of every public header and are PRIVATE.
target_link_libraries(pcl_cad_tracking
  PUBLIC Eigen3::Eigen ${PCL_CAD_TRACKING_PCL_TARGETS}
  PRIVATE ${PCL_CAD_TRACKING_VTK_LIBRARIES} Boost::filesystem PNG::PNG yaml-cpp)
vtk_module_autoinit(TARGETS pcl_cad_tracking MODULES ${PCL_CAD_TRACKING_VTK_LIBRARIES})

# The fused ICP path parallelizes its per-row accumulation with OpenMP when available (pragmas only in .cpp files).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(pcl_cad_tracking PRIVATE OpenMP::OpenMP_CXX)
endif()

# The fused ICP's per-row projection loop vectorizes only when the compiler may assume that floating-point comparisons
# do not trap (GCC otherwise keeps their branches). Values are unchanged: nothing here reads the FP exception flags.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/registration/fused_projective_icp.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()

install(TARGETS pcl_cad_tracking EXPORT pcl_cad_trackingTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pcl DESTINATION ${PCL_CAD_TRACKING_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
        PATTERN "*.hpp")
