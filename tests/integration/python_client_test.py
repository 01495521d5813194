#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# File: tests/integration/python_client_test.py
#
# The kinematics service from Python, the way a user of another language would call it: Debian's
# python3-grpcio, stubs generated at test time from proto/ with grpc_tools.protoc, the real
# kinematics-server binary on a free loopback port.
#
# Checks: a 2-link arm given as URDF text (the lecture's arm, links 1.0 and 0.7 m) against the
# closed forms (FK, Jacobian, IK with Al-Kashi); a URDF from ../shared/models (UR5) for FK,
# Jacobian against central finite differences of the service's own FK, and an FK -> IK -> FK
# round trip. The shared-models part is skipped, saying so, when the directory is absent.
#
# Run by ctest as integration.python_client:
#   /usr/bin/python3 python_client_test.py --server=BIN --proto_dir=DIR [--models_dir=DIR]

import argparse
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None
L1, L2 = 1.0, 0.7

TWO_LINK_URDF = f"""<?xml version="1.0"?>
<robot name="two_link_py">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="tip"/>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="{L1} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="fore"/><child link="tip"/>
    <origin xyz="{L2} 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""


def generate_stubs(proto_dir, out_dir):
    from grpc_tools import protoc
    includes = [proto_dir]
    try:
        import pkg_resources
        includes.append(pkg_resources.resource_filename("grpc_tools", "_proto"))
    except Exception:
        pass
    includes.append("/usr/include")  # libprotobuf-dev's well-known types
    args = ["grpc_tools.protoc"] + ["-I" + i for i in includes if os.path.isdir(i)] + [
        "--python_out=" + out_dir, "--grpc_python_out=" + out_dir,
        os.path.join(proto_dir, "kinematics", "v1", "kinematics.proto")]
    if protoc.main(args) != 0:
        raise RuntimeError("grpc_tools.protoc failed: " + " ".join(args))
    sys.path.insert(0, out_dir)


class Server:
    def __init__(self, binary, workdir):
        self.port_file = os.path.join(workdir, "port")
        self.proc = subprocess.Popen(
            [binary, "--listen=127.0.0.1:0", "--port_file=" + self.port_file,
             "--log_errors=false"], stderr=subprocess.DEVNULL)
        deadline = time.time() + 20
        self.port = None
        while time.time() < deadline:
            if os.path.exists(self.port_file):
                with open(self.port_file) as f:
                    text = f.read().strip()
                if text:
                    self.port = int(text)
                    break
            if self.proc.poll() is not None:
                raise RuntimeError("kinematics-server exited with %d" % self.proc.returncode)
            time.sleep(0.01)
        if self.port is None:
            raise RuntimeError("kinematics-server did not report its port")

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=30)


class KinematicsPythonTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import grpc
        from kinematics.v1 import kinematics_pb2, kinematics_pb2_grpc
        cls.pb = kinematics_pb2
        cls.server = Server(ARGS.server, ARGS.workdir)
        cls.channel = grpc.insecure_channel("127.0.0.1:%d" % cls.server.port)
        grpc.channel_ready_future(cls.channel).result(timeout=20)
        cls.stub = kinematics_pb2_grpc.KinematicsStub(cls.channel)
        source = kinematics_pb2.SkeletonSource(urdf=TWO_LINK_URDF)
        reply = cls.stub.RegisterSkeleton(
            kinematics_pb2.RegisterSkeletonRequest(source=source), timeout=10)
        cls.two_link = reply.info.skeleton_id

    @classmethod
    def tearDownClass(cls):
        cls.channel.close()
        assert cls.server.stop() == 0, "server did not exit 0 on SIGTERM"

    def fk_tip(self, q, skeleton_id=None, frame="tip"):
        r = self.stub.ForwardKinematics(self.pb.ForwardKinematicsRequest(
            skeleton_id=skeleton_id or self.two_link, configurations=q, frames=[frame]),
            timeout=10)
        return list(r.poses)

    def test_register_info(self):
        r = self.stub.GetSkeleton(self.pb.GetSkeletonRequest(skeleton_id=self.two_link),
                                  timeout=10)
        self.assertEqual(r.info.nq, 2)
        self.assertEqual(list(r.info.joint_names), ["shoulder", "elbow"])
        self.assertEqual(len(r.info.skeleton_id), 64)

    def test_fk_closed_form(self):
        for t1, t2 in [(0.0, 0.0), (0.3, -0.7), (2.0, 1.5)]:
            p = self.fk_tip([t1, t2])
            self.assertAlmostEqual(p[0], L1 * math.cos(t1) + L2 * math.cos(t1 + t2), places=12)
            self.assertAlmostEqual(p[1], L1 * math.sin(t1) + L2 * math.sin(t1 + t2), places=12)
            self.assertAlmostEqual(p[2], 0.0, places=12)

    def test_jacobian_closed_form(self):
        t1, t2 = 0.4, 0.9
        r = self.stub.ComputeJacobian(self.pb.ComputeJacobianRequest(
            skeleton_id=self.two_link, configuration=[t1, t2], frame="tip"), timeout=10)
        self.assertEqual((r.rows, r.cols), (6, 2))
        s1, c1 = math.sin(t1), math.cos(t1)
        s12, c12 = math.sin(t1 + t2), math.cos(t1 + t2)
        expected = [-L1 * s1 - L2 * s12, -L2 * s12, L1 * c1 + L2 * c12, L2 * c12,
                    0, 0, 0, 0, 0, 0, 1, 1]
        for got, want in zip(r.jacobian, expected):
            self.assertAlmostEqual(got, want, places=12)

    def test_ik_closed_form(self):
        x, y = 1.1, 0.6
        target = self.pb.IkTarget(frame="tip", position=self.pb.Vector3(x=x, y=y))
        for method in (self.pb.IK_METHOD_ANALYTIC_2LINK, self.pb.IK_METHOD_DAMPED_LEAST_SQUARES):
            r = self.stub.SolveIk(self.pb.SolveIkRequest(
                skeleton_id=self.two_link, options=self.pb.IkOptions(method=method),
                problems=[self.pb.IkProblem(seed=[0.2, 0.5], targets=[target])]), timeout=10)
            res = r.results[0]
            self.assertTrue(res.converged)
            t1, t2 = res.configuration
            # Al-Kashi: cos(t2) = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2); t1 = atan2(y, x) - beta.
            c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
            self.assertAlmostEqual(math.cos(t2), c2, places=5)
            beta = math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
            d1 = math.remainder(t1 - (math.atan2(y, x) - beta), 2 * math.pi)
            self.assertAlmostEqual(d1, 0.0, places=5)

    def test_ik_goal_fields(self):
        # Issue 13's fields from another language: a position free along x (an infinite bound
        # crosses the wire as a double), given in "world" on a URDF whose root link is "base";
        # and a second, lower-priority target. Checked with the service's FK.
        inf = float("inf")
        line = self.pb.IkTarget(
            frame="tip", reference_frame="world", position=self.pb.Vector3(x=5.0, y=0.6),
            position_bounds=self.pb.AxisBounds(lower=self.pb.Vector3(x=-inf),
                                               upper=self.pb.Vector3(x=inf)))
        aim = self.pb.IkTarget(frame="tip", priority=1,
                               look_at=self.pb.IkLookAt(axis=self.pb.Vector3(x=1.0),
                                                        point=self.pb.Vector3(x=2.0, y=0.6)))
        r = self.stub.SolveIk(self.pb.SolveIkRequest(
            skeleton_id=self.two_link, options=self.pb.IkOptions(timeout_ms=500),
            problems=[self.pb.IkProblem(seed=[0.2, 0.5], targets=[line, aim])]), timeout=10)
        res = r.results[0]
        self.assertTrue(res.converged)
        self.assertEqual([l.priority for l in res.levels], [0, 1])
        self.assertGreaterEqual(res.max_joint_step, 0.0)
        pose = self.fk_tip(list(res.configuration))
        self.assertAlmostEqual(pose[1], 0.6, places=4)

    def test_health_and_reflection_raw(self):
        # Neither grpc.health.v1 nor the reflection protos ship with Debian's Python packages:
        # call both with hand-encoded protobuf bytes.
        check = self.channel.unary_unary("/grpc.health.v1.Health/Check")
        self.assertEqual(check(b"", timeout=5), b"\x08\x01")  # status: SERVING
        info = self.channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo")
        # ServerReflectionRequest{list_services: ""} = field 7, length 0.
        replies = list(info(iter([b"\x3a\x00"]), timeout=5))
        self.assertEqual(len(replies), 1)
        self.assertIn(b"kinematics.v1.Kinematics", replies[0])
        self.assertIn(b"grpc.health.v1.Health", replies[0])

    def test_unknown_id_is_not_found(self):
        import grpc
        with self.assertRaises(grpc.RpcError) as ctx:
            self.fk_tip([0.0, 0.0], skeleton_id="0" * 64)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.NOT_FOUND)
        self.assertIn("register", ctx.exception.details())

    def test_bad_configuration_is_invalid_argument(self):
        import grpc
        with self.assertRaises(grpc.RpcError) as ctx:
            self.fk_tip([0.0, 0.0, 0.0])
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("configurations", ctx.exception.details())

    def test_ik_session(self):
        def requests():
            yield self.pb.IkSessionRequest(open=self.pb.IkSessionOpen(
                skeleton_id=self.two_link, seed=[0.3, 0.8]))
            for i in range(20):
                a = 0.02 * i
                yield self.pb.IkSessionRequest(targets=self.pb.IkSessionTargets(
                    sequence=i + 1, targets=[self.pb.IkTarget(
                        frame="tip", position=self.pb.Vector3(x=1.2 * math.cos(a),
                                                              y=1.2 * math.sin(a)))]))
        responses = list(self.stub.IkSession(requests(), timeout=30))
        self.assertEqual(len(responses), 21)
        self.assertEqual(responses[0].opened.nq, 2)
        # The first step moves from the seed onto the path; after that the target moves 2.4 cm
        # per step and the joints follow without jumps.
        previous = list(responses[1].result.configuration)
        for r in responses[1:]:
            self.assertTrue(r.result.converged)
            q = list(r.result.configuration)
            self.assertLess(max(abs(a - b) for a, b in zip(q, previous)), 0.1)
            previous = q

    def test_shared_model_urdf(self):
        path = os.path.join(ARGS.models_dir or "", "urdf", "ur5.urdf")
        if not ARGS.models_dir or not os.path.exists(path):
            self.skipTest("shared models absent (%s): UR5 URDF part skipped" % path)
        with open(path) as f:
            urdf = f.read()
        reply = self.stub.RegisterSkeleton(self.pb.RegisterSkeletonRequest(
            source=self.pb.SkeletonSource(urdf=urdf)), timeout=10)
        ur5 = reply.info.skeleton_id
        self.assertEqual(reply.info.nv, 6)
        q = [0.1, -0.8, 1.2, -0.4, 0.5, 0.3]
        # Jacobian (linear rows) against central differences of the service's FK.
        r = self.stub.ComputeJacobian(self.pb.ComputeJacobianRequest(
            skeleton_id=ur5, configuration=q, frame="tool0"), timeout=10)
        h = 1e-6
        for j in range(6):
            qp = list(q); qp[j] += h
            qm = list(q); qm[j] -= h
            pp = self.fk_tip(qp, ur5, "tool0")
            pm = self.fk_tip(qm, ur5, "tool0")
            for i in range(3):
                fd = (pp[i] - pm[i]) / (2 * h)
                self.assertAlmostEqual(r.jacobian[i * 6 + j], fd, delta=1e-6)
        # FK -> IK -> FK round trip, position and orientation.
        pose = self.fk_tip(q, ur5, "tool0")
        target = self.pb.IkTarget(
            frame="tool0", position=self.pb.Vector3(x=pose[0], y=pose[1], z=pose[2]),
            orientation=self.pb.Quaternion(w=pose[3], x=pose[4], y=pose[5], z=pose[6]))
        res = self.stub.SolveIk(self.pb.SolveIkRequest(
            skeleton_id=ur5, options=self.pb.IkOptions(timeout_ms=1000),
            problems=[self.pb.IkProblem(targets=[target])]), timeout=10).results[0]
        self.assertTrue(res.converged)
        back = self.fk_tip(list(res.configuration), ur5, "tool0")
        for i in range(3):
            self.assertAlmostEqual(back[i], pose[i], delta=1e-5)


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True)
    parser.add_argument("--proto_dir", required=True)
    parser.add_argument("--models_dir", default=os.environ.get("KIN_MODELS_DIR", ""))
    ARGS, rest = parser.parse_known_args()
    if os.environ.get("KIN_MODELS_DIR"):
        ARGS.models_dir = os.environ["KIN_MODELS_DIR"]
    try:
        import grpc  # noqa: F401
        import grpc_tools  # noqa: F401
    except ImportError as e:
        print("SKIPPED: python3-grpcio / python3-grpc-tools not installed (%s)" % e)
        return 77
    ARGS.workdir = tempfile.mkdtemp(prefix="kin-pytest-")
    try:
        generate_stubs(ARGS.proto_dir, ARGS.workdir)
        program = unittest.main(argv=[sys.argv[0]] + rest, exit=False, verbosity=2)
        return 0 if program.result.wasSuccessful() else 1
    finally:
        shutil.rmtree(ARGS.workdir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
