# SPDX-License-Identifier: Apache-2.0
# The examples of docs/install.md, built against an installed anc:
#   cmake -S docs/examples -B /tmp/ex -DCMAKE_PREFIX_PATH=<prefix> && cmake --build /tmp/ex
#   ctest --test-dir /tmp/ex
# (tools/package/check examples does this). Each prints what it computed and
# exits 0 when its own check holds. The firmware example (firmware/) is built
# by firmware/run with the Arm toolchain instead.
cmake_minimum_required(VERSION 3.25)
project(anc_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(anc 0.2 REQUIRED COMPONENTS engine sim)
enable_testing()
foreach(example engine_buffer engine_q15 custom_combination)
  add_executable(${example} ${example}.cpp)
  add_test(NAME ${example} COMMAND ${example})
endforeach()
target_link_libraries(engine_buffer PRIVATE anc::engine)
target_link_libraries(engine_q15 PRIVATE anc::engine)
target_link_libraries(custom_combination PRIVATE anc::sim)
