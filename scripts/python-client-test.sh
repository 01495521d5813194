#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# python-client-test.sh — the Python client (clients/python, import name kinematics_client)
# tested against the real kinematics-server: installs the Debian packages it needs when missing,
# makes a venv (--system-site-packages) in a temporary directory, pip-installs the package from
# the source tree offline (--no-build-isolation --no-index: the stubs are generated from proto/
# by grpc_tools.protoc at install time), then runs its unittest suite (which starts the server
# itself on free loopback ports and runs the README's example). Exits non-zero on any failure.
# Env: KIN_SERVER_BIN (default build/bin/kinematics-server — the CI's test step builds it),
#      KIN_MODELS_DIR (default ../shared/models; the UR5 checks are skipped when absent).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
export KIN_SERVER_BIN=${KIN_SERVER_BIN:-$REPO/build/bin/kinematics-server}
if [ ! -x "$KIN_SERVER_BIN" ]; then
  echo "python-client-test: no server binary at $KIN_SERVER_BIN (build it: ninja -C build kinematics-server)" >&2
  exit 1
fi
timeout 900 bash scripts/deps.sh only python3-grpcio python3-grpc-tools python3-protobuf \
  python3-numpy python3-venv python3-pip python3-setuptools python3-wheel

tmp=$(mktemp -d /tmp/kin-python-client.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
timeout 120 /usr/bin/python3 -m venv --system-site-packages "$tmp/venv"
# pip 23 builds a local directory in place: start from a clean build tree (git-ignored).
rm -rf clients/python/build clients/python/src/kinematics_client.egg-info
timeout 300 "$tmp/venv/bin/pip" install --quiet --no-build-isolation --no-index "$REPO/clients/python"
leaked=$(git ls-files --others --exclude-standard -- clients/python 2>/dev/null | grep -E '_pb2|_generated' || true)
if [ -n "$leaked" ]; then
  echo "python-client-test: the install wrote generated files that git would commit:" >&2
  echo "$leaked" >&2
  exit 1
fi
echo "python-client-test: $("$tmp/venv/bin/python" -c 'import grpc, numpy, google.protobuf as p, kinematics_client as k; print("kinematics_client", k.__version__, "grpcio", grpc.__version__, "protobuf", p.__version__, "numpy", numpy.__version__)')"
# From the temporary directory, so that the installed package is the one imported.
cd "$tmp"
timeout 300 "$tmp/venv/bin/python" -m unittest discover -s "$REPO/clients/python/tests" -v
