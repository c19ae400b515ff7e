# anc::engine — network, engine, Wiener bound, scenarios. No files, no devices.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(anc_engine
  src/engine.cpp
  src/engine_q15.cpp
  src/experiment.cpp
  src/network.cpp
  src/scenario.cpp
  src/wiener.cpp)
add_library(anc::engine ALIAS anc_engine)
target_include_directories(anc_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_engine PUBLIC anc::dsp anc::platform PRIVATE Eigen3::Eigen anc::options)
