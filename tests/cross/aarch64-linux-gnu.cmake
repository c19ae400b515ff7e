# SPDX-License-Identifier: Apache-2.0
# CMake toolchain for the aarch64 cross build of the runtime and simulator
# tests (tools/cross-aarch64): Debian's aarch64-linux-gnu cross compiler,
# the arm64 multiarch GoogleTest, and qemu-user to run (and list) the test
# binaries. QEMU_CPU in the environment picks the emulated CPU.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
# Libraries and packages of the target only (multiarch: /usr/lib/aarch64-linux-gnu);
# headers are shared with the host (header-only Eigen, GoogleTest's headers).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
