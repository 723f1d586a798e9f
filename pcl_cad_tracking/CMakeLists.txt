# The library, as one shared library per component (pcl_cad_tracking/components.txt says which files each holds and
# which components it may include), so that a user links what they use: pcl_cad_tracking::core needs PCL and Eigen
# only, VTK comes with pcl_cad_tracking::vtk. pcl_cad_tracking::pcl_cad_tracking is all of them.
# (The table is read by the top-level CMakeLists.txt, whose packaging needs it too.)
find_package(OpenMP)

# The layering, checked on every build before any component compiles (cmake/CheckLayering.cmake).
set(PCL_CAD_TRACKING_ALL_FILES)
foreach(component IN LISTS PCL_CAD_TRACKING_COMPONENTS)
  list(APPEND PCL_CAD_TRACKING_ALL_FILES ${PCL_CAD_TRACKING_COMPONENT_${component}_FILES})
endforeach()
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/layering.stamp
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR} -DSTAMP=${CMAKE_CURRENT_BINARY_DIR}/layering.stamp -P
          ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake
  DEPENDS ${PCL_CAD_TRACKING_ALL_FILES} components.txt ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake
          ${PROJECT_SOURCE_DIR}/cmake/PclCadTrackingComponents.cmake
  COMMENT "Checking that every include stays within its component's layers (components.txt)")
add_custom_target(pcl_cad_tracking_layering DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/layering.stamp)

