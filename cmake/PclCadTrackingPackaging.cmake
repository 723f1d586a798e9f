# What `cmake --install` and `cpack -G DEB` deliver: the library with an exported CMake target set and its package
# config, a pkg-config file, the headers (installed by pcl_cad_tracking/CMakeLists.txt), the programs
# (examples/CMakeLists.txt) and the documentation.
include(CMakePackageConfigHelpers)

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

set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Real-time depth camera tracking against CAD models (Korkalo & Kahn 2016) as a PCL module")

# pkg-config: PCL's own .pc files (Debian's libpcl-dev ships pcl_common.pc, ...) bring its flags and Eigen's.
set(PCL_CAD_TRACKING_PKGCONFIG_REQUIRES "eigen3")
foreach(component ${PCL_CAD_TRACKING_PCL_COMPONENTS})
  string(APPEND PCL_CAD_TRACKING_PKGCONFIG_REQUIRES " pcl_${component}")
endforeach()
# The prefix is found from the .pc file's own place, so the file stays right under `cmake --install --prefix P`.
file(RELATIVE_PATH PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX "${PCL_CAD_TRACKING_PKGCONFIG_TO_PREFIX}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/pcl_cad_tracking.pc.in ${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_tracking.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_cad_tracking.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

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
    "Renders a CAD model at the previous pose, aligns the raw depth frame to the rendered depth with projective\\n\
point-to-plane ICP as a pcl::Registration, and composes the increment onto the pose. Library, headers, CMake\\n\
package (find_package(pcl_cad_tracking)), pkg-config file, the pcl_cad_* programs and the documentation.")
include(CPack)
