# SPDX-License-Identifier: Apache-2.0
# Unit and integration tests. One gtest executable per area; each is
# registered with ctest through gtest_discover_tests. Add a test with
#   anc_add_test(NAME source.cpp... LIBS lib... [LABEL label])
# Labels, which tools/test selects by (ctest -LE):
#   timing              bound to wall-clock deadlines or to several processes
#                       in step (the live loopback); the sanitizer build's
#                       slowdown breaks them, so it leaves them out.
#   replaces_allocator  defines its own malloc / operator new (counting
#                       allocations); AddressSanitizer must own those, so the
#                       sanitizer build leaves it out.
find_package(GTest REQUIRED)
include(GoogleTest)

function(anc_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE anc::options GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set(props TIMEOUT 600)
  if(ARG_LABEL)
    list(APPEND props LABELS ${ARG_LABEL})
  endif()
  if(ARG_LABEL STREQUAL "timing")
    list(APPEND props RUN_SERIAL TRUE)  # real-time paced: no other test beside them
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

anc_add_test(test_dsp test_decimator.cpp test_fir.cpp LIBS anc::engine)
anc_add_test(test_network test_network.cpp LIBS anc::engine)
anc_add_test(test_node test_node.cpp LIBS anc::engine)
anc_add_test(test_engine test_engine.cpp test_gradient.cpp test_convergence.cpp LIBS anc::sim)
# Replaces global operator new/malloc: its own executable, nothing else linked in.
anc_add_test(test_realtime test_realtime.cpp LIBS anc::engine anc::sim LABEL replaces_allocator)

# Q15 fixed-point path.
anc_add_test(test_q15_kernels test_q15_kernels.cpp LIBS anc::dsp anc::engine)
anc_add_test(test_q15_engine test_q15_engine.cpp LIBS anc::sim)
# Self-contained Q15 checker (no gtest): also cross-built for armhf and run
# under qemu-user by tools/cross-check, which compares its hashes with this build's.
add_executable(q15_crosscheck q15_crosscheck.cpp)
target_link_libraries(q15_crosscheck PRIVATE anc::options anc::engine)
add_test(NAME q15_crosscheck COMMAND q15_crosscheck)
# The host side of tools/m4-cost (no gtest): its hash lines must equal those
# of the Cortex-M4 images run under qemu-system-arm.
add_executable(m4_host m4/m4_host.cpp)
target_include_directories(m4_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(m4_host PRIVATE anc::options anc::engine)
add_test(NAME m4_host COMMAND m4_host)
# The kernels the engine picks on this CPU (reported per emulated CPU by
# tools/cross-aarch64).
find_package(hwy REQUIRED CONFIG)  # Highway's target names
add_executable(kernel_report kernel_report.cpp)
target_link_libraries(kernel_report PRIVATE anc::options anc::engine hwy::hwy)
add_test(NAME kernel_report COMMAND kernel_report)
# Paper experiments: the science on few trials, and the CLI's
# thread-count invariance.
anc_add_test(test_experiment test_experiment.cpp LIBS anc::sim)
if(TARGET anc)
  anc_add_test(test_experiment_cli test_experiment_cli.cpp)
  target_compile_definitions(test_experiment_cli PRIVATE ANC_BINARY="$<TARGET_FILE:anc>")
  add_dependencies(test_experiment_cli anc)
endif()

# Offline processing: configuration, sound files, pipeline, `anc process`
# (not in engine-only builds, e.g. the aarch64 cross build).
if(TARGET anc_io)
  anc_add_test(test_config test_config.cpp LIBS anc::io)
  # docs/configuration.md documents exactly the keys the parser accepts.
  anc_add_test(test_config_docs test_config_docs.cpp LIBS anc::io)
  target_compile_definitions(test_config_docs PRIVATE ANC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET anc_cli)  # the [live] / [identify] rows against anc live's loader
    target_link_libraries(test_config_docs PRIVATE anc_cli)
    target_compile_definitions(test_config_docs PRIVATE ANC_TEST_LIVE_KEYS)
  endif()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ANC_TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
  if(TARGET anc)
    # Runs the anc binary on real files; the path comes from the build.
    anc_add_test(test_process test_process.cpp LIBS anc::io PkgConfig::ANC_TEST_SNDFILE)
    target_compile_definitions(test_process PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
    add_dependencies(test_process anc)
    # Networked nodes: anc cluster (processes over ZeroMQ) against anc process.
    anc_add_test(test_cluster test_cluster.cpp LIBS anc::net anc::sim PkgConfig::ANC_TEST_SNDFILE LABEL timing)
    target_compile_definitions(test_cluster PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
    add_dependencies(test_cluster anc)
  endif()
  anc_add_test(test_spsc_pipeline test_spsc_pipeline.cpp LIBS anc::io)
  anc_add_test(test_offline_inproc test_offline_inproc.cpp LIBS anc::io)
  anc_add_test(test_wire test_wire.cpp LIBS anc::net)  # the node exchange's wire format
  if(TARGET anc)
    # Hardening: anc as a hostile but realistic user runs it.
    anc_add_test(test_hardening test_hardening.cpp LIBS anc::io anc::sim PkgConfig::ANC_TEST_SNDFILE LABEL timing)
    target_compile_definitions(test_hardening PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
    add_dependencies(test_hardening anc)
  endif()
  if(TARGET anc)
    anc_add_test(test_memory test_memory.cpp LIBS PkgConfig::ANC_TEST_SNDFILE)
    target_compile_definitions(test_memory PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
    add_dependencies(test_memory anc)
  endif()
  # Every JSON output parses with Python's json module and has "schema" and its
  # fields (json_reports.py); the live ones are checked in tools/live/test_live.sh.
  find_package(Python3 COMPONENTS Interpreter)
  if(TARGET anc AND Python3_Interpreter_FOUND)
    add_test(NAME json_outputs
      COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_json_outputs.py $<TARGET_FILE:anc>)
    set_tests_properties(json_outputs PROPERTIES TIMEOUT 300)
  endif()
endif()

# The optimized (SoA) engine path against the scalar reference path.
anc_add_test(test_soa test_soa.cpp LIBS anc::engine)
target_include_directories(test_soa PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)  # layout_policy.hpp
if(NOT ANC_NATIVE)
  target_compile_definitions(test_soa PRIVATE ANC_TEST_SOA_EXACT)
endif()

# Live: the JACK dummy-server loopback, identify, rt-check, robustness.
if(ANC_BUILD_TOOLS)
  add_test(NAME live_loopback
    COMMAND ${PROJECT_SOURCE_DIR}/tools/live/test_live.sh $<TARGET_FILE:anc> $<TARGET_FILE:anc_rtcheck>)
  # Real-time JACK runs, and anc_rtcheck wraps malloc and the pthread locks.
  set_tests_properties(live_loopback PROPERTIES TIMEOUT 500 RUN_SERIAL TRUE LABELS "timing;replaces_allocator")
  # The coupled room (SPEC §12): plant, identify of the N x N matrix, live adfxlms.
  add_test(NAME live_loopback_coupled
    COMMAND ${PROJECT_SOURCE_DIR}/tools/live/test_live_coupled.sh $<TARGET_FILE:anc_rtcheck>)
  set_tests_properties(live_loopback_coupled PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE LABELS "timing;replaces_allocator")
  # Faults of the live loop, a few seconds each (tools/live/test_live_faults.sh).
  foreach(fault server-kill silence nonfinite nodes period-mismatch limit)
    add_test(NAME live_fault_${fault}
      COMMAND ${PROJECT_SOURCE_DIR}/tools/live/test_live_faults.sh $<TARGET_FILE:anc> ${fault})
    set_tests_properties(live_fault_${fault} PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE LABELS timing)
  endforeach()
endif()

# `anc process` with kernel = "q15" on PCM16 files (q15cli).
if(TARGET anc)
  anc_add_test(test_process_q15 test_process_q15.cpp LIBS anc::io anc::sim PkgConfig::ANC_TEST_SNDFILE)
  target_compile_definitions(test_process_q15 PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
  add_dependencies(test_process_q15 anc)
endif()

# The Wiener floors of a recording and `anc process`'s report of them.
if(TARGET anc)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(nlohmann_json 3 REQUIRED)
  anc_add_test(test_floors test_floors.cpp
    LIBS anc::io anc::sim Eigen3::Eigen nlohmann_json::nlohmann_json PkgConfig::ANC_TEST_SNDFILE)
  target_compile_definitions(test_floors PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
  add_dependencies(test_floors anc)
endif()

# Hardening: the watchdog's burst counting; experiment threads.
anc_add_test(test_hardening_engine test_hardening_engine.cpp LIBS anc::sim)

# The virtual room of `anc plant` (engine/room.hpp) against a naive model.
anc_add_test(test_room test_room.cpp LIBS anc::sim)
# The coupled plant and its controllers against a naive model.
anc_add_test(test_coupled test_coupled.cpp LIBS anc::engine)
# Online secondary-path modelling against a naive model.
anc_add_test(test_online_model test_online_model.cpp LIBS anc::engine)
anc_add_test(test_online_recovery test_online_recovery.cpp LIBS anc::sim)
# E4 (acoustic coupling) and the multichannel Wiener floor.
anc_add_test(test_experiment_e4 test_experiment_e4.cpp LIBS anc::sim)
# The image-source room model against closed forms.
anc_add_test(test_image_source test_image_source.cpp LIBS anc::sim)

# The live loop without JACK: room + engine with one period of loop delay, the
# default step's margin against model phase errors, anc live's divergence supervisor.
if(TARGET anc)
  anc_add_test(test_live_loop test_live_loop.cpp LIBS anc_cli)
  target_compile_definitions(test_live_loop PRIVATE ANC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Layers point one way and the runtime stays free of Eigen and threads
# (tests/layering/check_layers.cmake); the fixture proves the check fails.
include(layering/layering.cmake)
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR}
  CALL anc_write_layering_facts "${PROJECT_BINARY_DIR}/layering_facts.cmake")
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DFACTS=${PROJECT_BINARY_DIR}/layering_facts.cmake -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
add_test(NAME layering_detects_violations COMMAND ${CMAKE_COMMAND}
  -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture -DFACTS=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture/facts.cmake
  -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
set_tests_properties(layering_detects_violations PROPERTIES PASS_REGULAR_EXPRESSION "check_layers: 10 violation")

# The bash completion (anc --bash-completion) against the CLI's help texts.
if(TARGET anc)
  add_test(NAME bash_completion COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_completion.sh $<TARGET_FILE:anc>)
endif()

# Fuzzing: the libFuzzer targets of tests/fuzz, Clang only; built
# and run by tools/fuzz (and a short run in tools/test).
option(ANC_FUZZ "Build the libFuzzer targets of tests/fuzz (Clang)" OFF)
if(ANC_FUZZ AND TARGET anc_io)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ANC_FUZZ needs Clang (-DCMAKE_CXX_COMPILER=clang++-19)")
  endif()
  target_compile_options(anc_options INTERFACE -fsanitize=fuzzer-no-link)  # coverage of the libraries
  add_subdirectory(fuzz)
endif()
