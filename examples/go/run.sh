#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# examples/go/run.sh — builds the Go example client against Debian 12's packages and runs it
# against a real kinematics-server started here on a free loopback port. Exit status: the
# client's (0 when every check passed), or 1 when a step before it fails.
#   KIN_SERVER_BIN  server binary (default: $REPO/build/bin/kinematics-server)
#   KIN_GO_KEEP=1   keep the temporary build directory (printed) for inspection
# Generated code and binaries go to a temporary directory, never into the repository.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
server_bin=${KIN_SERVER_BIN:-$repo/build/bin/kinematics-server}
t0=$(date +%s)

# Debian 12: Go 1.19, grpc-go 1.33, protobuf-go 1.28 (APIv2) and both protoc plugins.
# golang-github-golang-protobuf-1-5-dev is named because golang-google-grpc-dev's first choice
# of dependency is ...-1-3-dev (the old github.com/golang/protobuf), see README.md.
timeout 900 bash "$repo/scripts/deps.sh" only golang-go golang-google-grpc-dev \
  golang-github-golang-protobuf-1-5-dev protoc-gen-go protoc-gen-go-grpc protobuf-compiler

[ -x "$server_bin" ] || { echo "run.sh: no server binary at $server_bin (set KIN_SERVER_BIN)" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/kin-go-example.XXXXXX")
# shellcheck source=scripts/server-lib.sh
source "$repo/scripts/server-lib.sh"
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() {
  kin_server_stop
  if [ "${KIN_GO_KEEP:-0}" = 1 ]; then echo "run.sh: kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

# GOPATH mode: module mode would try to download google.golang.org/grpc; in GOPATH mode the
# imports resolve from Debian's /usr/share/gocode, and the generated package lives in our own
# GOPATH entry at its go_package import path (kinematics/gen/go/kinematics/v1).
export GO111MODULE=off GOFLAGS='' GOPROXY=off
export GOPATH="$work/gopath:/usr/share/gocode"
# The build cache is kept between runs (Debian's grpc-go compiles once: ~1 min cold, seconds
# warm); without a HOME it goes to the temporary directory.
if [ -z "${GOCACHE:-}" ] && [ -z "${HOME:-}" ]; then export GOCACHE="$work/gocache"; fi
gen="$work/gopath/src"
mkdir -p "$gen"

# protoc-gen-go writes kinematics.pb.go, protoc-gen-go-grpc kinematics_grpc.pb.go, both at
# the go_package path under $gen. The health stubs are not generated: grpc-go ships them
# (google.golang.org/grpc/health/grpc_health_v1, the go_package of proto/grpc/health/v1).
timeout 60 protoc -I"$repo/proto" -I/usr/include \
  --go_out="$gen" --go-grpc_out="$gen" \
  "$repo/proto/kinematics/v1/kinematics.proto"
echo "run.sh: generated $(cd "$gen" && find . -name '*.go' | sort | tr '\n' ' ')"

t1=$(date +%s)
(cd "$here" && timeout 600 go build -o "$work/kinematics-example" .)
echo "run.sh: built the client in $(( $(date +%s) - t1 )) s"

kin_server_start "$server_bin" "$work" --preload_samples=false || exit 1
port=$KIN_SERVER_PORT

status=0
timeout 60 "$work/kinematics-example" --server="127.0.0.1:$port" || status=$?
[ "$status" -eq 0 ] || { echo "run.sh: client exit status $status; server log:" >&2; tail -20 "$work/server.log" >&2; }
echo "run.sh: go example finished with status $status in $(( $(date +%s) - t0 )) s"
exit "$status"
