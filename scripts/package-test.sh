#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# package-test.sh — the project as others consume it, from the Release build in build/ (the CI's
# test step builds it):
#   1. `cmake --install build --prefix TMP` into a temporary prefix; the exported CMake files must
#      not name the source tree;
#   2. examples/consumer (an out-of-tree CMake project: find_package(kinematics), kinematics::kin
#      and kinematics::client) configured and built against it, and library_only.cc built again
#      with pkg-config (kinematics.pc) alone;
#   3. both run: library_only against the closed forms; consumer against the INSTALLED server
#      (TMP/bin/kinematics-server on a free loopback port);
#   4. the Debian packages built with CPack (kinematics-server, kinematics-cli, libkinematics-dev:
#      names, versions, the systemd unit, the copyright file); the unit checked by systemd-analyze;
#   5. (as root, with podman) the server and CLI packages installed with apt in a fresh
#      debian:bookworm-slim container, the server started exactly as the unit's ExecStart says,
#      health and GetServerInfo answered from inside; libkinematics-dev's dependencies resolved
#      by apt (simulated: a compiler toolchain download is not worth CI's minutes).
# Every wait is bounded; temporary files and the container are removed on exit.
# Env: BUILD_DIR (default build), KIN_PACKAGE_SKIP_CONTAINER=1 (skip step 5, e.g. without root).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
BUILD=${BUILD_DIR:-build}
say() { echo "package-test: $*"; }
fail() { echo "package-test: FAIL: $*" >&2; exit 1; }

[ -f "$BUILD/build.ninja" ] || fail "no build in $BUILD (run scripts/test.sh first)"
bash scripts/deps.sh serve
bash scripts/deps.sh only curl
ninja -C "$BUILD" kin_lib kin_client kinematics-server kinematics-cli >/dev/null
TMP=$(mktemp -d)
container=""
# shellcheck source=scripts/server-lib.sh
source scripts/server-lib.sh
cleanup() {
  kin_server_stop
  [ -n "$container" ] && podman rm -f "$container" >/dev/null 2>&1
  rm -rf "$TMP"
}
trap cleanup EXIT

# ---- 1. install into a prefix ----------------------------------------------------------------
PREFIX=$TMP/prefix
cmake --install "$BUILD" --prefix "$PREFIX" >/dev/null
for f in bin/kinematics-server bin/kinematics-cli include/kinematics/version.h \
         include/kinematics/client.h include/kinematics/forward_kinematics.h \
         include/kinematics/proto/kinematics/v1/kinematics.pb.h \
         share/kinematics/proto/kinematics/v1/kinematics.proto \
         lib/cmake/kinematics/kinematicsConfig.cmake lib/pkgconfig/kinematics.pc \
         lib/libkinematics.a lib/libkinematics_client.a lib/systemd/system/kinematics-server.service \
         share/kinematics/viewer/index.html share/kinematics/viewer/viewer.js; do
  [ -e "$PREFIX/$f" ] || fail "cmake --install left no $f"
