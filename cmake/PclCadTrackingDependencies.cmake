# Every dependency comes from a Debian 12 package (see scripts/setup.sh); nothing is vendored or downloaded.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)

# Debian's VTK 9.1 exports a VTK::mpi target that names MPI::MPI_C, which exists only after find_package(MPI) (which needs the C language enabled).
find_package(MPI COMPONENTS C)

# VTK before PCL so that our renderer names exactly the modules it uses.
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonTransforms
  FiltersCore FiltersSources FiltersGeneral
  IOGeometry IOImage IOImport IOLegacy IOPLY IOXML
  RenderingCore RenderingOpenGL2
  ChartsCore ViewsContext2D RenderingContextOpenGL2)

# PCL's config calls find_package(VTK) with its own, shorter module list and overwrites VTK_LIBRARIES: keep ours.
set(PCL_CAD_TRACKING_VTK_LIBRARIES ${VTK_LIBRARIES})

# The PCL libraries the core component links PUBLIC, also named by the installed package's config
# (pcl_cad_trackingConfig.cmake.in). None of them links VTK. io (PCD comparisons in the tests) and visualization
# (PCLVisualizer for pcl_cad_track -view, in visualization/tracking_viewer.cpp only; no public header names it) do,
# and only the tests and the visualization component use them.
set(PCL_CAD_TRACKING_CORE_PCL_TARGETS pcl_common pcl_registration pcl_features pcl_search pcl_kdtree pcl_filters pcl_sample_consensus)
find_package(PCL 1.13 REQUIRED COMPONENTS common registration features search kdtree filters sample_consensus io
                                       visualization)
find_package(PNG REQUIRED) # 16-bit depth PNGs, read and written with libpng directly for exact error reporting
find_package(OpenNI2 REQUIRED) # ONI recording and playback through OpenNI2's own drivers (io/oni_io.h); cmake/FindOpenNI2.cmake
# renderer/offscreen_display.cpp opens and checks the X connections VTK's windows render through (Xlib and GLX), so
# that an unusable display is an exception instead of VTK's abort().
find_package(X11 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS GLX)
find_package(yaml-cpp REQUIRED) # calibration YAML and JSON (camera_intrinsics_io.cpp); Debian's 0.7 defines target yaml-cpp
