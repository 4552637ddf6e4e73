#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs every Debian 12 package gkplan builds, tests or runs with.
# Idempotent: packages already present are skipped, so running it again is cheap.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libgrpc++-dev libgrpc-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev
  libbullet-dev
  libpcl-dev
  libopencv-dev
  libapriltag-dev
  cyclonedds-dev cyclonedds-tools
  libboost-graph-dev
  libcli11-dev
  liburdfdom-dev libkdl-parser-dev liborocos-kdl-dev
  libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  gnuplot-nox jq python3
  librsvg2-bin
  libssl-dev openssl
  nginx-light
  clang-14 libclang-rt-14-dev llvm-14
  python3-yaml
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
