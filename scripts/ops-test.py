# SPDX-License-Identifier: Apache-2.0
# File: scripts/ops-test.py
#
# The checks of scripts/ops-test.sh (which starts the processes and runs this with the venv's
# Python, kinematics_client installed): three kinematics-server replicas behind nginx
# (grpc_pass), the Python client calling through nginx with a retry policy, each replica's
# /metrics read directly, and a real Prometheus scraping the three, queried over its HTTP API.
#   usage: ops-test.py CONFIG.json
#   CONFIG: {"nginx": "127.0.0.1:P", "prometheus": "http://127.0.0.1:Q", "urdf": PATH,
#            "l1": m, "l2": m, "access_log": PATH, "fail_timeout_s": nginx's fail_timeout,
#            "replicas": [{"name", "grpc": "host:port", "http": "host:port", "pid"}, ...]}
# Checks, each an exact assertion (the first that fails ends the run with its message):
#   c. re-registration: a skeleton no replica knows, registered once through nginx; FK calls
#      through nginx all succeed and equal the closed form of the planar 2-link arm, although
#      calls land on replicas that never saw it: their NOT_FOUND answers in /metrics equal the
#      client's retries, at most one per replica that lacked it (the retry and the next 16
#      calls carry the skeleton inline, so every replica learns it whichever answers), no
#      RegisterSkeleton besides the first, and afterwards all three hold it (GetSkeleton OK on
#      each, directly).
#   b. content addressing: registering the same URDF directly on each replica, and again
#      through nginx, returns the same id.
#   a. spread: FK calls through nginx are answered by every replica (handled_total OK > 0 on
#      each, the per-replica counts sum to the calls made).
#   p. Prometheus: `up` 1 for the three, the sum of handled_total for ForwardKinematics equals
#      the replicas' own /metrics sum and is >= the FK calls made, p99 finite.
#   d. failover: SIGKILL of one replica while 3 threads run FK calls through nginx: 0 failures,
#      the calls started after the kill all answered by the two others (the call cut by the
#      kill gets HTTP 502 from nginx, i.e. UNAVAILABLE, and is retried by the client's policy);
#      after the dead replica's fail_timeout, nginx tries it again and passes the refused calls
#      on itself (its access log shows "upstream=dead, live"), 0 failures; Prometheus then has
#      up 0 for the dead one, 1 for the others, and the survivors' sum equals their /metrics.
# Bounded everywhere: per-call deadlines, fixed numbers of calls, polls with a time limit.

import json
import math
import os
import re
import signal
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

import grpc
import numpy as np

import kinematics_client as kc

FK = "ForwardKinematics"
REGISTER = "RegisterSkeleton"
SERVICE = "kinematics.v1.Kinematics"
# Every unary RPC of kinematics.v1 is idempotent (content-addressed registration, pure
# functions otherwise): retried on UNAVAILABLE (the replica died with the call in flight, nginx
# answered 502) and CANCELLED (a replica shutting down cancels calls not yet matched to a
# handler, see docs/deploy.md). IkSession, a stateful stream, is left out of the policy.
UNARY_METHODS = [REGISTER, "GetSkeleton", FK, "ComputeJacobian", "SolveIk", "DescribeChain",
                 "Interpolate", "ComputeCartesianPath", "PlayMotion", "EditMotion",
                 "DetectContacts", "SolveMotion", "RetargetMotion", "ExportBvh", "GetServerInfo"]
SERVICE_CONFIG = {
    "methodConfig": [{
        "name": [{"service": SERVICE, "method": m} for m in UNARY_METHODS]
                + [{"service": "grpc.health.v1.Health", "method": "Check"}],
        "retryPolicy": {
            "maxAttempts": 5,
            "initialBackoff": "0.02s",
            "maxBackoff": "0.5s",
            "backoffMultiplier": 2,
            "retryableStatusCodes": ["UNAVAILABLE", "CANCELLED"],
        },
    }]
}
CALL_TIMEOUT_S = 5.0
N_REREGISTER = 60   # c: FK calls right after the single registration through nginx
N_SPREAD = 90       # a: FK calls once every replica has the skeleton
N_FAILOVER = 300    # d: FK calls by 3 threads, the kill after a third of them
KILL_AFTER = 100
POLL_S = 45.0       # Prometheus polls

