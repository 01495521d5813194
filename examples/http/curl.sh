#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# examples/http/curl.sh — the JSON-over-HTTP interface from the shell: curl for the calls, jq
# (Debian's jq 1.6) for building the requests and checking the answers.
#   bash examples/http/curl.sh [HOST:PORT | http://HOST:PORT]     (default: $KIN_HTTP)
# The server's HTTP port must be on (--http_listen). Checks: /healthz; RegisterSkeleton of an
# inline planar 2-link URDF (l1 = 0.8 m, l2 = 0.5 m) twice (same content-addressed id);
# ForwardKinematics and ComputeJacobian against the closed form to 1e-9; SolveIk to a reachable
# target, verified by the closed-form FK of the answer; the error statuses (unknown id -> 404 /
# NOT_FOUND naming the id, malformed JSON and an unknown field -> 400 / INVALID_ARGUMENT,
# unknown method and the IkSession stream -> 501 / UNIMPLEMENTED, a timeout that does not parse
# -> 400, a deadline too short for the work -> 504 / DEADLINE_EXCEEDED); x-request-id echoed;
# /metrics counts the HTTP calls. Exit status 0 when every check passed, 1 at the first mismatch.
set -euo pipefail
addr=${1:-${KIN_HTTP:-}}
[ -n "$addr" ] || { echo "curl.sh: give the server's HTTP address (HOST:PORT) or set KIN_HTTP" >&2; exit 2; }
case "$addr" in http://* | https://*) base=$addr ;; *) base="http://$addr" ;; esac
for tool in curl jq; do
  command -v "$tool" >/dev/null || { echo "curl.sh: $tool is not installed (apt install $tool)" >&2; exit 2; }
done
work=$(mktemp -d "${TMPDIR:-/tmp}/kin-http-curl.XXXXXX")
trap 'rm -rf "$work"' EXIT

fail() { echo "curl.sh: FAIL: $*" >&2; exit 1; }
ok() { echo "curl.sh: ok: $*"; }

# post METHOD [CURL ARGS...] < JSON — POST /v1/METHOD; the answer's body in $work/body, its
# headers in $work/headers; prints the HTTP status. Content-Type: application/json matters:
# without it curl sends a form type, whose bodies cpp-httplib caps at 8 KiB.
post() {
  local method=$1
  shift
  curl -sS --max-time 30 -o "$work/body" -D "$work/headers" -w '%{http_code}' \
    -H 'Content-Type: application/json' --data-binary @- "$@" "$base/v1/$method" ||
    fail "no answer from POST $base/v1/$method"  # exits the $(...); set -e ends the script
}
# expect_error STATUS CODE WHAT — the last answer is HTTP STATUS with the JSON {"code": CODE, ...}.
expect_error() {
  [ "$got" = "$1" ] || fail "$3: HTTP $got, want $1: $(cat "$work/body")"
  jq -e --argjson c "$2" '.code == $c and (.message | type) == "string"' "$work/body" >/dev/null ||
    fail "$3: body is not {\"code\": $2, \"message\": ...}: $(cat "$work/body")"
}

# Health.
got=$(curl -sS --max-time 10 -o "$work/body" -w '%{http_code}' "$base/healthz") || fail "no answer from $base/healthz"
if [ "$got" != 200 ] || ! grep -q '^SERVING' "$work/body"; then fail "/healthz: HTTP $got $(cat "$work/body")"; fi
ok "GET /healthz: 200 SERVING"

# RegisterSkeleton: the URDF text as a JSON string (jq --arg escapes it).
l1=0.8 l2=0.5
urdf="<robot name='http_2link'><link name='base'/><link name='link1'/><link name='link2'/><link name='tip'/>
<joint name='q1' type='continuous'><parent link='base'/><child link='link1'/><axis xyz='0 0 1'/></joint>
<joint name='q2' type='continuous'><parent link='link1'/><child link='link2'/><origin xyz='$l1 0 0'/><axis xyz='0 0 1'/></joint>
<joint name='t' type='fixed'><parent link='link2'/><child link='tip'/><origin xyz='$l2 0 0'/></joint></robot>"
jq -n --arg urdf "$urdf" '{source: {urdf: $urdf}}' >"$work/register.json"
got=$(post RegisterSkeleton <"$work/register.json")
[ "$got" = 200 ] || fail "RegisterSkeleton: HTTP $got $(cat "$work/body")"
id=$(jq -r '.info.skeleton_id' "$work/body")
[[ "$id" =~ ^[0-9a-f]{64}$ ]] || fail "RegisterSkeleton: skeleton_id '$id' is not 64 hex digits"
jq -e '.info.nq == 2 and .info.joint_names == ["q1", "q2"]' "$work/body" >/dev/null ||
  fail "RegisterSkeleton: want nq 2, joints q1 q2: $(cat "$work/body")"
