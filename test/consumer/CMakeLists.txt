# A project outside cutflow's tree that uses the installed package, as a user's would
# (run by the CTest test `installed_package_builds_a_consumer`, cmake/test_consumer.cmake).
cmake_minimum_required(VERSION 3.16)
project(cutflow_consumer LANGUAGES CXX)
find_package(cutflow 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cutflow::cutflow)
