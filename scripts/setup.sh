#!/usr/bin/env bash
# Installs every dependency of exshade from Debian's packages (with --bench, also the peers the
# benchmarks compare against; with --fuzz, clang and its sanitizer and libFuzzer runtimes). Idempotent: when everything is
# present it only runs dpkg-query (about a second) and installs nothing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopenvdb-dev libnanovdb-dev libopenvdb-tools libboost-iostreams-dev
  libopenexr-dev libpng-dev libopenimageio-dev openimageio-tools
  libglm-dev libtbb-dev libblosc-dev zlib1g-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libnifti2-dev libteem-dev
  mricron-data libvolpack1-dev invesalius-examples insighttoolkit5-examples
  python3-matplotlib
  libcpp-httplib-dev
  libopenmpi-dev openmpi-bin
  chromium chromium-driver python3-selenium
)

# The benchmarks' peers (scripts/bench.sh): VTK's CPU ray caster, under Xvfb.
if [[ "${1:-}" == "--bench" ]]; then
  PACKAGES+=(python3-vtk9 xvfb xauth hyperfine)
fi

# The sanitizer and fuzzing stage (scripts/sanitize.sh, scripts/fuzz.sh): clang-14 with libFuzzer,
# ASan and UBSan (GCC's ASan/UBSan runtimes come with build-essential).
if [[ "${1:-}" == "--fuzz" ]]; then
  PACKAGES+=(clang libclang-rt-14-dev)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "setup: installing ${#missing[@]} Debian package(s): ${missing[*]}" >&2
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
