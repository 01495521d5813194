#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# examples/ruby/run.sh — generates the Ruby stubs with Debian 12's packages and runs the example
# client against a real kinematics-server started here on a free loopback port. Exit status:
# the client's (0 when every check passed), or 1 when a step before it fails.
#   KIN_SERVER_BIN    server binary (default: $REPO/build/bin/kinematics-server)
#   KIN_RUBY_KEEP=1   keep the temporary directory (printed) for inspection
# Generated code goes to a temporary directory, never into the repository.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
server_bin=${KIN_SERVER_BIN:-$repo/build/bin/kinematics-server}
t0=$(date +%s)

# Debian 12: Ruby 3.1, the grpc gem 1.51 (ruby-grpc, with the health stubs) and
# grpc_tools_ruby_protoc (ruby-grpc-tools, which runs Debian's protoc and grpc_ruby_plugin).
timeout 900 bash "$repo/scripts/deps.sh" only ruby ruby-grpc ruby-grpc-tools libprotobuf-dev

[ -x "$server_bin" ] || { echo "run.sh: no server binary at $server_bin (set KIN_SERVER_BIN)" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/kin-ruby-example.XXXXXX")
# shellcheck source=scripts/server-lib.sh
source "$repo/scripts/server-lib.sh"
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() {
  kin_server_stop
  if [ "${KIN_RUBY_KEEP:-0}" = 1 ]; then echo "run.sh: kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

# kinematics/v1/kinematics_pb.rb (messages) and kinematics_services_pb.rb (the stub) under
# $gen; -I/usr/include finds google/protobuf/wrappers.proto (libprotobuf-dev). The health stubs
# are not generated: the grpc gem ships grpc/health/v1/health_services_pb.
gen="$work/gen"
mkdir -p "$gen"
timeout 60 grpc_tools_ruby_protoc -I"$repo/proto" -I/usr/include \
  --ruby_out="$gen" --grpc_out="$gen" "$repo/proto/kinematics/v1/kinematics.proto"
echo "run.sh: generated $(cd "$gen" && find . -name '*.rb' | sort | tr '\n' ' ')"

kin_server_start "$server_bin" "$work" --preload_samples=false || exit 1
port=$KIN_SERVER_PORT

status=0
timeout 60 ruby -I"$gen" "$here/kinematics_example.rb" --server="127.0.0.1:$port" || status=$?
[ "$status" -eq 0 ] || { echo "run.sh: client exit status $status; server log:" >&2; tail -20 "$work/server.log" >&2; }
echo "run.sh: ruby example finished with status $status in $(( $(date +%s) - t0 )) s"
exit "$status"
