# SPDX-License-Identifier: Apache-2.0
# File: clients/python/tests/session_exit_demo.py
#
# Run as a subprocess by test_client.SessionDrainTest: a program that opens an IkSession, sends
# 10 steps, reads 3 solutions and reaches the end of the script without reading the end of the
# stream. Usage: session_exit_demo.py ADDRESS URDF_PATH MODE
#   naive:     the generated stub, a request queue and a results thread (threading.Thread,
#              not a daemon) that reads the response stream to its end. Nothing half-closes
#              the request stream, so the server keeps the session open, the stream never ends,
#              and the interpreter waits for that thread at exit: it hangs.
#   with:      the same program with kinematics_client.IkSession in a `with` block: leaving it
#              half-closes and drains the stream; prints the number of solutions drained.
#   forgotten: kinematics_client.IkSession never closed: must still exit (its atexit close).
#   raw_forgotten: the generated stub's stream left unread, no thread of our own: at exit a
#              gRPC daemon thread frozen while holding the call's lock can make the call's
#              garbage collection block; a race (about 1 run in 7 here), so not asserted.
# Prints "done" just before the end of the script.

import queue
import sys
import threading
import time

import kinematics_client as kc
from kinematics_client import pb


def steps():
    return [kc.target("tip", [1.2, 0.3 + 0.02 * i, 0.0]) for i in range(10)]


def open_session(client, skeleton):
    """client.ik_session, retried while the test server (--max_sessions=1) still counts the
    previous program's session (bounded: 2 s)."""
    for _ in range(100):
        try:
            return client.ik_session(skeleton)
        except kc.KinematicsError as e:
            if e.code.name != "RESOURCE_EXHAUSTED":
                raise
            time.sleep(0.02)
    raise SystemExit("the server kept refusing a session")


def naive(client, skeleton):
    requests = queue.Queue()
    responses = client.stub.IkSession(iter(requests.get, None))  # ends only when None is queued
    results = queue.Queue()

    def read_all():
        for r in responses:  # until the stream ends
            results.put(r)

    threading.Thread(target=read_all).start()
    requests.put(pb.IkSessionRequest(open=pb.IkSessionOpen(skeleton_id=skeleton.id)))
    for i, t in enumerate(steps()):
        requests.put(pb.IkSessionRequest(targets=pb.IkSessionTargets(sequence=i + 1,
                                                                     targets=[t])))
    results.get(timeout=10)  # opened
    for _ in range(3):
        results.get(timeout=10)


def with_block(client, skeleton):
    with open_session(client, skeleton) as session:
        for t in steps():
            session.send(t)
        for _ in range(3):
            next(session)
    print("drained", session.drained, flush=True)


def forgotten(client, skeleton):
    session = open_session(client, skeleton)
    for t in steps():
        session.send(t)
    for _ in range(3):
        next(session)
    forgotten.session = session  # still referenced at interpreter exit


def raw_forgotten(client, skeleton):
    requests = queue.Queue()
    responses = client.stub.IkSession(iter(requests.get, None))
    requests.put(pb.IkSessionRequest(open=pb.IkSessionOpen(skeleton_id=skeleton.id)))
    for i, t in enumerate(steps()):
        requests.put(pb.IkSessionRequest(targets=pb.IkSessionTargets(sequence=i + 1,
                                                                     targets=[t])))
    for _ in range(4):
        next(responses)
    raw_forgotten.responses = responses  # still referenced at interpreter exit


def main():
    address, urdf, mode = sys.argv[1:4]
    client = kc.Client(address, timeout=10)
    skeleton = client.register_urdf(urdf)
    {"naive": naive, "with": with_block, "forgotten": forgotten,
     "raw_forgotten": raw_forgotten}[mode](client, skeleton)
    print("done", flush=True)


if __name__ == "__main__":
    main()
