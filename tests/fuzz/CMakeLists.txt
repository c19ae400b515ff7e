# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (ANC_FUZZ=ON, Clang only; tools/fuzz builds and runs
# them under AddressSanitizer + UBSan). Seed corpora: corpus/<target>/.
foreach(t config taps sound engine)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE anc::options anc::io)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
# The node exchange's wire decoder, where anc::net is built (libzmq).
if(TARGET anc_net)
  add_executable(fuzz_wire fuzz_wire.cpp)
  target_link_libraries(fuzz_wire PRIVATE anc::options anc::net)
  target_compile_options(fuzz_wire PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_wire PRIVATE -fsanitize=fuzzer)
endif()
