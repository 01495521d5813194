#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# deps.sh PROFILE — installs the Debian 12 packages the project needs, only when missing.
#   serve: what building and running the server needs
#   test:  serve + the test oracles (Orocos KDL), GoogleTest, Google Benchmark, Python gRPC
#   fuzz:  test + clang-14 with libFuzzer
#   lint:  test + clang-format-14 and clang-tidy-14
#   only PKG...: exactly the packages named (the language clients' scripts list their own)
# Must run as root (or with sudo available) on Debian 12.
set -euo pipefail
profile=${1:-test}
[ $# -gt 0 ] && shift

serve_pkgs=(g++ cmake ninja-build pkg-config libeigen3-dev libabsl-dev liburdfdom-dev
            libconsole-bridge-dev libgrpc++-dev libprotobuf-dev protobuf-compiler
            protobuf-compiler-grpc libssl-dev libcpp-httplib-dev prometheus-cpp-dev)
test_pkgs=(libgtest-dev libgmock-dev libbenchmark-dev liborocos-kdl-dev libkdl-parser-dev
           python3-grpcio python3-grpc-tools python3-protobuf openssl procps)
fuzz_pkgs=(clang-14 libclang-rt-14-dev libfuzzer-14-dev)
lint_pkgs=(clang-format-14 clang-tidy-14)

pkgs=("${serve_pkgs[@]}")
case "$profile" in
  only) pkgs=("$@") ;;
  serve) ;;
  test) pkgs+=("${test_pkgs[@]}") ;;
  fuzz) pkgs+=("${test_pkgs[@]}" "${fuzz_pkgs[@]}") ;;
  lint) pkgs+=("${test_pkgs[@]}" "${lint_pkgs[@]}") ;;
  *) echo "deps.sh: unknown profile '$profile' (serve, test, fuzz, lint, only PKG...)" >&2; exit 2 ;;
esac

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "deps.sh: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
# Packages that ship a system service (nginx-core, prometheus) must not start it: the tests run
# their own instances on free ports. A temporary policy-rc.d (exit 101: "action forbidden") stops
# invoke-rc.d from starting them; one already there is left alone.
policy=/usr/sbin/policy-rc.d
if [ ! -e "$policy" ]; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee "$policy" >/dev/null
  $SUDO chmod 755 "$policy"
  trap '$SUDO rm -f "$policy"' EXIT
fi
$SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
$SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
