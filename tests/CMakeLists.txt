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


# Offline processing (issue 3): configuration, sound files, pipeline, `anc process`.
anc_add_test(test_config test_config.cpp LIBS anc::io)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ANC_TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
if(TARGET anc)
  # Runs the anc binary on real files; the path comes from the build.
  anc_add_test(test_process test_process.cpp LIBS anc::io PkgConfig::ANC_TEST_SNDFILE)
  target_compile_definitions(test_process PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
  add_dependencies(test_process anc)
endif()
anc_add_test(test_spsc_pipeline test_spsc_pipeline.cpp LIBS anc::engine)
anc_add_test(test_offline_inproc test_offline_inproc.cpp LIBS anc::io)
if(TARGET anc)
  anc_add_test(test_memory test_memory.cpp LIBS PkgConfig::ANC_TEST_SNDFILE)
  target_compile_definitions(test_memory PRIVATE ANC_EXE="$<TARGET_FILE:anc>")
  add_dependencies(test_memory anc)
endif()