got=$(post RegisterSkeleton <"$work/register.json")
jq -e --arg id "$id" '.already_registered == true and .info.skeleton_id == $id' "$work/body" >/dev/null ||
  fail "RegisterSkeleton again: want already_registered and the same id: $(cat "$work/body")"
ok "RegisterSkeleton: id ${id:0:12}..., nq 2; again: already_registered, same id"

# ForwardKinematics of the tip at q, layout x y z qw qx qy qz, against the closed form.
q1=0.4 q2=0.9
metric='grpc_server_handled_total{grpc_code="OK",grpc_method="ForwardKinematics",grpc_service="kinematics.v1.Kinematics",grpc_type="unary"}'
fk_count() { curl -sS --max-time 10 "$base/metrics" | awk -v m="$metric" '$1 == m { v = $2 } END { print v + 0 }'; }
before=$(fk_count)
got=$(jq -n --arg id "$id" --argjson q1 $q1 --argjson q2 $q2 \
        '{skeleton_id: $id, configurations: [$q1, $q2], frames: ["tip"]}' |
      post ForwardKinematics -H 'x-request-id: curl-example-fk')
[ "$got" = 200 ] || fail "ForwardKinematics: HTTP $got $(cat "$work/body")"
jq -e --argjson l1 $l1 --argjson l2 $l2 --argjson q1 $q1 --argjson q2 $q2 '
  [$l1 * ($q1 | cos) + $l2 * ($q1 + $q2 | cos), $l1 * ($q1 | sin) + $l2 * ($q1 + $q2 | sin), 0,
   (($q1 + $q2) / 2 | cos), 0, 0, (($q1 + $q2) / 2 | sin)] as $want
  | .pose_size == 7 and (.poses | length) == 7
    and ([range(7) as $i | (.poses[$i] - $want[$i]) | fabs] | max) <= 1e-9' "$work/body" >/dev/null ||
  fail "ForwardKinematics: tip pose differs from the closed form by more than 1e-9: $(cat "$work/body")"
grep -qi '^x-request-id: curl-example-fk' "$work/headers" || fail "ForwardKinematics: x-request-id not echoed"
after=$(fk_count)
[ "$after" -ge $((before + 1)) ] || fail "/metrics: ForwardKinematics OK count $before -> $after, want +1"
ok "ForwardKinematics: tip = closed form to 1e-9; x-request-id echoed; /metrics counted it ($before -> $after)"

# ComputeJacobian of the tip (6 x 2, row-major), with the lowerCamel field names this time
# (the server accepts both spellings; it answers with the .proto names).
got=$(jq -n --arg id "$id" --argjson q1 $q1 --argjson q2 $q2 \
        '{skeletonId: $id, configuration: [$q1, $q2], frame: "tip"}' | post ComputeJacobian)
[ "$got" = 200 ] || fail "ComputeJacobian: HTTP $got $(cat "$work/body")"
jq -e --argjson l1 $l1 --argjson l2 $l2 --argjson q1 $q1 --argjson q2 $q2 '
  ($q1 | sin) as $s1 | ($q1 | cos) as $c1 | ($q1 + $q2 | sin) as $s12 | ($q1 + $q2 | cos) as $c12
  | [-$l1 * $s1 - $l2 * $s12, -$l2 * $s12, $l1 * $c1 + $l2 * $c12, $l2 * $c12, 0, 0, 0, 0, 0, 0, 1, 1] as $want
  | .rows == 6 and .cols == 2 and (.jacobian | length) == 12
    and ([range(12) as $i | (.jacobian[$i] - $want[$i]) | fabs] | max) <= 1e-9' "$work/body" >/dev/null ||
  fail "ComputeJacobian: differs from the closed form by more than 1e-9: $(cat "$work/body")"
