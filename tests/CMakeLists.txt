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


# The optimized (SoA) engine path against the scalar reference path.
anc_add_test(test_soa test_soa.cpp LIBS anc::engine)
if(NOT ANC_NATIVE)
  target_compile_definitions(test_soa PRIVATE ANC_TEST_SOA_EXACT)
endif()
