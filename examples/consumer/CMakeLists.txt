# An external robot-stack project using an installed demoseg: the two lines below are all it takes.
cmake_minimum_required(VERSION 3.16...3.25)
project(demoseg_consumer LANGUAGES C CXX)
find_package(demoseg 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE demoseg::core)
