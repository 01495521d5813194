#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""urllib_client.py — the JSON-over-HTTP interface from Python's standard library only (urllib,
json, math): no grpcio, no protobuf, any python3 >= 3.7 (Debian's /usr/bin/python3 included).

    python3 examples/http/urllib_client.py [HOST:PORT | http://HOST:PORT]   (default: $KIN_HTTP)

The server's HTTP port must be on (--http_listen). Checks: /healthz; RegisterSkeleton of an
inline planar 2-link URDF (l1 = 0.8 m, l2 = 0.5 m) twice (same content-addressed id);
ForwardKinematics and ComputeJacobian against the closed form to 1e-9; SolveIk to a reachable
target, verified by the closed-form FK and by the server's FK of the answer; the error statuses
(unknown id -> 404 / NOT_FOUND naming the id, malformed JSON and an unknown field -> 400 /
INVALID_ARGUMENT, unknown method -> 501 / UNIMPLEMENTED, ?timeout=soon -> 400, a deadline too
short for the work -> 504 / DEADLINE_EXCEEDED); x-request-id echoed; /metrics counts the calls.
Exit status 0 when every check passed, 1 at the first mismatch (with what differed).
"""
import json
import math
import os
import sys
import urllib.error
import urllib.request

L1, L2 = 0.8, 0.5
URDF = f"""<robot name='http_2link'><link name='base'/><link name='link1'/><link name='link2'/>
<link name='tip'/>
<joint name='q1' type='continuous'><parent link='base'/><child link='link1'/><axis xyz='0 0 1'/></joint>
<joint name='q2' type='continuous'><parent link='link1'/><child link='link2'/>
  <origin xyz='{L1} 0 0'/><axis xyz='0 0 1'/></joint>
<joint name='t' type='fixed'><parent link='link2'/><child link='tip'/><origin xyz='{L2} 0 0'/></joint>
</robot>"""
FK_OK = ('grpc_server_handled_total{grpc_code="OK",grpc_method="ForwardKinematics",'
         'grpc_service="kinematics.v1.Kinematics",grpc_type="unary"}')


class Mismatch(Exception):
    pass


def check(condition, what):
    if not condition:
        raise Mismatch(what)


class HttpError(Exception):
    """A non-2xx answer: the HTTP status and the JSON body {code, message, status}."""

    def __init__(self, status, body):
        super().__init__(f"HTTP {status}: {body}")
        self.status, self.body = status, body


class Kinematics:
    """POST /v1/<Method> with a dict as the JSON request; the answer's dict, or HttpError."""

    def __init__(self, base, timeout_s=30):
        self.base, self.timeout_s = base.rstrip("/"), timeout_s
        self.last_headers = {}

    def call(self, method, request, query="", headers=None, raw=None):
        body = raw if raw is not None else json.dumps(request).encode()
        req = urllib.request.Request(
            f"{self.base}/v1/{method}{query}", data=body, method="POST",
            headers={"Content-Type": "application/json", **(headers or {})})
        try:
            with urllib.request.urlopen(req, timeout=self.timeout_s) as answer:
                self.last_headers = answer.headers
                return json.load(answer)
        except urllib.error.HTTPError as e:
            text = e.read().decode()
            try:
                body = json.loads(text)
            except ValueError:
                raise Mismatch(f"{method}: HTTP {e.code} with a body that is not JSON: {text!r}")
            raise HttpError(e.code, body) from None

    def get(self, path):
        with urllib.request.urlopen(f"{self.base}{path}", timeout=self.timeout_s) as answer:
            return answer.status, answer.read().decode()


def expect_error(fn, status, code, what):
    """Runs fn(), which must fail with HTTP `status` and {"code": code, "message": str}."""
    try:
        answer = fn()
    except HttpError as e:
        check(e.status == status and e.body.get("code") == code
              and isinstance(e.body.get("message"), str),
              f"{what}: HTTP {e.status} {e.body}, want HTTP {status} with code {code}")
        return e.body
    raise Mismatch(f"{what}: succeeded ({answer}), want HTTP {status}")


def tip(q1, q2):
    """Closed-form position of the tip."""
    return (L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L1 * math.sin(q1) + L2 * math.sin(q1 + q2))


def max_diff(got, want):
    check(len(got) == len(want), f"{len(got)} values, want {len(want)}")
    return max(abs(g - w) for g, w in zip(got, want))


def run(base):
    kin = Kinematics(base)
    status, text = kin.get("/healthz")
    check(status == 200 and text.startswith("SERVING"), f"/healthz: {status} {text!r}")
    print("urllib_client: ok: GET /healthz: 200 SERVING")

    reg = kin.call("RegisterSkeleton", {"source": {"urdf": URDF}})
    sid = reg["info"]["skeleton_id"]
    check(len(sid) == 64 and all(c in "0123456789abcdef" for c in sid),
          f"RegisterSkeleton: skeleton_id {sid!r} is not 64 hex digits")
    check(reg["info"]["nq"] == 2 and reg["info"]["joint_names"] == ["q1", "q2"],
          f"RegisterSkeleton: want nq 2, joints q1 q2: {reg}")
    again = kin.call("RegisterSkeleton", {"source": {"urdf": URDF}})
    check(again["already_registered"] and again["info"]["skeleton_id"] == sid,
          f"RegisterSkeleton again: want already_registered and the same id: {again}")
    print(f"urllib_client: ok: RegisterSkeleton: id {sid[:12]}..., nq 2; again: same id")

    def fk_count():
        _, metrics = kin.get("/metrics")
        values = [float(line.split()[-1]) for line in metrics.splitlines()
                  if line.startswith(FK_OK + " ")]
        return values[0] if values else 0.0

    q1, q2 = 0.4, 0.9
    before = fk_count()
    fk = kin.call("ForwardKinematics",
                  {"skeleton_id": sid, "configurations": [q1, q2], "frames": ["tip"]},
                  headers={"x-request-id": "urllib-example-fk"})
    x, y = tip(q1, q2)
    half = (q1 + q2) / 2
    want = [x, y, 0.0, math.cos(half), 0.0, 0.0, math.sin(half)]  # x y z qw qx qy qz
    check(fk["pose_size"] == 7, f"ForwardKinematics: pose_size {fk['pose_size']}, want 7")
    d = max_diff(fk["poses"], want)
    check(d <= 1e-9, f"ForwardKinematics: tip pose {fk['poses']} differs from {want} by {d:g}")
    check(kin.last_headers.get("x-request-id") == "urllib-example-fk",
          "ForwardKinematics: x-request-id not echoed")
    after = fk_count()
    check(after >= before + 1, f"/metrics: ForwardKinematics OK count {before} -> {after}")
    print(f"urllib_client: ok: ForwardKinematics: tip = closed form (max diff {d:.1e}); "
          f"x-request-id echoed; /metrics {before:g} -> {after:g}")

    # lowerCamel names are accepted as well as the .proto names; answers use the .proto names.
    jac = kin.call("ComputeJacobian", {"skeletonId": sid, "configuration": [q1, q2], "frame": "tip"})
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    want = [-L1 * s1 - L2 * s12, -L2 * s12,  # vx
            L1 * c1 + L2 * c12, L2 * c12,    # vy
            0, 0, 0, 0, 0, 0,                # vz, wx, wy
            1, 1]                            # wz
    check(jac["rows"] == 6 and jac["cols"] == 2, f"ComputeJacobian: {jac['rows']} x {jac['cols']}")
    d = max_diff(jac["jacobian"], want)
    check(d <= 1e-9, f"ComputeJacobian: {jac['jacobian']} differs from {want} by {d:g}")
    print(f"urllib_client: ok: ComputeJacobian: 6 x 2 = closed form (max diff {d:.1e})")

    target = (0.9, 0.4)
    ik = kin.call("SolveIk", {
        "skeleton_id": sid,
        "options": {"position_tolerance": 1e-12, "random_seed": "7"},  # uint64: a JSON string
        "problems": [{"seed": [0.2, 0.8],
                      "targets": [{"frame": "tip",
                                   "position": {"x": target[0], "y": target[1], "z": 0}}]}]})
    result = ik["results"][0]
    check(result["converged"] and result["stop_reason"] == "STOP_REASON_CONVERGED",
          f"SolveIk: not converged: {result}")
    q = result["configuration"]
    d = max_diff(tip(*q), target)
    check(d <= 1e-9, f"SolveIk: closed-form FK of {q} misses {target} by {d:g}")
    fk = kin.call("ForwardKinematics", {"skeleton_id": sid, "configurations": q, "frames": ["tip"]})
    d_server = max_diff(fk["poses"][:2], target)
    check(d_server <= 1e-9, f"SolveIk: the server's FK of {q} misses {target} by {d_server:g}")
    print(f"urllib_client: ok: SolveIk: q = {q}; closed-form and server FK reach {target} "
          f"(max diff {max(d, d_server):.1e})")

    unknown = "deadbeef" * 8
    body = expect_error(lambda: kin.call("ForwardKinematics",
                                         {"skeleton_id": unknown, "configurations": [0, 0]}),
                        404, 5, "unknown skeleton id")
    check(body.get("status") == "NOT_FOUND" and unknown in body["message"],
          f"unknown skeleton id: the message does not name the id: {body}")
    print("urllib_client: ok: unknown skeleton id: 404, code 5 NOT_FOUND, message names the id")

    expect_error(lambda: kin.call("ForwardKinematics", None, raw=b'{"skeleton_id": '),
                 400, 3, "malformed JSON")
    body = expect_error(lambda: kin.call("ForwardKinematics",
                                         {"skeleton_id": sid, "configurationz": [0, 0]}),
                        400, 3, "unknown field")
    check("configurationz" in body["message"], f"unknown field: not named: {body}")
    print("urllib_client: ok: malformed JSON, unknown field: 400, code 3 INVALID_ARGUMENT")

    expect_error(lambda: kin.call("Teleport", {}), 501, 12, "unknown method")
    print("urllib_client: ok: unknown method: 501, code 12 UNIMPLEMENTED")

    body = expect_error(lambda: kin.call("GetServerInfo", {}, query="?timeout=soon"),
                        400, 3, "?timeout=soon")
    check("timeout='soon'" in body["message"], f"?timeout=soon: not named: {body}")
    # A deadline shorter than the work: 200 problems with an orientation a planar arm cannot
    # reach (each ends STALLED after its restarts, ~5 ms) under ?timeout=50ms.
    problem = {"targets": [{"frame": "tip", "position": {"x": 0.9, "y": 0.4},
                            "orientation": {"w": math.sqrt(0.5), "x": math.sqrt(0.5)}}]}
    expect_error(lambda: kin.call("SolveIk", {"skeleton_id": sid, "options": {"timeout_ms": 5000},
                                              "problems": [problem] * 200},
                                  query="?timeout=50ms"),
                 504, 4, "?timeout=50ms on a long batch")
    print("urllib_client: ok: ?timeout=soon: 400; ?timeout=50ms on a ~1 s batch: 504, code 4")


def main():
    addr = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("KIN_HTTP", "")
    if not addr:
        print("urllib_client: give the server's HTTP address (HOST:PORT) or set KIN_HTTP",
              file=sys.stderr)
        return 2
    base = addr if addr.startswith(("http://", "https://")) else f"http://{addr}"
    try:
        run(base)
    except (Mismatch, HttpError) as e:
        print(f"urllib_client: FAIL: {e}", file=sys.stderr)
        return 1
    except (KeyError, IndexError, TypeError, ValueError) as e:
        print(f"urllib_client: FAIL: an answer is not shaped as the API says ({e!r})",
              file=sys.stderr)
        return 1
    except (urllib.error.URLError, OSError) as e:
        print(f"urllib_client: FAIL: no answer from {base}: {e}", file=sys.stderr)
        return 1
    print(f"urllib_client: PASS (all checks against {base})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
