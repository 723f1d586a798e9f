# A project outside this repository's build, as a PCL user writes one: it finds the installed package and uses the
# library, ProjectiveIcp composed with stock PCL components, and the tracker. test/consumer/run_consumer_test.sh
# installs the package (cmake --install, and the .deb's files), builds this against it and runs it.
cmake_minimum_required(VERSION 3.20)
project(pcl_cad_tracking_consumer LANGUAGES C CXX)

find_package(pcl_cad_tracking 0.1 REQUIRED CONFIG)
find_package(PCL 1.13 REQUIRED COMPONENTS registration)

add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE pcl_cad_tracking::pcl_cad_tracking pcl_registration)
