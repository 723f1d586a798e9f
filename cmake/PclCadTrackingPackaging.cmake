# What `cmake --install` and `cpack -G DEB` deliver: the component libraries with an exported CMake target set and
# their package config, pkg-config files, the headers (installed by pcl_cad_tracking/CMakeLists.txt), the programs
# (examples/CMakeLists.txt) and the documentation.
include(CMakePackageConfigHelpers)

# What the package config needs to know of the components (pcl_cad_tracking/components.txt).
string(REPLACE "pcl_" "" PCL_CAD_TRACKING_CORE_PCL_COMPONENTS "${PCL_CAD_TRACKING_CORE_PCL_TARGETS}")
string(REPLACE ";" " " PCL_CAD_TRACKING_CORE_PCL_COMPONENTS "${PCL_CAD_TRACKING_CORE_PCL_COMPONENTS}")

set(PCL_CAD_TRACKING_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_cad_tracking)
install(EXPORT pcl_cad_trackingTargets NAMESPACE pcl_cad_tracking:: DESTINATION ${PCL_CAD_TRACKING_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/pcl_cad_trackingConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_trackingConfig.cmake
                              INSTALL_DESTINATION ${PCL_CAD_TRACKING_CMAKE_DIR})
# 0.x: a minor release may break the API, so only the same major.minor is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_trackingConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_trackingConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_trackingConfigVersion.cmake
        DESTINATION ${PCL_CAD_TRACKING_CMAKE_DIR})

# Debian's limits: a synopsis under 80 characters, description lines under 80 (lintian).
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time depth camera tracking against CAD models, as a PCL module")

# pkg-config: one file per component (pcl_cad_tracking_core.pc, ...), each requiring the components it may include
# and, for core, PCL's own .pc files (Debian's libpcl-dev ships pcl_common.pc, ...), which bring PCL's and Eigen's
# flags; pcl_cad_tracking.pc requires them all. The prefix is found from the .pc file's own place, so the files stay
# right under `cmake --install --prefix P`.
file(RELATIVE_PATH PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX "${PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX}")
set(PCL_CAD_TRACKING_PKGCONFIG_ALL "")
foreach(component IN LISTS PCL_CAD_TRACKING_COMPONENTS)
  set(PCL_CAD_TRACKING_PKGCONFIG_NAME pcl_cad_tracking_${component})
  set(PCL_CAD_TRACKING_PKGCONFIG_LIBS "-lpcl_cad_tracking_${component}")
  set(PCL_CAD_TRACKING_PKGCONFIG_REQUIRES "")
  foreach(dependency IN LISTS PCL_CAD_TRACKING_COMPONENT_${component}_DEPENDS)
    string(APPEND PCL_CAD_TRACKING_PKGCONFIG_REQUIRES " pcl_cad_tracking_${dependency}")
  endforeach()
  if(component STREQUAL "core")
    set(PCL_CAD_TRACKING_PKGCONFIG_REQUIRES "eigen3")
    foreach(pcl_target ${PCL_CAD_TRACKING_CORE_PCL_TARGETS})
      string(APPEND PCL_CAD_TRACKING_PKGCONFIG_REQUIRES " ${pcl_target}")
    endforeach()
  endif()
  string(STRIP "${PCL_CAD_TRACKING_PKGCONFIG_REQUIRES}" PCL_CAD_TRACKING_PKGCONFIG_REQUIRES)
  string(APPEND PCL_CAD_TRACKING_PKGCONFIG_ALL " pcl_cad_tracking_${component}")
  configure_file(${CMAKE_CURRENT_LIST_DIR}/pcl_cad_tracking.pc.in
                 ${CMAKE_CURRENT_BINARY_DIR}/pkgconfig/pcl_cad_tracking_${component}.pc @ONLY)
endforeach()
set(PCL_CAD_TRACKING_PKGCONFIG_NAME pcl_cad_tracking)
set(PCL_CAD_TRACKING_PKGCONFIG_LIBS "")
string(STRIP "${PCL_CAD_TRACKING_PKGCONFIG_ALL}" PCL_CAD_TRACKING_PKGCONFIG_REQUIRES)
configure_file(${CMAKE_CURRENT_LIST_DIR}/pcl_cad_tracking.pc.in ${CMAKE_CURRENT_BINARY_DIR}/pkgconfig/pcl_cad_tracking.pc
               @ONLY)
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/pkgconfig/ DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/datasets/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/datasets)

# One Debian package with the library, headers, programs and documentation. The runtime libraries it links come
# from dpkg-shlibdeps; the headers need PCL's and Eigen's development packages, declared by hand.
set(CPACK_PACKAGE_NAME pcl-cad-tracking)
set(CPACK_PACKAGE_VENDOR "pcl_cad_tracking developers")
set(CPACK_PACKAGE_CONTACT "pcl_cad_tracking developers <pcl-cad-tracking@localhost>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libpcl-dev (>= 1.13), libeigen3-dev (>= 3.4)")
# Rendering without a display starts Xvfb (see offscreen_display.h); ViSP's datasets are the programs' defaults.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "xvfb, xauth, visp-images-data")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "The method of Korkalo & Kahn (2016): renders a CAD model at the previous\\n\
pose, aligns the raw depth frame to the rendered depth with projective\\n\
point-to-plane ICP as a pcl::Registration, and composes the increment onto\\n\
the pose. Component libraries, headers, CMake package, pkg-config files, the\\n\
pcl_cad_* programs and the documentation.")
# lintian's findings on the package and what was done about each: docs/PACKAGING.md.
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS_POLICY ">=")
# The shared libraries are in the multiarch folder: ldconfig runs through dpkg's trigger.
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_LIST_DIR}/debian/triggers)
include(CPack)
