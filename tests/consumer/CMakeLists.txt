# SPDX-License-Identifier: Apache-2.0
# A project outside the tree that uses an installed anc through its CMake
# package (tools/package/check builds it against a temporary prefix):
#   cmake -S tests/consumer -B /tmp/c -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.25)
project(anc_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(anc 0.2 REQUIRED COMPONENTS engine)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE anc::engine)
