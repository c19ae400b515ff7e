// SPDX-License-Identifier: Apache-2.0
// `anc --version`: the project version, the git revision the binary was built
// from, the kernels and vector instruction set it runs on this CPU, and the
// versions of the libraries it links (run-time versions where the library
// reports one, else the version of the headers it was built with).
#include <jack/jack.h>
#include <portaudio.h>
#include <sndfile.h>
#include <toml++/impl/version.h>
#include <CLI/Version.hpp>
#include <Eigen/Core>  // EIGEN_*_VERSION
#include <nlohmann/detail/abi_macros.hpp>

#include <string>

#include "anc/engine/engine.hpp"
#include "anc/version.hpp"
#include "commands.hpp"

namespace anc::cli {

const char* build_revision() noexcept;  // generated at build time (tools/package/revision.cmake)

namespace {

std::string isa_name(std::size_t vector_bytes) {
  switch (vector_bytes) {
    case 64:
      return "avx512 (64-byte vectors)";
    case 32:
      return "avx2 (32-byte vectors)";
    case 16:
      return "128-bit vectors";
    default:
      return "generic (scalar, auto-vectorized)";
  }
}

std::string dotted(int a, int b, int c) {
  return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
}

}  // namespace

std::string version_text() {
  std::string s = "anc " + std::string(kVersion) + " (git " + build_revision() + ")\n";
  s += "kernels: f32/f64 optimized path " + isa_name(simd_vector_bytes(EngineConfig::Simd::best)) +
       " on this CPU; q15 scalar integer (bit-exact model of the Arm target)\n";
  s += "libraries: ";
  s += std::string(sf_version_string()) + ", ";
  const int pa = Pa_GetVersion();  // 0xMMmmpp
  s += "PortAudio " + dotted((pa >> 16) & 0xFF, (pa >> 8) & 0xFF, pa & 0xFF) + ", ";
  s += "JACK " + std::string(jack_get_version_string()) + ", ";
  s += "toml++ " + dotted(TOML_LIB_MAJOR, TOML_LIB_MINOR, TOML_LIB_PATCH) + ", ";
  s += "CLI11 " CLI11_VERSION ", ";
  s += "nlohmann-json " +
       dotted(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH) + ", ";
  s += "Eigen " + dotted(EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  return s;
}

}  // namespace anc::cli
