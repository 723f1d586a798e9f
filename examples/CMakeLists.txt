# Example programs (PCL-tool-style command lines) and benchmarks (programs that print tables, never tests).
function(pcl_cad_tracking_add_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pcl_cad_tracking)
  pcl_cad_tracking_strict_warnings(${name})
endfunction()

file(GLOB PCL_CAD_TRACKING_PROGRAMS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${PCL_CAD_TRACKING_PROGRAMS})
  get_filename_component(name ${source} NAME_WE)
  pcl_cad_tracking_add_program(${name} ${source})
  # Every program and benchmark is installed; a developer's local scratch_*.cpp files (never committed) are not.
  if(name MATCHES "^pcl_cad_")
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# pcl_cad_track's parts: its command line, its run and its report writers (examples/track/).
# Compiled once for the two programs that use them.
file(GLOB PCL_CAD_TRACK_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/track/*.cpp)
add_library(pcl_cad_track_parts OBJECT ${PCL_CAD_TRACK_PARTS})
target_link_libraries(pcl_cad_track_parts PUBLIC pcl_cad_tracking)
pcl_cad_tracking_strict_warnings(pcl_cad_track_parts)
target_link_libraries(pcl_cad_track PRIVATE pcl_cad_track_parts)
# pcl_cad_track with the tracker as it was before the robustness measures, for the docs' before/after rows.
target_link_libraries(pcl_cad_benchmark_before_robustness PRIVATE pcl_cad_track_parts)
# The readers benchmark compares the library's PCD and PLY readers with PCL's own (pcl_io, which the library does not
# link).
target_link_libraries(pcl_cad_benchmark_readers PRIVATE pcl_io)