ok "ComputeJacobian: 6 x 2 = closed form to 1e-9 (request in lowerCamel names)"

# SolveIk to a reachable target; random_seed is a uint64: a JSON string (numbers are accepted too).
tx=0.9 ty=0.4
got=$(jq -n --arg id "$id" --argjson tx $tx --argjson ty $ty '{skeleton_id: $id,
        options: {position_tolerance: 1e-12, random_seed: "7"},
        problems: [{seed: [0.2, 0.8], targets: [{frame: "tip", position: {x: $tx, y: $ty, z: 0}}]}]}' |
      post SolveIk)
[ "$got" = 200 ] || fail "SolveIk: HTTP $got $(cat "$work/body")"
jq -e --argjson l1 $l1 --argjson l2 $l2 --argjson tx $tx --argjson ty $ty '
  .results[0] as $r | $r.configuration as [$a, $b]
  | $r.converged == true and $r.stop_reason == "STOP_REASON_CONVERGED" and ($r.configuration | length) == 2
    and (($l1 * ($a | cos) + $l2 * ($a + $b | cos) - $tx) | fabs) <= 1e-9
    and (($l1 * ($a | sin) + $l2 * ($a + $b | sin) - $ty) | fabs) <= 1e-9' "$work/body" >/dev/null ||
  fail "SolveIk: not converged, or the closed-form FK of the answer misses ($tx, $ty) by more than 1e-9: $(cat "$work/body")"
ok "SolveIk: converged to q = $(jq -c '.results[0].configuration' "$work/body"), closed-form FK reaches ($tx, $ty) to 1e-9"

# Errors: the gRPC code's HTTP status, the body {"code", "message", "status"}.
unknown=$(printf 'deadbeef%.0s' 1 2 3 4 5 6 7 8)
got=$(jq -n --arg id "$unknown" '{skeleton_id: $id, configurations: [0, 0]}' | post ForwardKinematics)
expect_error 404 5 "unknown skeleton id"
jq -e --arg id "$unknown" '.status == "NOT_FOUND" and (.message | contains($id))' "$work/body" >/dev/null ||
  fail "unknown skeleton id: the message does not name the id: $(cat "$work/body")"
ok "unknown skeleton id: 404, code 5 NOT_FOUND, message names the id"

got=$(printf '{"skeleton_id": ' | post ForwardKinematics)
expect_error 400 3 "malformed JSON"
ok "malformed JSON: 400, code 3 INVALID_ARGUMENT"

got=$(jq -n --arg id "$id" '{skeleton_id: $id, configurationz: [0, 0]}' | post ForwardKinematics)
expect_error 400 3 "unknown field"
jq -e '.message | contains("configurationz")' "$work/body" >/dev/null ||
  fail "unknown field: the message does not name it: $(cat "$work/body")"
ok "unknown field: 400, code 3, message names the field"

got=$(echo '{}' | post Teleport)
expect_error 501 12 "unknown method"
got=$(echo '{}' | post IkSession)
expect_error 501 12 "IkSession (a stream) over HTTP"
ok "unknown method and IkSession: 501, code 12 UNIMPLEMENTED"

got=$(echo '{}' | post 'GetServerInfo?timeout=soon')
expect_error 400 3 "timeout=soon"
ok "?timeout=soon: 400, code 3"

# A deadline shorter than the work: 200 problems whose orientation a planar arm cannot reach
# (each solve ends STALLED after its restarts, ~5 ms) under a 50 ms deadline.
got=$(jq -n --arg id "$id" '{skeleton_id: $id, options: {timeout_ms: 5000},
        problems: [range(200) | {targets: [{frame: "tip", position: {x: 0.9, y: 0.4},
                   orientation: {w: 0.7071067811865476, x: 0.7071067811865476}}]}]}' |
      post SolveIk -H 'grpc-timeout: 50m')
expect_error 504 4 "grpc-timeout: 50m on a long batch"
ok "grpc-timeout: 50m on a ~1 s batch: 504, code 4 DEADLINE_EXCEEDED"

echo "curl.sh: PASS (all checks against $base)"
