#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# run.sh — the Java client example (examples/java/src/KinematicsExample.java) against the real
# kinematics-server, with Debian 12's grpc-java and protobuf-java: no Maven, no Gradle.
#   1. installs what is missing (scripts/deps.sh only ...): JDK 17, protoc, the grpc-java
#      protoc plugin and the jars;
#   2. generates the Java code of kinematics.proto and health.proto (protoc --java_out and
#      --grpc-java_out), compiles it and the example with javac (skipped when nothing changed);
#   3. starts kinematics-server on a free loopback port (--port_file), runs the client, stops the
#      server and exits with the client's status (0: every check passed).
# Env: KIN_SERVER_BIN  (default $REPO/build/bin/kinematics-server)
#      KIN_JAVA_BUILD  (default $REPO/build/java-example: generated code and classes)
#      KIN_JAVA_SKIP_DEPS=1 to skip the package step.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
SERVER_BIN=${KIN_SERVER_BIN:-$REPO/build/bin/kinematics-server}
OUT=${KIN_JAVA_BUILD:-$REPO/build/java-example}
t0=$(date +%s)

# Debian 12 packages. libgrpc-java depends only on libopencensus-java: netty, perfmark, guava
# and protobuf-java must be named. geronimo-annotation carries javax.annotation.Generated, which
# the generated *Grpc.java files use and JDK 11+ no longer ships. libprotobuf-dev carries
# google/protobuf/wrappers.proto (kinematics.proto imports it): protobuf-compiler alone has no
# well-known .proto files, and Debian's protobuf.jar has none either.
PKGS=(openjdk-17-jdk-headless protobuf-compiler libprotobuf-dev protobuf-compiler-grpc-java-plugin
      libgrpc-java libprotobuf-java libguava-java libnetty-java libperfmark-java
      libgeronimo-annotation-1.3-spec-java)
if [ "${KIN_JAVA_SKIP_DEPS:-0}" != 1 ]; then
  timeout 900 bash "$REPO/scripts/deps.sh" only "${PKGS[@]}"
fi

if [ ! -x "$SERVER_BIN" ]; then
  echo "java-example: no server binary at $SERVER_BIN (build it, or set KIN_SERVER_BIN)" >&2
  exit 2
fi

J=/usr/share/java
# Compile time: the API jars and the annotation jar.
COMPILE_JARS=(grpc-api grpc-stub grpc-protobuf grpc-protobuf-lite protobuf guava
              geronimo-annotation-1.3-spec)
# Run time: gRPC core and the Netty transport as INDIVIDUAL netty jars (netty-all.jar is an
# empty aggregator with no Class-Path), perfmark-api (grpc-core calls it on every call).
RUN_JARS=(grpc-api grpc-context grpc-core grpc-stub grpc-protobuf grpc-protobuf-lite grpc-netty
          protobuf guava perfmark-api netty-common netty-buffer netty-transport netty-resolver
          netty-codec netty-codec-http netty-codec-http2 netty-handler)
classpath() {
  local cp="" j
  for j in "$@"; do
    [ -f "$J/$j.jar" ] || { echo "java-example: missing $J/$j.jar" >&2; exit 2; }
    cp+="${cp:+:}$J/$j.jar"
  done
  echo "$cp"
}
CP_COMPILE=$(classpath "${COMPILE_JARS[@]}")
CP_RUN=$(classpath "${RUN_JARS[@]}")

# Generate and compile, unless the inputs (protos, source, this script, plugin, jars, javac) are
# those of last time.
PROTOS=(kinematics/v1/kinematics.proto grpc/health/v1/health.proto)
stamp=$(cd "$REPO/proto" && cat "${PROTOS[@]}" "$HERE/src/KinematicsExample.java" "$HERE/run.sh" \
          /usr/bin/grpc_java_plugin | sha256sum | cut -c1-64)
stamp="$stamp $(readlink -f $J/grpc-api.jar $J/protobuf.jar | tr '\n' ' ')$(javac -version 2>&1)"
if [ -f "$OUT/stamp" ] && [ "$(cat "$OUT/stamp")" = "$stamp" ] && [ -d "$OUT/classes" ]; then
  echo "java-example: generated code and classes up to date ($OUT)"
else
  rm -rf "$OUT/gen" "$OUT/classes" "$OUT/stamp"
  mkdir -p "$OUT/gen" "$OUT/classes"
  t1=$(date +%s)
  (cd "$REPO/proto" && timeout 60 protoc -I. -I/usr/include --java_out="$OUT/gen" \
     --plugin=protoc-gen-grpc-java=/usr/bin/grpc_java_plugin --grpc-java_out="$OUT/gen" \
     "${PROTOS[@]}")
  find "$OUT/gen" -name '*.java' > "$OUT/sources.txt"
  echo "$HERE/src/KinematicsExample.java" >> "$OUT/sources.txt"
  # -J-XX:TieredStopAtLevel=1: javac is short-lived, C1 only starts it faster.
  timeout 300 javac -J-XX:TieredStopAtLevel=1 -nowarn -encoding UTF-8 -d "$OUT/classes" \
    -cp "$CP_COMPILE" @"$OUT/sources.txt"
  echo "$stamp" > "$OUT/stamp"
  echo "java-example: generated and compiled $(wc -l < "$OUT/sources.txt") files in $(( $(date +%s) - t1 )) s"
fi

# The server, on a free loopback port.
RUN_DIR=$(mktemp -d)
# shellcheck source=scripts/server-lib.sh
source "$REPO/scripts/server-lib.sh"
# shellcheck disable=SC2317  # called by the trap
cleanup() {
  kin_server_stop
  rm -rf "$RUN_DIR"
}
trap cleanup EXIT
kin_server_start "$SERVER_BIN" "$RUN_DIR" --grace_period_ms=1000 || exit 1
PORT=$KIN_SERVER_PORT
SERVER_PID=$KIN_SERVER_PID
echo "java-example: server pid $SERVER_PID on 127.0.0.1:$PORT; java $(java -version 2>&1 | head -1)"

rc=0
timeout 120 java -XX:TieredStopAtLevel=1 -cp "$OUT/classes:$CP_RUN" KinematicsExample \
  "127.0.0.1:$PORT" "$REPO/samples/planar_2link.urdf" || rc=$?
if [ "$rc" -ne 0 ]; then
  echo "java-example: client exit status $rc; server log:" >&2
  tail -n 20 "$RUN_DIR/server.log" >&2
fi
echo "java-example: total $(( $(date +%s) - t0 )) s"
exit "$rc"
