# libFuzzer targets for the readers of the library (see fuzz/README.md and scripts/fuzz.sh). Built only with
# -DPCL_CAD_TRACKING_FUZZ=ON and clang; the sanitizer flags come from fuzz/FuzzFlags.cmake.

# The project builds its own code with -Werror (cmake/PclCadTrackingWarnings.cmake). Clang warns about things GCC
# does not; in this instrumented build the warnings stay visible but do not stop the build.
foreach(component IN LISTS PCL_CAD_TRACKING_COMPONENTS)
  get_target_property(pcl_cad_tracking_fuzz_options pcl_cad_tracking_${component} COMPILE_OPTIONS)
  if(pcl_cad_tracking_fuzz_options)
    list(REMOVE_ITEM pcl_cad_tracking_fuzz_options -Werror)
    set_target_properties(pcl_cad_tracking_${component} PROPERTIES COMPILE_OPTIONS "${pcl_cad_tracking_fuzz_options}")
  endif()
endforeach()

add_library(pcl_cad_tracking_fuzz_common STATIC fuzz_common.cpp)
target_link_libraries(pcl_cad_tracking_fuzz_common PUBLIC pcl_cad_tracking)
target_compile_definitions(pcl_cad_tracking_fuzz_common PUBLIC PCL_CAD_TRACKING_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

set(PCL_CAD_TRACKING_FUZZ_TARGETS "" CACHE INTERNAL "")
# pcl_cad_tracking_fuzz_target(NAME SOURCE [DEFINITIONS...]): one libFuzzer executable, bin/NAME.
function(pcl_cad_tracking_fuzz_target name source)
  add_executable(${name} ${source})
  target_compile_definitions(${name} PRIVATE ${ARGN})
  target_link_libraries(${name} PRIVATE pcl_cad_tracking_fuzz_common)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  set(PCL_CAD_TRACKING_FUZZ_TARGETS ${PCL_CAD_TRACKING_FUZZ_TARGETS} ${name} CACHE INTERNAL "")
endfunction()

# CAD models: loadCadModel() picks the reader by extension, so one target per format.
foreach(format ply obj stl vtk vtp wrl cao)
  pcl_cad_tracking_fuzz_target(fuzz_cad_${format} fuzz_cad_model.cpp FUZZ_EXTENSION=".${format}")
endforeach()
# Depth frames: loadOrganizedPcd(), loadDepthPng(), loadVispDepthBin() (each with readDepthImageSize()).
foreach(format pcd png bin)
  pcl_cad_tracking_fuzz_target(fuzz_depth_${format} fuzz_depth_frame.cpp FUZZ_EXTENSION=".${format}")
endforeach()
# ONI recordings: openOniSequence() (our structural check, then OpenNI2's OniFile driver plays the file back).
pcl_cad_tracking_fuzz_target(fuzz_depth_oni fuzz_depth_oni.cpp)
# Intrinsics: loadCameraIntrinsics() dispatches by extension and content to the ROS / OpenCV / ViSP / Open3D /
# RealSense readers.
foreach(format yaml xml json txt)
  pcl_cad_tracking_fuzz_target(fuzz_intrinsics_${format} fuzz_intrinsics.cpp FUZZ_EXTENSION=".${format}")
endforeach()
# Poses (loadPoseMatrixText, parsePoseText) and model part specs (parseCadModelPart).
pcl_cad_tracking_fuzz_target(fuzz_pose_text fuzz_pose_text.cpp)
# A TUM RGB-D folder: depth.txt and groundtruth.txt through openDepthSequence().
pcl_cad_tracking_fuzz_target(fuzz_tum_sequence fuzz_tum_sequence.cpp)
# A ViSP dataset folder (Castle-simu or castel layout) built from the input's file list, through openDepthSequence().
pcl_cad_tracking_fuzz_target(fuzz_visp_sequence fuzz_visp_sequence.cpp)

add_custom_target(fuzz_all DEPENDS ${PCL_CAD_TRACKING_FUZZ_TARGETS})