done
if grep -l "$REPO" "$PREFIX"/lib/cmake/kinematics/*.cmake "$PREFIX/lib/pkgconfig/kinematics.pc"; then
  fail "the installed package files above name the source tree $REPO"
fi
grep -q "ExecStart=$PREFIX/bin/kinematics-server " "$PREFIX/lib/systemd/system/kinematics-server.service" \
  || fail "the installed unit does not start $PREFIX/bin/kinematics-server"
say "installed into a temporary prefix ($(du -sh "$PREFIX" | cut -f1))"

# ---- 2. the consumer, with CMake and with pkg-config -----------------------------------------
cmake -S examples/consumer -B "$TMP/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$PREFIX" >/dev/null
ninja -C "$TMP/consumer" >/dev/null
# shellcheck disable=SC2046  # pkg-config's flags are words
g++ -std=c++17 -O1 examples/consumer/library_only.cc -o "$TMP/library_only_pc" \
    $(PKG_CONFIG_PATH="$PREFIX/lib/pkgconfig" pkg-config --cflags --libs kinematics)
say "examples/consumer built against the prefix (CMake) and library_only.cc with pkg-config"

# ---- 3. run them -------------------------------------------------------------------------------
"$TMP/consumer/library_only"
"$TMP/library_only_pc"
kin_server_start "$PREFIX/bin/kinematics-server" "$TMP" --preload_samples=false \
  --http_listen=127.0.0.1:0 --http_port_file="$TMP/http_port" \
  || fail "the installed server did not start"
timeout 60 "$TMP/consumer/consumer" "127.0.0.1:$KIN_SERVER_PORT"
# --http_static_dir=auto: the installed server serves the installed viewer at /.
grep -q "the viewer at / (from $PREFIX/bin/../share/kinematics/viewer)" "$TMP/server.log" \
  || { cat "$TMP/server.log"; fail "the installed server does not serve the installed viewer"; }
cmp -s <(curl -sf --max-time 10 "http://127.0.0.1:$(cat "$TMP/http_port")/") \
  "$PREFIX/share/kinematics/viewer/index.html" || fail "GET / is not the installed viewer's index.html"
kin_server_stop
say "the installed server answers the consumer and serves the installed viewer at /"

# ---- 4. Debian packages ------------------------------------------------------------------------
DEBS=$REPO/$BUILD/packages
rm -rf "$DEBS"
(cd "$BUILD" && timeout 600 cpack -G DEB -B "$DEBS" >"$TMP/cpack.log" 2>&1) \
  || { tail -30 "$TMP/cpack.log"; fail "cpack failed"; }
version=$(sed -n 's/^#define KIN_VERSION_STRING "\(.*\)"/\1/p' "$BUILD/generated/kinematics/version.h")
arch=$(dpkg --print-architecture)
for p in kinematics-server kinematics-cli libkinematics-dev; do
  deb=$DEBS/${p}_${version}_${arch}.deb
  [ -f "$deb" ] || { ls "$DEBS"; fail "no $deb"; }
  [ "$(dpkg-deb -f "$deb" Package)" = "$p" ] || fail "$deb: wrong Package field"
  dpkg-deb -c "$deb" > "$TMP/$p.contents"
  grep -q "./usr/share/doc/$p/copyright" "$TMP/$p.contents" || fail "$deb has no copyright file"
  say "$(basename "$deb"): $(du -h "$deb" | cut -f1), Depends: $(dpkg-deb -f "$deb" Depends | cut -c1-120)"
done
server_deb=$DEBS/kinematics-server_${version}_${arch}.deb
grep -q "./usr/lib/systemd/system/kinematics-server.service" "$TMP/kinematics-server.contents" \
  || fail "the server package has no systemd unit"
dpkg-deb -x "$server_deb" "$TMP/root"
unit=$TMP/root/usr/lib/systemd/system/kinematics-server.service
grep -q '^ExecStart=/usr/bin/kinematics-server ' "$unit" || fail "the packaged unit does not start /usr/bin/kinematics-server"
for option in DynamicUser=yes ProtectSystem=strict ProtectHome=yes NoNewPrivileges=yes PrivateTmp=yes; do
  grep -qx "$option" "$unit" || fail "the unit lacks $option"
done
if command -v systemd-analyze >/dev/null; then
  # verify wants the unit's binary where ExecStart says: check a copy that points into the
  # extracted package.
  sed "s#/usr/bin/kinematics-server#$TMP/root/usr/bin/kinematics-server#" "$unit" \
    > "$TMP/kinematics-server.service"
  systemd-analyze verify "$TMP/kinematics-server.service" 2>&1 | tee "$TMP/verify.log"
  if grep -v "Failed to \(connect\|open\)\|proc-sys-fs\|No such file" "$TMP/verify.log" | grep -q .; then
    fail "systemd-analyze verify found problems in the unit"
  fi
  say "systemd-analyze verify: unit clean"
fi

# ---- 5. the .debs in a fresh bookworm container -----------------------------------------------
if [ "${KIN_PACKAGE_SKIP_CONTAINER:-0}" = 1 ]; then
  say "SKIPPED the container step (KIN_PACKAGE_SKIP_CONTAINER=1)"
  exit 0
fi
[ "$(id -u)" -eq 0 ] || fail "the container step runs as root (podman); KIN_PACKAGE_SKIP_CONTAINER=1 skips it"
timeout 900 bash "$REPO/../shared/tools/container-base-images.sh" >/dev/null
cport=$(( 50200 + RANDOM % 500 ))
exec_start=$(sed -n 's/^ExecStart=//p' "$unit" | sed "s#\${KIN_LISTEN}#127.0.0.1:$cport#; s#\$KIN_SERVER_ARGS##")
container=kin-deb-$$
podman run -d --name "$container" --network host --pull=never -v "$DEBS:/debs:ro" \
  docker.io/library/debian:bookworm-slim sleep 600 >/dev/null
in_container() { timeout 600 podman exec "$container" "$@"; }
c0=$(date +%s)
in_container sh -c "apt-get -o DPkg::Lock::Timeout=600 update -qq && \
  DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends \
  /debs/kinematics-server_${version}_${arch}.deb /debs/kinematics-cli_${version}_${arch}.deb >/tmp/apt.log 2>&1 \
  || { tail -20 /tmp/apt.log; exit 1; }"
say "apt installed kinematics-server and kinematics-cli in a fresh bookworm-slim in $(( $(date +%s) - c0 )) s"
in_container sh -c "apt-get install --simulate -qq /debs/libkinematics-dev_${version}_${arch}.deb >/tmp/sim.log 2>&1 \
  || { tail -20 /tmp/sim.log; exit 1; }"
say "apt resolves libkinematics-dev's dependencies"
in_container sh -c "test -f /usr/lib/systemd/system/kinematics-server.service && kinematics-server --version"
# The unit's command line (KIN_LISTEN on a free port, no extra args), in the background.
in_container sh -c "$exec_start >/tmp/server.log 2>&1 &"
healthy=0
for _ in $(seq 100); do
  if in_container kinematics-cli --server="127.0.0.1:$cport" --deadline_ms=1000 health >/dev/null 2>&1; then
    healthy=1; break
  fi
  sleep 0.2
done
[ "$healthy" = 1 ] || { in_container cat /tmp/server.log; fail "the packaged server did not become healthy"; }
reported=$(in_container kinematics-cli --server="127.0.0.1:$cport" info | sed -n 's/^ *"version": "\(.*\)",$/\1/p')
[ "$reported" = "$version" ] || fail "the packaged server reports version '$reported', not $version"
in_container kinematics-cli --server="127.0.0.1:$cport" fk --skeleton=/usr/share/kinematics/samples/two_link.urdf \
  --q='[0,0]' --output=table >/dev/null || fail "fk through the packaged CLI and server"
say "the packaged server (started as its unit says) is healthy in the container and reports $version"
