#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# node-test.sh — the Node.js client (clients/node) tested against the real kinematics-server:
# installs the locked npm dependencies (npm ci: @grpc/grpc-js, @grpc/proto-loader) and runs
# `node --test` (health, URDF + skeleton-message registration, FK / Jacobian vs closed forms, IK,
# an IkSession of moving targets, Panda from ../shared/models when present, error codes,
# re-registration after eviction), then the Node.js examples of README.md and docs/*.md
# (scripts/doc-examples.py --only=node). The tests start the server themselves on free loopback ports.
# Env: KIN_SERVER_BIN (default build/bin/kinematics-server — the CI's test step builds it),
#      KIN_MODELS_DIR (default ../shared/models).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
export KIN_SERVER_BIN=${KIN_SERVER_BIN:-$REPO/build/bin/kinematics-server}
if [ ! -x "$KIN_SERVER_BIN" ]; then
  echo "node-test: no server binary at $KIN_SERVER_BIN (build it: ninja -C build kinematics-server)" >&2
  exit 1
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "node-test: installing Debian's nodejs and npm"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
    --no-install-recommends nodejs npm >/dev/null
fi
echo "node-test: node $(node --version), npm $(npm --version)"
cd clients/node
timeout 600 npm ci --no-audit --no-fund --loglevel=error
timeout 600 node --test test/
# The Node.js examples of README.md and docs/*.md (the docs.examples ctest runs the others).
cd "$REPO"
timeout 300 /usr/bin/python3 scripts/doc-examples.py --build="$(dirname "$(dirname "$KIN_SERVER_BIN")")" --only=node
