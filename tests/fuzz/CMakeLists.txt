# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (ANC_FUZZ=ON, Clang only; tools/fuzz builds and runs
# them under AddressSanitizer + UBSan). Seed corpora: corpus/<target>/.
foreach(t config taps sound engine)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE anc::options anc::io)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
