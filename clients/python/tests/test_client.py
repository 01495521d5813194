# SPDX-License-Identifier: Apache-2.0
# File: clients/python/tests/test_client.py
#
# kinematics_client against the real kinematics-server (tests/support.py starts it on a free
# loopback port), checked against independent references:
#   - the 2-link planar arm (links 1.0 and 0.7 m) in closed form: FK position and rotation,
#     the Jacobian, the analytic IK (Al-Kashi);
#   - the Jacobian against central finite differences of FK (linear and angular rows);
#   - IK -> FK round trips from seeded random configurations;
#   - exact status codes (NOT_FOUND, INVALID_ARGUMENT, DEADLINE_EXCEEDED, UNIMPLEMENTED skip);
#   - transparent re-registration after eviction (a server with --max_skeletons=1);
#   - IkSession order, continuity and drain (a server with --max_sessions=1 admits a second
#     session only once the first has ended), and the interpreter-exit hang of an undrained
#     stream reproduced in a subprocess, then avoided by the package's close.
#   - the UR5 of ../shared/models (KIN_MODELS_DIR) when present, else skipped saying so.
# Fixed seeds. Run: python -m unittest discover -s clients/python/tests -v

import math
import os
import re
import subprocess
import sys
import threading
import time
import unittest

import grpc
import numpy as np

import kinematics_client as kc
from kinematics_client import pb
from support import HERE, REPO, ServerProcess, models_dir

L1, L2 = 1.0, 0.7
TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two_link_pyclient">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/><origin xyz="%r 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="%r 0 0"/>
  </joint>
