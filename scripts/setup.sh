#!/usr/bin/env bash
# Installs the Debian packages that grain's build, tests, benchmarks and fuzzers need. Idempotent: when every package
# is already installed it only checks and returns.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-14-dev
  libopenmesh-dev libopenexr-dev libimath-dev libtbb-dev libzstd-dev
  libpng-dev libjpeg62-turbo-dev libtiff-dev zlib1g-dev
  libcli11-dev nlohmann-json3-dev libeigen3-dev libboost-graph-dev libzip-dev libpugixml-dev libmd-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  time ccache jq
  slurmctld slurmd slurm-client munge
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
