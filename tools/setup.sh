# Shared by tools/test and tools/demo: package installation and the build.
# Sourced, not run.

# Debian packages the project needs (build, tests, benchmarks, plots).
ANC_PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev
  libsndfile1-dev portaudio19-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  python3-matplotlib libliquid-dev
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib g++-arm-linux-gnueabihf qemu-user
  jackd2 libjack-jackd2-dev
)

anc_install_packages() {
  local missing=()
  local p
  for p in "${ANC_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    local sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}" >&2
  fi
}

# anc_build BUILD_DIR [cmake args...]
anc_build() {
  local dir=$1; shift
  cmake -S "$here" -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$dir" -j "$(nproc)"
}