</robot>
""" % (L1, L2)
SAMPLE_URDF = os.path.join(REPO, "samples", "planar_2link.urdf")  # links 1 and 1
SUBPROCESS_HANG_BOUND_S = 3.0  # after "done": a program that has not exited by then hangs
SUBPROCESS_EXIT_BOUND_S = 20.0
FORGOTTEN_RUNS = 5


def two_link_tip(t1, t2):
    """Closed form: world_T_tip of the 2-link arm."""
    c, s = math.cos(t1 + t2), math.sin(t1 + t2)
    return np.array([[c, -s, 0, L1 * math.cos(t1) + L2 * c],
                     [s, c, 0, L1 * math.sin(t1) + L2 * s],
                     [0, 0, 1, 0],
                     [0, 0, 0, 1]])


def finite_difference_jacobian(client, skeleton, q, frame, h):
    """6 x nv from central differences of FK: linear rows d p / d q_j, angular rows the
    axial vector of (dR / dq_j) R^T (one-DOF joints, so nq = nv)."""
    q = np.asarray(q, dtype=float)
    batch = []
    for j in range(len(q)):
        for sign in (1.0, -1.0):
            x = q.copy()
            x[j] += sign * h
            batch.append(x)
    m = client.forward_kinematics(skeleton, np.array(batch), frames=[frame])[frame]
    r0 = client.forward_kinematics(skeleton, q, frames=[frame])[frame][:3, :3]
    jac = np.zeros((6, len(q)))
    for j in range(len(q)):
        plus, minus = m[2 * j], m[2 * j + 1]
        jac[:3, j] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        w = ((plus[:3, :3] - minus[:3, :3]) / (2 * h)) @ r0.T
        jac[3:, j] = [w[2, 1], w[0, 2], w[1, 0]]
    return jac


class ServerCase(unittest.TestCase):
    FLAGS = ()

    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess(*cls.FLAGS)
        cls.client = kc.Client(cls.server.address, timeout=10)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        code = cls.server.stop()
        assert code == 0, "kinematics-server did not exit 0 on SIGTERM (%s)" % code


class TwoLinkTest(ServerCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.arm = cls.client.register_urdf(TWO_LINK_URDF)

    def test_health(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("kinematics.v1.Kinematics"), "SERVING")

    def test_server_info(self):
        try:
            info = self.client.server_info()
        except kc.KinematicsError as e:
            if e.code == grpc.StatusCode.UNIMPLEMENTED:
                self.skipTest("GetServerInfo is UNIMPLEMENTED: this server binary was built "
                              "before the RPC landed")
            raise
        self.assertIn("kinematics.v1", list(info.api_versions))
        self.assertEqual(info.limits.max_skeletons, 1024)  # the flag's default
        self.assertFalse(info.tls)

    def test_register(self):
        self.assertEqual(len(self.arm.id), 64)
        self.assertEqual((self.arm.nq, self.arm.nv), (2, 2))
        self.assertEqual(self.arm.joint_names, ("shoulder", "elbow"))
        again = self.client.register_urdf(TWO_LINK_URDF)
        self.assertEqual(again.id, self.arm.id)
        self.assertTrue(again.already_registered)
        from_path = self.client.register_urdf(SAMPLE_URDF)
        self.assertEqual(from_path.joint_names, ("theta1", "theta2"))
        info = self.client.get_skeleton(self.arm).info
        self.assertEqual(info.skeleton_id, self.arm.id)

    def test_fk_closed_form(self):
        rng = np.random.default_rng(11)
        qs = rng.uniform(-math.pi, math.pi, size=(25, 2))
        poses = self.client.forward_kinematics(self.arm, qs, frames=["tip"])
        self.assertEqual(poses.frames, ("tip",))
        self.assertEqual(poses.matrices.shape, (25, 1, 4, 4))
        for q, m in zip(qs, poses["tip"]):
            np.testing.assert_allclose(m, two_link_tip(*q), atol=1e-12)
        one = self.client.forward_kinematics(self.arm, [0.3, -0.7])
        self.assertEqual(one.matrices.shape, (len(self.arm.frame_names), 4, 4))
        np.testing.assert_allclose(one["tip"], two_link_tip(0.3, -0.7), atol=1e-12)
        np.testing.assert_allclose(one.position("fore"), [L1 * math.cos(0.3),
                                                          L1 * math.sin(0.3), 0], atol=1e-12)

    def test_fk_reference_frame(self):
        q = [0.4, 0.9]
        p = self.client.forward_kinematics(self.arm, q, frames=["tip"], reference_frame="fore")
        np.testing.assert_allclose(p["tip"], [[1, 0, 0, L2], [0, 1, 0, 0], [0, 0, 1, 0],
                                              [0, 0, 0, 1]], atol=1e-12)

    def test_jacobian_closed_form(self):
        t1, t2 = 0.4, 0.9
        jac = self.client.compute_jacobian(self.arm, [t1, t2], "tip")
        s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
        expected = np.array([[-L1 * s1 - L2 * s12, -L2 * s12],
                             [L1 * c1 + L2 * c12, L2 * c12],
                             [0, 0], [0, 0], [0, 0], [1, 1]])
        self.assertEqual(jac.shape, (6, 2))
        np.testing.assert_allclose(jac, expected, atol=1e-12)
        # A point 0.1 m along the tip's y: one more lever arm.
        jp = self.client.compute_jacobian(self.arm, [t1, t2], "tip", point=[0, 0.1, 0])
        np.testing.assert_allclose(jp[0], expected[0] - 0.1 * c12, atol=1e-12)

    def test_jacobian_finite_differences(self):
        # Central differences err by h^2 / 6 |d^3 FK| (<= 1.7 m here) plus rounding eps / h.
        h = 1e-5
        tol = h * h / 6 * (L1 + L2) + 1e-15 / h * 10
        rng = np.random.default_rng(3)
        for q in rng.uniform(-3, 3, size=(5, 2)):
            np.testing.assert_allclose(self.client.compute_jacobian(self.arm, q, "tip"),
                                       finite_difference_jacobian(self.client, self.arm, q,
                                                                  "tip", h), atol=tol)

    def test_ik_analytic_closed_form(self):
        x, y = 1.1, 0.6
        sol = self.client.solve_ik(self.arm, kc.target("tip", [x, y, 0]), seed=[0.2, 0.5],
                                   method="ANALYTIC_2LINK")
        self.assertTrue(sol.converged)
        t1, t2 = sol.configuration
        # Al-Kashi: cos t2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2); t1 = atan2(y, x) - beta.
        c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
        self.assertAlmostEqual(math.cos(t2), c2, places=9)
        beta = math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
        self.assertAlmostEqual(math.remainder(t1 - (math.atan2(y, x) - beta), 2 * math.pi), 0,
                               places=9)

    def test_ik_fk_round_trip(self):
        rng = np.random.default_rng(5)
        qs = rng.uniform(-2.5, 2.5, size=(8, 2))
        qs[:, 1] = np.clip(qs[:, 1], 0.3, 2.5)  # away from the stretched-out singularity
        goals = self.client.forward_kinematics(self.arm, qs, frames=["tip"]).position("tip")
        for goal in goals:
            sol = self.client.solve_ik(self.arm, kc.target("tip", goal), seed=[0.1, 1.0],
                                       options={"timeout_ms": 500, "random_seed": 1})
            self.assertTrue(sol.converged, sol)
            self.assertEqual(sol.stop_reason, "STOP_REASON_CONVERGED")
            reached = self.client.forward_kinematics(self.arm, sol.configuration,
                                                     frames=["tip"]).position("tip")
            self.assertLess(np.linalg.norm(reached - goal), 1e-5 + 1e-9)
        # A batch: one problem per seed row, answers in order.
        batch = self.client.solve_ik_batch(self.arm, kc.target("tip", goals[0]),
                                           seeds=np.array([[0.1, 1.0], [-1.0, -1.0]]))
        self.assertEqual(len(batch), 2)
        self.assertTrue(all(s.converged for s in batch))

    def test_unreachable_is_an_answer(self):
        # Restarts off: the solve stalls stretched out towards the target (no time limit
        # involved, so a loaded machine gives the same answer).
        opts = pb.IkOptions(timeout_ms=2000)
        opts.restarts.value = False
        sol = self.client.solve_ik(self.arm, kc.target("tip", [3.0, 0, 0]), seed=[0.1, 0.1],
                                   options=opts)
        self.assertFalse(sol.converged)
        self.assertNotEqual(sol.stop_reason, "STOP_REASON_CONVERGED")
        # No configuration comes nearer than 3 - (l1 + l2); a stalled solve ends close to it.
        self.assertGreaterEqual(sol.position_error, 3.0 - (L1 + L2) - 1e-9)
        self.assertLess(sol.position_error, 3.0 - (L1 + L2) + 1e-2)
        # The reported error is the distance FK gives.
        tip = self.client.forward_kinematics(self.arm, sol.configuration, ["tip"]).position("tip")
        self.assertAlmostEqual(np.linalg.norm(tip - [3.0, 0, 0]), sol.position_error, places=9)

    def test_interpolate(self):
        tr = self.client.interpolate(self.arm, [0.0, 2.0], [[0.0, 0.0], [1.0, -2.0]],
                                     sample_times=[0.0, 0.5, 2.0])
        np.testing.assert_allclose(tr.positions, [[0, 0], [0.25, -0.5], [1, -2]], atol=1e-12)
        np.testing.assert_allclose(tr.velocities, [[0.5, -1.0]] * 3, atol=1e-12)

    def test_unknown_id_is_not_found(self):
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.forward_kinematics("0" * 64, [0.0, 0.0])
        self.assertEqual(ctx.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("is not registered", ctx.exception.message)
        self.assertEqual(ctx.exception.method, "ForwardKinematics")
        self.assertEqual(self.client.reregistrations, 0)  # not one of ours: no retry

    def test_unknown_frame_is_not_found(self):
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.compute_jacobian(self.arm, [0.0, 0.0], "no_such_frame")
        self.assertEqual(ctx.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("no_such_frame", ctx.exception.message)

    def test_invalid_arguments(self):
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.forward_kinematics(self.arm, [0.0, 0.0, 0.0])
        self.assertEqual(ctx.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("configurations", ctx.exception.message)
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.register_urdf("<robot name='broken'><link name='a'/>")
        self.assertEqual(ctx.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.solve_ik(self.arm, kc.target("tip", [1, 0, 0]),
                                 options={"timeout_ms": 1e9})
        self.assertEqual(ctx.exception.code, grpc.StatusCode.INVALID_ARGUMENT)

    def test_deadline(self):
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.forward_kinematics(self.arm, np.zeros((1000, 2)), timeout=1e-6)
        self.assertEqual(ctx.exception.code, grpc.StatusCode.DEADLINE_EXCEEDED)

    def test_session_in_order(self):
        with self.client.ik_session(self.arm, seed=[0.3, 0.8]) as session:
            self.assertEqual(session.info.id, self.arm.id)
            goals = [[1.2 * math.cos(0.02 * i), 1.2 * math.sin(0.02 * i), 0] for i in range(20)]
            for g in goals:
                session.send(kc.target("tip", g))
            self.assertEqual(session.pending, 20)
            solutions = list(session)
            self.assertEqual(session.pending, 0)
            self.assertEqual([s.sequence for s in solutions], list(range(1, 21)))
            qs = np.array([s.configuration for s in solutions])
            reached = self.client.forward_kinematics(self.arm, qs, frames=["tip"]).position("tip")
            np.testing.assert_allclose(reached, goals, atol=1e-5)
            # After the first step the target moves 2.4 cm per step: no branch jumps.
            self.assertLess(np.abs(np.diff(qs[1:], axis=0)).max(), 0.1)
            last = session.solve(kc.target("tip", goals[-1]))
            self.assertEqual(last.sequence, 21)
        self.assertEqual(session.drained, 0)
        self.assertTrue(session.closed)

    def test_session_error(self):
        with self.client.ik_session(self.arm) as session:
            with self.assertRaises(kc.KinematicsError) as ctx:
                session.solve(kc.target("no_such_frame", [1, 0, 0]))
            self.assertEqual(ctx.exception.code, grpc.StatusCode.NOT_FOUND)
            self.assertTrue(session.closed)
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.ik_session("f" * 64)
        self.assertEqual(ctx.exception.code, grpc.StatusCode.NOT_FOUND)


class ReadmeExampleTest(ServerCase):
    def test_first_example_prints_what_the_readme_says(self):
        with open(os.path.join(HERE, "..", "README.md"), encoding="utf-8") as f:
            text = f.read()
        code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
        expected = re.search(r"```python\n.*?```\n```text\n(.*?)```", text, re.S).group(1)
        r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                           timeout=SUBPROCESS_EXIT_BOUND_S,
                           env=dict(os.environ, KIN_SERVER=self.server.address))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout, expected)

    def test_every_example_runs(self):
        # The README's python blocks in order (the later ones use the first one's client).
        with open(os.path.join(HERE, "..", "README.md"), encoding="utf-8") as f:
            code = "\n".join(re.findall(r"```python\n(.*?)```", f.read(), re.S))
        r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                           timeout=SUBPROCESS_EXIT_BOUND_S,
                           env=dict(os.environ, KIN_SERVER=self.server.address))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("StatusCode.INVALID_ARGUMENT configurations", r.stdout)


class ReregistrationTest(ServerCase):
    # A cache of one skeleton and no preloaded samples: registering B evicts A.
    FLAGS = ("--max_skeletons=1", "--preload_samples=false")

    def evict(self, keep_out):
        other = self.client.register_urdf(SAMPLE_URDF)
        self.assertNotEqual(other.id, keep_out.id)
        # Independent check through the raw stub: the server really forgot.
        with self.assertRaises(grpc.RpcError) as ctx:
            self.client.stub.GetSkeleton(pb.GetSkeletonRequest(skeleton_id=keep_out.id),
                                         timeout=10)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.NOT_FOUND)
        self.assertIn("is not registered", ctx.exception.details())

    def fresh_client(self):
        # Its own client: a window of inline calls left open by another test would hide the miss.
        client = kc.Client(self.server.address, timeout=10)
        self.addCleanup(client.close)
        return client

    def test_unary_call_reregisters(self):
        client = self.fresh_client()
        arm = client.register_urdf(TWO_LINK_URDF)
        self.evict(arm)
        poses = client.forward_kinematics(arm, [0.5, 0.5], frames=["tip"])
        np.testing.assert_allclose(poses["tip"], two_link_tip(0.5, 0.5), atol=1e-12)
        self.assertEqual(client.reregistrations, 1)
        # The retry carried the skeleton inline: the server holds it again, under the same id.
        self.assertEqual(
            self.client.stub.GetSkeleton(pb.GetSkeletonRequest(skeleton_id=arm.id),
                                         timeout=10).info.skeleton_id, arm.id)
        # Once back, no further retry.
        client.compute_jacobian(arm, [0.5, 0.5], "tip")
        self.assertEqual(client.reregistrations, 1)

    def test_get_skeleton_reregisters(self):
        # GetSkeleton cannot carry its skeleton: registered again, then retried.
        client = self.fresh_client()
        arm = client.register_urdf(TWO_LINK_URDF)
        self.evict(arm)
        self.assertEqual(client.get_skeleton(arm).info.skeleton_id, arm.id)
        self.assertEqual(client.reregistrations, 1)

    def test_session_open_reregisters(self):
        client = self.fresh_client()
        arm = client.register_urdf(TWO_LINK_URDF)
        self.evict(arm)
        with client.ik_session(arm, seed=[0.2, 0.5]) as session:
            self.assertTrue(session.solve(kc.target("tip", [1.1, 0.6, 0])).converged)
        self.assertEqual(client.reregistrations, 1)

    def test_disabled(self):
        arm = self.client.register_urdf(TWO_LINK_URDF)
        self.evict(arm)
        plain = kc.Client(self.server.address, timeout=10, reregister=False)
        try:
            plain.register_urdf(TWO_LINK_URDF)
            self.evict(arm)
            with self.assertRaises(kc.KinematicsError) as ctx:
                plain.forward_kinematics(arm, [0.0, 0.0])
            self.assertEqual(ctx.exception.code, grpc.StatusCode.NOT_FOUND)
            self.assertEqual(plain.reregistrations, 0)
        finally:
            plain.close()


class SessionDrainTest(ServerCase):
    # One session at a time: a second one is admitted only once the first has ended.
    FLAGS = ("--max_sessions=1",)

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.arm = cls.client.register_urdf(TWO_LINK_URDF)

    def open_when_free(self):
        """A session, once the server has counted the previous one out: it frees the slot
        when the stream is done on its side, which may be a moment after the client has seen
        the final status. Bounded: 100 tries 20 ms apart."""
        for _ in range(100):
            try:
                return self.client.ik_session(self.arm)
            except kc.KinematicsError as e:
                if e.code != grpc.StatusCode.RESOURCE_EXHAUSTED:
                    raise
                time.sleep(0.02)
        self.fail("the server still counts the previous session open after 2 s")

    def run_demo(self, mode, bound):
        return subprocess.run(
            [sys.executable, os.path.join(HERE, "session_exit_demo.py"), self.server.address,
             SAMPLE_URDF, mode], capture_output=True, text=True, timeout=bound)

    def test_close_drains_and_frees_the_session(self):
        session = self.client.ik_session(self.arm)
        for i in range(10):
            session.send(kc.target("tip", [1.2, 0.3 + 0.02 * i, 0]))
        first = [next(session) for _ in range(3)]
        self.assertEqual([s.sequence for s in first], [1, 2, 3])
        # While it is open the server refuses a second session.
        with self.assertRaises(kc.KinematicsError) as ctx:
            self.client.ik_session(self.arm)
        self.assertEqual(ctx.exception.code, grpc.StatusCode.RESOURCE_EXHAUSTED)
        self.assertEqual(session.close(), 7)  # the 7 unread answers, then the OK status
        self.assertEqual(session.close(), 7)  # idempotent
        with self.open_when_free() as again:
            self.assertTrue(again.solve(kc.target("tip", [1.2, 0.3, 0])).converged)

    def test_undrained_stream_hangs_at_exit(self):
        # The hang, reproduced: a program that leaves an IkSession stream unread reaches the
        # end of its script ("done") and then does not exit.
        proc = subprocess.Popen(
            [sys.executable, os.path.join(HERE, "session_exit_demo.py"), self.server.address,
             SAMPLE_URDF, "naive"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            timer = threading.Timer(SUBPROCESS_EXIT_BOUND_S, proc.kill)  # bounds the readline
            timer.start()
            line = proc.stdout.readline()
            timer.cancel()
            self.assertEqual(line.strip(), "done", proc.stderr.read() if not line else line)
            with self.assertRaises(subprocess.TimeoutExpired):
                proc.wait(timeout=SUBPROCESS_HANG_BOUND_S)
        finally:
            proc.kill()
            proc.wait(timeout=10)
            proc.stdout.close()
            proc.stderr.close()

    def test_package_close_avoids_the_hang(self):
        r = self.run_demo("with", SUBPROCESS_EXIT_BOUND_S)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("drained 7", r.stdout)
        # A session never closed is drained by the package's atexit handler. Without it the
        # exit hung in about 1 run in 7 (a frozen gRPC daemon thread holding the call's lock),
        # so run it several times.
        for _ in range(FORGOTTEN_RUNS):
            r = self.run_demo("forgotten", SUBPROCESS_EXIT_BOUND_S)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("done", r.stdout)
        # The server has ended every one of those sessions: a new one is admitted.
        with self.open_when_free() as session:
            self.assertTrue(session.solve(kc.target("tip", [1.2, 0.3, 0])).converged)


class SharedModelTest(ServerCase):
    @classmethod
    def setUpClass(cls):
        cls.path = os.path.join(models_dir(), "urdf", "ur5.urdf")
        if not os.path.exists(cls.path):
            raise unittest.SkipTest("shared models absent (%s): UR5 checks skipped" % cls.path)
        super().setUpClass()
        cls.ur5 = cls.client.register_urdf(cls.path)

    def test_jacobian_finite_differences(self):
        self.assertEqual(self.ur5.nv, 6)
        rng = np.random.default_rng(17)
        h = 1e-5
        for q in rng.uniform(-2.0, 2.0, size=(3, 6)):
            np.testing.assert_allclose(self.client.compute_jacobian(self.ur5, q, "tool0"),
                                       finite_difference_jacobian(self.client, self.ur5, q,
                                                                  "tool0", h), atol=1e-8)

    def test_ik_fk_round_trip_full_pose(self):
        rng = np.random.default_rng(23)
        for q in rng.uniform(-2.0, 2.0, size=(3, 6)):
            pose = self.client.forward_kinematics(self.ur5, q, frames=["tool0"])["tool0"]
            sol = self.client.solve_ik(self.ur5, kc.target("tool0", pose=pose),
                                       options={"timeout_ms": 1000, "random_seed": 2})
            self.assertTrue(sol.converged, sol)
            back = self.client.forward_kinematics(self.ur5, sol.configuration,
                                                  frames=["tool0"])["tool0"]
            self.assertLess(np.linalg.norm(back[:3, 3] - pose[:3, 3]), 1e-5 + 1e-9)
            # Rotation angle between the two: acos((tr(R1^T R2) - 1) / 2).
            c = (np.trace(back[:3, :3].T @ pose[:3, :3]) - 1) / 2
            self.assertLess(math.acos(min(1.0, c)), 1e-5 + 1e-7)


if __name__ == "__main__":
    unittest.main(verbosity=2)
