#!/usr/bin/env bash
# Installs the Debian packages jumpsim builds and runs with (only those missing).
set -euo pipefail
packages=(build-essential cmake pkg-config libeigen3-dev libsundials-dev libboost-dev nlohmann-json3-dev libcli11-dev
          libgtest-dev libbenchmark-dev libnlopt-cxx-dev libceres-dev python3-matplotlib python3-pil python3-jsonschema
          clang libclang-rt-14-dev libomp-14-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