CFG = json.load(open(sys.argv[1]))
REPLICAS = CFG["replicas"]
L1, L2 = CFG["l1"], CFG["l2"]
rng = np.random.default_rng(20261217)


def fail(msg):
    print("ops-test: FAIL: " + msg, file=sys.stderr, flush=True)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def log(msg):
    print("ops-test: " + msg, flush=True)


# -- a replica's /metrics, read directly ------------------------------------------------------

LINE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})?\s+(\S+)$')
LABEL = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"')


def handled(http_addr):
    """{(method, code): count} of grpc_server_handled_total on one replica."""
    with urllib.request.urlopen("http://%s/metrics" % http_addr, timeout=5) as r:
        text = r.read().decode()
    out = {}
    for line in text.splitlines():
        m = LINE.match(line)
        if not m or m.group(1) != "grpc_server_handled_total":
            continue
        labels = dict(LABEL.findall(m.group(2) or ""))
        key = (labels.get("grpc_method", ""), labels.get("grpc_code", ""))
        out[key] = out.get(key, 0) + float(m.group(3))
    return out


def snapshot(replicas):
    return {r["name"]: handled(r["http"]) for r in replicas}


def delta(after, before, name, method, code):
    return int(after[name].get((method, code), 0) - before[name].get((method, code), 0))


def fk_total(snap, names):
    """All ForwardKinematics calls (every code) handled by the named replicas."""
    return int(sum(v for n in names for (m, _), v in snap[n].items() if m == FK))


# -- the closed form ----------------------------------------------------------------------------

def tip(q):
    return np.array([L1 * math.cos(q[0]) + L2 * math.cos(q[0] + q[1]),
                     L1 * math.sin(q[0]) + L2 * math.sin(q[0] + q[1]), 0.0])


def fk_checked(client, arm, q):
    got = client.forward_kinematics(arm, q, frames=["tip"]).position("tip")
    err = float(np.max(np.abs(got - tip(q))))
    if err > 1e-9:
        raise AssertionError("FK tip %s for q=%s, closed form %s (error %.3g)"
                             % (got.tolist(), q.tolist(), tip(q).tolist(), err))


def new_client(address):
    return kc.Client(address, timeout=CALL_TIMEOUT_S,
                     options=[("grpc.service_config", json.dumps(SERVICE_CONFIG)),
                              ("grpc.enable_retries", 1)])


# -- Prometheus' HTTP API ------------------------------------------------------------------

def prom_query(expr):
    url = CFG["prometheus"] + "/api/v1/query?" + urllib.parse.urlencode({"query": expr})
    with urllib.request.urlopen(url, timeout=5) as r:
        body = json.load(r)
    if body.get("status") != "success":
        raise RuntimeError("Prometheus query %s: %s" % (expr, body))
    return [(s["metric"], float(s["value"][1])) for s in body["data"]["result"]]


def prom_poll(what, predicate):
    """Polls until predicate() returns (True, detail); bounded by POLL_S."""
    deadline = time.monotonic() + POLL_S
    detail = None
    while time.monotonic() < deadline:
        try:
            ok, detail = predicate()
        except (urllib.error.URLError, RuntimeError, KeyError, ValueError) as e:
            ok, detail = False, repr(e)
        if ok:
            return detail
        time.sleep(0.5)
    fail("Prometheus: %s not reached within %.0f s (last: %s)" % (what, POLL_S, detail))


def prom_checks(live, dead, direct_sum, fk_calls_made):
    """up per target, the FK sum equal to the replicas' own /metrics, a finite p99."""
    live_inst = {r["http"] for r in live}
    dead_inst = {r["http"] for r in dead}

    def up_ok():
        up = {m["instance"]: v for m, v in prom_query('up{job="kinematics"}')}
        ok = all(up.get(i) == 1.0 for i in live_inst) and all(up.get(i) == 0.0 for i in dead_inst)
        return ok, up
    up = prom_poll("up 1 for %s%s" % (sorted(live_inst),
                                      ", 0 for %s" % sorted(dead_inst) if dead_inst else ""), up_ok)

    expr = 'sum(grpc_server_handled_total{job="kinematics",grpc_method="%s"})' % FK

    def sum_ok():
        r = prom_query(expr)
        v = r[0][1] if r else -1
        return v == direct_sum, v
    v = prom_poll("%s == %d (the replicas' /metrics)" % (expr, direct_sum), sum_ok)
    check(v >= fk_calls_made,
          "Prometheus: %s = %d < the %d FK calls made" % (expr, v, fk_calls_made))

    p99_expr = ('histogram_quantile(0.99, sum by (le) (rate(grpc_server_handling_seconds_bucket'
                '{job="kinematics",grpc_method="%s"}[1m])))' % FK)

    def p99_ok():
        r = prom_query(p99_expr)
        return bool(r) and math.isfinite(r[0][1]) and r[0][1] > 0, r
    p99 = prom_poll("a finite p99", p99_ok)[0][1]
    log("Prometheus: up %s; %s = %d (>= %d calls made); p99 ForwardKinematics %.2f ms"
        % (json.dumps(up, sort_keys=True), expr, v, fk_calls_made, p99 * 1e3))


