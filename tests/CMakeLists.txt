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
