# A program of one's own on an installed liquepipe (CTest install.prefix):
# find_package(liquepipe) and its modules as liquepipe::<module>.
cmake_minimum_required(VERSION 3.18)
# C as well: dolfinx's package config finds HDF5 through a C test program.
project(liquepipe_consumer C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(liquepipe 0.20 REQUIRED)
add_executable(terzaghi terzaghi.cpp)
target_include_directories(terzaghi PRIVATE ${REFERENCE_DIR}) # tests/reference.h
target_link_libraries(terzaghi PRIVATE liquepipe::scene)