# pcl_cad_tracking_component(NAME PUBLIC_LIBS... [PRIVATE PRIVATE_LIBS...]): the shared library
# libpcl_cad_tracking_NAME.so.<major.minor> with the files components.txt gives NAME, linking the components NAME may
# include (PUBLIC: their headers are in NAME's), exported as pcl_cad_tracking::NAME.
function(pcl_cad_tracking_component name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "PUBLIC;PRIVATE")
  set(target pcl_cad_tracking_${name})
  add_library(${target} SHARED ${PCL_CAD_TRACKING_COMPONENT_${name}_FILES})
  add_library(pcl_cad_tracking::${name} ALIAS ${target})
  add_dependencies(${target} pcl_cad_tracking_layering)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${PCL_CAD_TRACKING_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_17)
  # 0.x: every minor release may change the ABI, so the SONAME carries major.minor (libpcl_cad_tracking_core.so.0.1).
  set_target_properties(${target} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PCL_CAD_TRACKING_SOVERSION}
                                             EXPORT_NAME ${name} BUILD_RPATH ${CMAKE_BINARY_DIR}/lib
                                             # Installed, the components find each other (and the libOpenNI2.so.0 link
                                             # of a prefix install) in their own folder.
                                             INSTALL_RPATH "$ORIGIN")
  pcl_cad_tracking_strict_warnings(${target})
  set(dependencies)
  foreach(dependency IN LISTS PCL_CAD_TRACKING_COMPONENT_${name}_DEPENDS)
    list(APPEND dependencies pcl_cad_tracking_${dependency})
  endforeach()
  target_link_libraries(${target} PUBLIC ${dependencies} ${arg_PUBLIC} PRIVATE ${arg_PRIVATE})
  # Only the libraries a component uses become its dependencies, whatever the toolchain's default: PCL's imported
  # targets carry VTK in their link interface (pcl_features through pcl_2d), and without --as-needed (clang, or any
  # compiler with -fsanitize) the core would then load VTK for nothing.
  target_link_options(${target} PRIVATE LINKER:--as-needed)
  # The per-pixel stages parallelize with OpenMP where available (pragmas only in .cpp files).
  if(OpenMP_CXX_FOUND)
    target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  install(TARGETS ${target} EXPORT pcl_cad_trackingTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# PCL's imported component targets carry its include directories and definitions; PUBLIC because the PCL-facing
# headers (registration/, depth_frame_conversions.h) name pcl::PointCloud and friends.
pcl_cad_tracking_component(core PUBLIC Eigen3::Eigen ${PCL_CAD_TRACKING_CORE_PCL_TARGETS} PRIVATE ${CMAKE_DL_LIBS})
# common/component_loader.cpp loads the other components by their file name.
set_source_files_properties(src/common/component_loader.cpp PROPERTIES COMPILE_DEFINITIONS
                            PCL_CAD_TRACKING_SOVERSION="${PCL_CAD_TRACKING_SOVERSION}")
# The fused ICP's per-row projection loop vectorizes only when the compiler may assume that floating-point comparisons
# do not trap (GCC otherwise keeps their branches). Values are unchanged: nothing here reads the FP exception flags.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/registration/fused_projective_icp.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()

# VTK, libpng, yaml-cpp, Boost and OpenNI2 stay out of every public header and are PRIVATE.
pcl_cad_tracking_component(io PRIVATE Boost::filesystem PNG::PNG yaml-cpp)
pcl_cad_tracking_component(openni2 PRIVATE OpenNI2::OpenNI2)
pcl_cad_tracking_component(vtk PRIVATE ${PCL_CAD_TRACKING_VTK_LIBRARIES} X11::X11 OpenGL::GLX)
vtk_module_autoinit(TARGETS pcl_cad_tracking_vtk MODULES ${PCL_CAD_TRACKING_VTK_LIBRARIES})
pcl_cad_tracking_component(simulation)
# Where scripts/setup.sh puts fetched models (the Stanford bunny): the simulation's benchmark scenes read them there.
set_source_files_properties(src/simulation/benchmark_sequences.cpp PROPERTIES COMPILE_DEFINITIONS
                            PCL_CAD_TRACKING_BUILD_DATA_DIR="${CMAKE_BINARY_DIR}/datasets")
pcl_cad_tracking_component(evaluation)
# visualization: PCLVisualizer for pcl_cad_track -view (tracking_viewer.cpp only; no public header names it).
pcl_cad_tracking_component(visualization PRIVATE ${PCL_CAD_TRACKING_VTK_LIBRARIES} pcl_visualization)
vtk_module_autoinit(TARGETS pcl_cad_tracking_visualization MODULES ${PCL_CAD_TRACKING_VTK_LIBRARIES})

# All components, as one target for programs and tests (and users who want everything).
add_library(pcl_cad_tracking INTERFACE)
add_library(pcl_cad_tracking::pcl_cad_tracking ALIAS pcl_cad_tracking)
foreach(component IN LISTS PCL_CAD_TRACKING_COMPONENTS)
  target_link_libraries(pcl_cad_tracking INTERFACE pcl_cad_tracking_${component})
endforeach()
install(TARGETS pcl_cad_tracking EXPORT pcl_cad_trackingTargets)

# OpenNI2 loads every lib*.so.0 in <directory of libOpenNI2.so.0 as the loader found it>/OpenNI2/Drivers (Debian reads
# /etc/openni2/OpenNI.ini, which can only move that folder system-wide; see io/oni_io.h). In the build tree the
# loader finds libOpenNI2.so.0 through a link beside libpcl_cad_tracking_openni2.so (its BUILD_RPATH), so the drivers come
# from lib/OpenNI2/Drivers: our virtual device's driver and a link to Debian's OniFile, both in one process.
get_filename_component(PCL_CAD_TRACKING_OPENNI2_REAL "${OpenNI2_LIBRARY}" REALPATH)
get_filename_component(PCL_CAD_TRACKING_OPENNI2_DIR "${PCL_CAD_TRACKING_OPENNI2_REAL}" DIRECTORY)
set(PCL_CAD_TRACKING_ONI_DRIVER_DIR ${CMAKE_BINARY_DIR}/lib/OpenNI2/Drivers)
file(MAKE_DIRECTORY ${PCL_CAD_TRACKING_ONI_DRIVER_DIR})
file(CREATE_LINK ${PCL_CAD_TRACKING_OPENNI2_REAL} ${CMAKE_BINARY_DIR}/lib/libOpenNI2.so.0 SYMBOLIC)
# Debian's OpenNI2 loads the files matching lib*.so.0 there (its XN_SHARED_LIBRARY_POSTFIX), hence the names. With
# OniFile come Debian's camera drivers (PS1080: PrimeSense, Asus Xtion, Kinect-like; PSLink), so that
# `pcl_cad_track -sequence openni2` finds a plugged-in camera from the build tree too; not DummyDevice, a test driver.
foreach(driver OniFile PS1080 PSLink)
  if(EXISTS ${PCL_CAD_TRACKING_OPENNI2_DIR}/OpenNI2/Drivers/lib${driver}.so.0)
    file(CREATE_LINK ${PCL_CAD_TRACKING_OPENNI2_DIR}/OpenNI2/Drivers/lib${driver}.so.0
         ${PCL_CAD_TRACKING_ONI_DRIVER_DIR}/lib${driver}.so.0 SYMBOLIC)
  endif()
endforeach()

# The virtual device (pcl_cad_tracking://SPEC serves openDepthSequence(SPEC)): an OpenNI2 driver, loaded by OpenNI2
# only. OniDriverAPI.h is all it needs of OpenNI2; installed beside Debian's drivers, it is found there too.
add_library(pcl_cad_tracking_oni_driver MODULE oni_driver/pcl_cad_tracking_oni_driver.cpp)
target_include_directories(pcl_cad_tracking_oni_driver SYSTEM PRIVATE ${OpenNI2_INCLUDE_DIR})
target_link_libraries(pcl_cad_tracking_oni_driver PRIVATE pcl_cad_tracking_openni2)
set_target_properties(pcl_cad_tracking_oni_driver PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PCL_CAD_TRACKING_ONI_DRIVER_DIR}
                                                             SUFFIX ".so.0" INSTALL_RPATH "$ORIGIN/../..")
