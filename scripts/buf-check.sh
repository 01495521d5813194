#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# buf-check.sh — the .proto contract checked with buf (the @bufbuild/buf npm package, pinned in
# tools/buf/package-lock.json; it runs offline once installed):
#   1. `buf lint` with the rules and exceptions of buf.yaml (each exception says why);
#   2. `buf breaking` of proto/ against the newest release kept in releases/<version>/ (the API
#      only grows compatibly: no field, value or RPC removed, renumbered or retyped);
#   3. the check can fail: a copy of proto/ with one field renumbered must be refused.
# Installs Debian's nodejs and npm when missing (as scripts/node-test.sh does).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "buf-check: installing Debian's nodejs and npm"
  bash scripts/deps.sh only nodejs npm
fi
(cd tools/buf && timeout 600 npm ci --no-audit --no-fund --loglevel=error)
BUF=$REPO/tools/buf/node_modules/.bin/buf
echo "buf-check: buf $("$BUF" --version)"

timeout 120 "$BUF" lint
echo "buf-check: buf lint clean (rules: buf.yaml)"

latest=$(ls releases | sort -V | tail -1)
[ -n "$latest" ] || { echo "buf-check: no release in releases/" >&2; exit 1; }
timeout 120 "$BUF" breaking --against "releases/$latest"
echo "buf-check: proto/ is compatible with release $latest (releases/$latest)"

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cp -r proto "$TMP/proto"
# IkOptions.timeout_ms = 5 renumbered: a wire break buf must report.
sed -i 's/^  double timeout_ms = 5;/  double timeout_ms = 55;/' "$TMP/proto/kinematics/v1/kinematics.proto"
grep -q '^  double timeout_ms = 55;' "$TMP/proto/kinematics/v1/kinematics.proto" \
  || { echo "buf-check: the self-test's edit did not apply" >&2; exit 1; }
if timeout 120 "$BUF" breaking "$TMP/proto" --against "releases/$latest" >"$TMP/out" 2>&1; then
  echo "buf-check: FAIL: buf breaking accepted a renumbered field" >&2; exit 1
fi
grep -q 'timeout_ms' "$TMP/out" || { cat "$TMP/out"; echo "buf-check: FAIL: unexpected report" >&2; exit 1; }
echo "buf-check: a renumbered field is refused, as it must be"
