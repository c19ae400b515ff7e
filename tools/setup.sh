# SPDX-License-Identifier: Apache-2.0
# Shared by tools/test, tools/demo and the other tools: package installation
# and the build. Sourced, not run.

# Debian packages, in two sets.
# The demo set builds and runs the `anc` binary (tools/demo): the compiler,
# CMake, pkg-config and the libraries anc links (Eigen, libsndfile, PortAudio,
# the JACK client library, toml++, CLI11, nlohmann-json, ZeroMQ with cppzmq,
# Highway).
ANC_DEMO_PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libsndfile1-dev portaudio19-dev libjack-jackd2-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libzmq3-dev cppzmq-dev
  libhwy-dev
)
# The test set is what only tools/test (and the benchmark tools) use: the test
# and benchmark libraries, liquid-dsp for the benchmark's peer row, matplotlib
# for `anc experiment`'s figures, the cross compilers and qemu of
# tools/cross-check and of the firmware example (qemu-system-arm), help2man
# and man-db for the man page (tools/package/check), the JACK server of the
# live loopback test, Clang 19
# with its sanitizer runtimes, llvm-symbolizer (llvm-19) and format/tidy tools,
# and the Python module's build and tests (python3-dev, pybind11, NumPy, pytest).
ANC_TEST_PACKAGES=(
  libgtest-dev libgmock-dev libbenchmark-dev libliquid-dev python3-matplotlib
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib g++-arm-linux-gnueabihf qemu-user qemu-system-arm
  help2man man-db
  jackd2
  clang-19 libclang-rt-19-dev llvm-19 clang-format-19 clang-tidy-19 libfuzzer-19-dev
)
ANC_PACKAGES=("${ANC_DEMO_PACKAGES[@]}" "${ANC_TEST_PACKAGES[@]}")

# anc_install_packages [PACKAGE...]: installs those of the packages (default:
# both sets) that are missing. Recommended packages are left out: nothing here
# needs them, and they are most of the download.
anc_install_packages() {
  local want=("$@")
  ((${#want[@]})) || want=("${ANC_PACKAGES[@]}")
  local missing=()
  local p
  for p in "${want[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    local sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
  fi
}

# anc_configure BUILD_DIR [cmake args...]: a Release build unless the args
# say otherwise.
anc_configure() {
  local dir=$1; shift
  cmake -S "$here" -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
}

# anc_build BUILD_DIR [cmake args...]: configures and builds every target.
anc_build() {
  local dir=$1; shift
  anc_configure "$dir" "$@"
  cmake --build "$dir" -j "$(nproc)"
}
