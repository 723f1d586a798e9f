find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file; every test case is registered with CTest separately (gtest_discover_tests).
# Tests that render start Xvfb themselves through the library when no DISPLAY is set.
file(GLOB PCL_CAD_TRACKING_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${PCL_CAD_TRACKING_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  # pcl_io: tests compare the library's own PCD reader and writer with PCL's.
  target_link_libraries(${name} PRIVATE pcl_cad_tracking GTest::gtest_main PNG::PNG pcl_io)
  target_compile_definitions(${name} PRIVATE
    PCL_CAD_TRACKING_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PCL_CAD_TRACKING_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets"
    PCL_CAD_TRACKING_VISP_DATA_DIR="/usr/share/visp-images-data/ViSP-images")
  pcl_cad_tracking_strict_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The multi-object render test compares ids rendered on one thread and on several (omp_set_num_threads).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(test_multi_object_render PRIVATE OpenMP::OpenMP_CXX)
endif()

# The reproducers of bad input beside the repository (those too large for test/data/reliability among them); the
# test skips them when a clone has no such folder.
target_compile_definitions(test_reliability PRIVATE
  PCL_CAD_TRACKING_SHARED_RELIABILITY_DIR="${PROJECT_SOURCE_DIR}/../shared/reliability")

# The installed package as an outside project sees it: cmake --install, find_package(pcl_cad_tracking), pkg-config and
# the .deb (see consumer/run_consumer_test.sh). Needs the whole build (the programs are installed too).
add_test(NAME package_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(package_consumer PROPERTIES TIMEOUT 1800)
if(PCL_CAD_TRACKING_SANITIZE)
  set_tests_properties(package_consumer PROPERTIES ENVIRONMENT
    "PCL_CAD_TRACKING_CONSUMER_CXX=${CMAKE_CXX_COMPILER};PCL_CAD_TRACKING_CONSUMER_FLAGS=-fsanitize=address,undefined")
endif()

# The layering check itself (cmake/CheckLayering.cmake, run on every build): it passes on the tree and refuses a
# deliberately upward include (test/layering/check_layering_test.sh).
add_test(NAME layering_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering_test.sh ${PROJECT_SOURCE_DIR})