pcl_cad_tracking_strict_warnings(pcl_cad_tracking_oni_driver)
install(TARGETS pcl_cad_tracking_oni_driver LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/OpenNI2/Drivers)
# Installed into Debian's own drivers folder (the .deb: prefix /usr, multiarch libdir), the driver is found by Debian's
# libOpenNI2 as it is, beside Debian's OniFile and camera drivers, and nothing else is needed. Installed under another
# prefix, the same arrangement as the build tree: a libOpenNI2.so.0 link beside the library (found first through its
# RUNPATH $ORIGIN), so that OpenNI2 loads its drivers from <libdir>/OpenNI2/Drivers: ours, and links to Debian's
# OniFile and camera drivers. (Debian's /etc/openni2/OpenNI.ini could move the drivers folder, but only for the
# whole system, and it takes one folder: it cannot add ours to Debian's.)
set(PCL_CAD_TRACKING_DEBIAN_DRIVER_LINKS "")
foreach(driver OniFile PS1080 PSLink)
  if(EXISTS ${PCL_CAD_TRACKING_OPENNI2_DIR}/OpenNI2/Drivers/lib${driver}.so.0)
    list(APPEND PCL_CAD_TRACKING_DEBIAN_DRIVER_LINKS lib${driver}.so.0)
  endif()
endforeach()
install(CODE "
  set(libdir \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}\")
  if(NOT libdir STREQUAL \"${PCL_CAD_TRACKING_OPENNI2_DIR}\")
    set(libdir \"\$ENV{DESTDIR}\${libdir}\")
    file(MAKE_DIRECTORY \"\${libdir}/OpenNI2/Drivers\")
    file(CREATE_LINK ${PCL_CAD_TRACKING_OPENNI2_REAL} \"\${libdir}/libOpenNI2.so.0\" SYMBOLIC)
    foreach(driver ${PCL_CAD_TRACKING_DEBIAN_DRIVER_LINKS})
      file(CREATE_LINK ${PCL_CAD_TRACKING_OPENNI2_DIR}/OpenNI2/Drivers/\${driver} \"\${libdir}/OpenNI2/Drivers/\${driver}\"
           SYMBOLIC)
    endforeach()
  endif()")

install(DIRECTORY include/pcl DESTINATION ${PCL_CAD_TRACKING_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
        PATTERN "*.hpp")
