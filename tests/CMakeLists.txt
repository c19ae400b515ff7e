# Unit and integration tests. One gtest executable per area; each is
# registered with ctest through gtest_discover_tests. Add a test with
#   anc_add_test(NAME source.cpp... LIBS lib...)
find_package(GTest REQUIRED)
include(GoogleTest)

function(anc_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE anc::options GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

anc_add_test(test_dsp test_decimator.cpp test_fir.cpp LIBS anc::engine)
anc_add_test(test_network test_network.cpp LIBS anc::engine)
anc_add_test(test_engine test_engine.cpp test_gradient.cpp test_convergence.cpp LIBS anc::engine)
# Replaces global operator new/malloc: its own executable, nothing else linked in.
anc_add_test(test_realtime test_realtime.cpp LIBS anc::engine)

# Offline processing (issue 3): configuration, sound files, pipeline, `anc process`.
anc_add_test(test_config test_config.cpp LIBS anc::io)

# Live (issue 6): the JACK dummy-server loopback, identify, rt-check, robustness.
if(ANC_BUILD_TOOLS)
  add_test(NAME live_loopback
    COMMAND ${PROJECT_SOURCE_DIR}/tools/live/test_live.sh $<TARGET_FILE:anc> $<TARGET_FILE:anc_rtcheck>)
  set_tests_properties(live_loopback PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)
endif()