# -- the checks -------------------------------------------------------------------------------

def main():
    names = [r["name"] for r in REPLICAS]
    client = new_client(CFG["nginx"])
    check(client.health() == "SERVING", "health through nginx is not SERVING")
    # The ForwardKinematics series exist on a replica from its first FK call on: one call of an
    # unknown id directly on each (exactly NOT_FOUND), then a scrape of the three, so that the
    # rate() of the p99 below has a sample from before the calls measured.
    for r in REPLICAS:
        with new_client(r["grpc"]) as direct:
            try:
                direct.forward_kinematics("0" * 64, [0.0, 0.0])
                fail("FK of an unknown id on %s succeeded" % r["name"])
            except kc.KinematicsError as e:
                check(e.code == grpc.StatusCode.NOT_FOUND,
                      "FK of an unknown id on %s: %s, expected NOT_FOUND" % (r["name"], e.code))
    insts = {r["http"] for r in REPLICAS}
    prom_poll("a scrape of the three after a first FK call", lambda: (
        {m["instance"] for m, v in prom_query(
            'grpc_server_handling_seconds_count{job="kinematics",grpc_method="%s"}' % FK)} == insts,
        None))
    fk_calls_made = 0

    # c. Re-registration: one registration through nginx, then FK calls through nginx.
    before = snapshot(REPLICAS)
    arm = client.register_urdf(CFG["urdf"])
    check(not arm.already_registered,
          "the generated URDF was already registered somewhere (%s): the test needs a fresh one"
          % arm.id)
    for i in range(N_REREGISTER):
        q = rng.uniform(-math.pi, math.pi, 2)
        try:
            fk_checked(client, arm, q)
        except (kc.KinematicsError, AssertionError) as e:
            fail("c: FK call %d through nginx after one registration failed: %s" % (i, e))
    fk_calls_made += N_REREGISTER
    after = snapshot(REPLICAS)
    rereg = client.reregistrations
    nf = {n: delta(after, before, n, FK, "NOT_FOUND") for n in names}
    ok = {n: delta(after, before, n, FK, "OK") for n in names}
    reg = {n: delta(after, before, n, REGISTER, "OK") for n in names}
    log("c: %d FK calls through nginx, all equal to the closed form; FK OK per replica %s, "
        "NOT_FOUND %s, RegisterSkeleton %s; client re-registrations %d"
        % (N_REREGISTER, ok, nf, reg, rereg))
    check(rereg >= 1, "c: no call landed on a replica without the skeleton (no re-registration)")
    check(sum(nf.values()) == rereg,
          "c: the replicas answered NOT_FOUND %d times, the client re-registered %d times"
          % (sum(nf.values()), rereg))
    check(rereg <= len(REPLICAS) - 1,
          "c: %d retries after NOT_FOUND: more than one per replica that lacked the skeleton"
          % rereg)
    check(sum(reg.values()) == 1,
          "c: %d RegisterSkeleton calls on the replicas, expected the first one only (the "
          "retries carry the skeleton inline)" % sum(reg.values()))
    for r in REPLICAS:
        with new_client(r["grpc"]) as direct:
            try:
                direct.stub.GetSkeleton(kc.pb.GetSkeletonRequest(skeleton_id=arm.id), timeout=10)
            except grpc.RpcError as e:
                fail("c: replica %s does not hold the skeleton after the calls: %s"
                     % (r["name"], e.code()))
    check(sum(ok.values()) == N_REREGISTER,
          "c: %d FK answered OK on the replicas, %d made" % (sum(ok.values()), N_REREGISTER))
    reached = [n for n in names if reg[n] or nf[n] or ok[n]]
    check(len(reached) >= 2, "c: the calls reached only %s" % reached)

    # b. Content addressing: the same id directly on each replica and through nginx.
    ids = {}
    for r in REPLICAS:
        with new_client(r["grpc"]) as direct:
            s = direct.register_urdf(CFG["urdf"])
        ids[r["name"]] = (s.id, s.already_registered)
    again = client.register_urdf(CFG["urdf"])
    log("b: ids (id, already_registered) %s; through nginx %s" % (ids, again.id[:16]))
    for n, (i, _) in ids.items():
        check(i == arm.id, "b: %s gives id %s, nginx gave %s" % (n, i, arm.id))
    check(again.id == arm.id and again.already_registered,
          "b: registering again through nginx: id %s already_registered %s"
          % (again.id, again.already_registered))

    # a. Spread: every replica answers FK calls through nginx.
    before = snapshot(REPLICAS)
    for i in range(N_SPREAD):
        q = rng.uniform(-math.pi, math.pi, 2)
        try:
            fk_checked(client, arm, q)
        except (kc.KinematicsError, AssertionError) as e:
            fail("a: FK call %d through nginx failed: %s" % (i, e))
    fk_calls_made += N_SPREAD
    after = snapshot(REPLICAS)
    ok = {n: delta(after, before, n, FK, "OK") for n in names}
    log("a: %d FK calls through nginx: answered per replica %s" % (N_SPREAD, ok))
    for n in names:
        check(ok[n] > 0, "a: replica %s answered no FK call (%s)" % (n, ok))
        check(after[n].get((FK, "OK"), 0) > 0, "a: %s handled_total OK is 0" % n)
    check(sum(ok.values()) == N_SPREAD, "a: %d answered, %d made" % (sum(ok.values()), N_SPREAD))

    # p. Prometheus scraped the three.
    prom_checks(REPLICAS, [], fk_total(after, names), fk_calls_made)

    # d. SIGKILL of one replica while 3 threads call through nginx.
    victim, survivors = REPLICAS[1], [REPLICAS[0], REPLICAS[2]]
    snames = [r["name"] for r in survivors]
    lock = threading.Lock()
    state = {"started": 0, "done": 0, "failures": []}
    qs = rng.uniform(-math.pi, math.pi, (N_FAILOVER, 2))

    def worker():
        while True:
            with lock:
                if state["started"] >= N_FAILOVER or len(state["failures"]) > 10:
                    return
                i = state["started"]
                state["started"] += 1
            try:
                fk_checked(client, arm, qs[i])
            except (kc.KinematicsError, AssertionError) as e:
                with lock:
                    state["failures"].append("call %d: %s" % (i, e))
            with lock:
                state["done"] += 1

    before = snapshot(REPLICAS)
    threads = [threading.Thread(target=worker, daemon=True) for _ in range(3)]
    t0 = time.monotonic()
    for t in threads:
        t.start()
    while time.monotonic() - t0 < 60:
        with lock:
            if state["done"] >= KILL_AFTER or state["failures"]:
                break
        time.sleep(0.001)
    pre_kill = snapshot([victim])
    os.kill(victim["pid"], signal.SIGKILL)
    with lock:
        done_at_kill = state["done"]
    # The survivors' counts after the kill, then the calls started so far: every call started
    # later is counted in the survivors' answers after this snapshot.
    at_kill = snapshot(survivors)
    with lock:
        started_at_kill = state["started"]
    for t in threads:
        t.join(timeout=max(1.0, 90 - (time.monotonic() - t0)))
    check(not any(t.is_alive() for t in threads), "d: the calling threads did not finish in 90 s")
    elapsed = time.monotonic() - t0
    end = snapshot(survivors)
    check(not state["failures"], "d: %d calls failed around the kill of %s: %s"
          % (len(state["failures"]), victim["name"], "; ".join(state["failures"][:5])))
    check(state["done"] == N_FAILOVER, "d: %d of %d calls done" % (state["done"], N_FAILOVER))
    fk_calls_made += N_FAILOVER
    victim_before_kill = delta(pre_kill, before, victim["name"], FK, "OK")
    after_kill = {n: delta(end, at_kill, n, FK, "OK") for n in snames}
    during = {n: delta(end, before, n, FK, "OK") for n in snames}
    try:
        handled(victim["http"])
        fail("d: the killed replica %s still answers /metrics" % victim["name"])
    except (urllib.error.URLError, ConnectionError, OSError):
        pass
    log("d: %d FK calls by 3 threads through nginx in %.2f s, 0 failures; %s SIGKILLed after "
        "%d done (it had answered %d of this phase); answered after the kill: %s (>= %d calls "
        "started after it); the survivors answered %s in the phase"
        % (N_FAILOVER, elapsed, victim["name"], done_at_kill, victim_before_kill, after_kill,
           N_FAILOVER - started_at_kill, during))
    check(victim_before_kill > 0, "d: the victim answered no call before the kill: not mid-run")
    check(started_at_kill < N_FAILOVER, "d: the kill came after the last call started")
    check(sum(after_kill.values()) >= N_FAILOVER - started_at_kill,
          "d: the survivors answered %d calls after the kill, %d were started after it"
          % (sum(after_kill.values()), N_FAILOVER - started_at_kill))
    for n in snames:
        check(after_kill[n] > 0, "d: survivor %s answered nothing after the kill (%s)"
              % (n, after_kill))

    # nginx's own view: which calls it sent to another replica (a comma in $upstream_addr).
    victim_addr = victim["grpc"]
    lines = open(CFG["access_log"]).read().splitlines()
    fk_lines = [ln for ln in lines if "/%s/%s " % (SERVICE, FK) in ln]
    retried = [ln for ln in fk_lines
               if "," in ln.split(" upstream=", 1)[-1].split(" upstream_status=", 1)[0]]
    not_200 = [ln for ln in fk_lines if " status=200 " not in ln]
    cut = [ln for ln in fk_lines if "upstream=%s " % victim_addr in ln and " status=200 " not in ln]
    log("d: nginx access log: %d FK requests, %d passed on by nginx to another replica, %d "
        "answered by nginx itself (grpc-status 14 UNAVAILABLE, retried by the client's policy), "
        "%d of them cut by the kill on %s"
        % (len(fk_lines), len(retried), len(not_200), len(cut), victim_addr))
    check(len(cut) == len(not_200), "d: nginx answered errors not due to the kill: %s"
          % [ln for ln in not_200 if ln not in cut][:3])

    # d2. Once the dead replica's fail_timeout is over, nginx tries it again for new calls: the
    # connection is refused and nginx passes the call on itself (grpc_next_upstream error).
    # nginx compares whole seconds: 1.5 s more than fail_timeout after the end of the phase.
    wait_s = CFG["fail_timeout_s"] + 1.5 - (time.monotonic() - t0 - elapsed)
    if wait_s > 0:
        time.sleep(wait_s)
    n_log = len(open(CFG["access_log"]).read().splitlines())
    for i in range(30):
        try:
            fk_checked(client, arm, rng.uniform(-math.pi, math.pi, 2))
        except (kc.KinematicsError, AssertionError) as e:
            fail("d2: FK call %d through nginx after the fail_timeout failed: %s" % (i, e))
    fk_calls_made += 30
    later = [ln for ln in open(CFG["access_log"]).read().splitlines()[n_log:]
             if "/%s/%s " % (SERVICE, FK) in ln]
    passed_on = [ln for ln in later if "upstream=%s, " % victim_addr in ln and " status=200 " in ln]
    log("d2: 30 FK calls %.1f s after the kill, 0 failures; nginx passed %d of them on from the "
        "dead replica to another one: %s" % (CFG["fail_timeout_s"] + 1.5, len(passed_on),
                                             passed_on[0].split(" ", 2)[2] if passed_on else "-"))
    check(len(later) == 30, "d2: %d FK lines in nginx's access log for 30 calls" % len(later))
    check(len(passed_on) >= 1, "d2: nginx never retried the dead replica after its fail_timeout")
    end = snapshot(survivors)

    # p. Prometheus after the kill: up 0 for the dead one; the survivors' sum.
    prom_checks(survivors, [victim], fk_total(end, snames), N_FAILOVER - started_at_kill + 30)
    log("PASS")


if __name__ == "__main__":
    main()
