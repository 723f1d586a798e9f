# A project that wants the tracker and nothing else: CXX only, the core component only. run_consumer_test.sh builds
# it against the installed package and the .deb's files, runs it, and checks with ldd that it loads no VTK, OpenNI2,
# X11 or OpenGL library.
cmake_minimum_required(VERSION 3.20)
project(pcl_cad_tracking_core_consumer LANGUAGES CXX)

find_package(pcl_cad_tracking 0.1 REQUIRED CONFIG COMPONENTS core)

add_executable(core_consumer core_consumer.cpp)
target_link_libraries(core_consumer PRIVATE pcl_cad_tracking::core)
