# SPDX-License-Identifier: Apache-2.0
# anc::net — the transports of networked nodes (SPEC §13): the wire format
# and the ZeroMQ transport (Debian libzmq3-dev, cppzmq-dev), above the engine,
# which defines the neighbour exchange they fill (anc/engine/exchange.hpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_library(anc_net src/wire.cpp src/zmq_transport.cpp)
add_library(anc::net ALIAS anc_net)
target_include_directories(anc_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_net PUBLIC anc::engine anc::io Threads::Threads PRIVATE PkgConfig::ZMQ anc::options)
