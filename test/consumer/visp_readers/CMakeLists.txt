# The core component plus the project's own readers (io: ViSP .bin depth frames, .cao models), as a user tracking
# ViSP-format data would link them: still no VTK. run_consumer_test.sh builds it against the installed package and
# the .deb's files, runs it on Castle-simu, and checks with ldd that it loads no VTK, OpenNI2, X11 or OpenGL library.
cmake_minimum_required(VERSION 3.20)
project(pcl_cad_tracking_visp_consumer LANGUAGES CXX)

find_package(pcl_cad_tracking 0.1 REQUIRED CONFIG COMPONENTS core io)

add_executable(visp_consumer visp_consumer.cpp)
target_link_libraries(visp_consumer PRIVATE pcl_cad_tracking::io)
