# The library. Sources are grouped by the stage of the paper's block diagram they implement (see README).
file(GLOB_RECURSE PCL_CAD_TRACKING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE PCL_CAD_TRACKING_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/*.hpp)

add_library(pcl_cad_tracking SHARED ${PCL_CAD_TRACKING_SOURCES} ${PCL_CAD_TRACKING_HEADERS})
add_library(pcl_cad_tracking::pcl_cad_tracking ALIAS pcl_cad_tracking)
target_include_directories(pcl_cad_tracking PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(pcl_cad_tracking PUBLIC cxx_std_17)
pcl_cad_tracking_strict_warnings(pcl_cad_tracking)

# PCL's and VTK's headers stay out of our public headers except the few PCL-facing ones; they are PUBLIC here only
# because those headers name pcl::PointCloud and friends.
target_include_directories(pcl_cad_tracking SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(pcl_cad_tracking PUBLIC ${PCL_DEFINITIONS})
# Where scripts/setup.sh puts fetched models (the Stanford bunny): the simulation's benchmark scenes read them there.
set_source_files_properties(src/simulation/benchmark_sequences.cpp PROPERTIES COMPILE_DEFINITIONS
                            PCL_CAD_TRACKING_BUILD_DATA_DIR="${CMAKE_BINARY_DIR}/datasets")
target_link_libraries(pcl_cad_tracking
  PUBLIC Eigen3::Eigen ${PCL_LIBRARIES}
  PRIVATE ${PCL_CAD_TRACKING_VTK_LIBRARIES} Boost::filesystem OpenNI2::OpenNI2 PNG::PNG)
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
