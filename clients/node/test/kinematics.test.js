// SPDX-License-Identifier: Apache-2.0
// File: clients/node/test/kinematics.test.js
//
// The Node.js client against the real kinematics-server (node --test): health, registering a
// URDF and a skeleton message, FK and the Jacobian against the lecture's closed forms for the
// planar 2-link arm, IK (analytic branches and damped least squares, checked by FK), an
// IkSession following a moving target, Panda from ../shared/models (KIN_MODELS_DIR) when
// present, exact error codes, transparent re-registration after an eviction, and three
// replicas behind one round_robin channel.

'use strict';

const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { after, before, describe, test } = require('node:test');

const { KinematicsClient, grpc, roundRobinServiceConfig } = require('..');
const { startServer, modelsDir } = require('../support/server');

const L1 = 0.7; // link lengths of the test arm, metres
const L2 = 0.4;
const TOL = 1e-9;

// The planar 2-link arm as URDF text: base -> link1 (theta1 about z) -> link2 (theta2 about z,
// L1 along x) -> tip (fixed, L2 along x).
const TWO_LINK_URDF = `<?xml version="1.0"?>
<robot name="two_link_urdf">
  <link name="base"/><link name="link1"/><link name="link2"/><link name="tip"/>
  <joint name="theta1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/>
  </joint>
  <joint name="theta2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="${L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="${L2} 0 0"/>
  </joint>
</robot>
`;

// The same arm as a kinematics.v1.Skeleton message (unbounded joints).
const TWO_LINK_SKELETON = {
  name: 'two_link_message',
  frames: [
    { name: 'base' },
    { name: 'link1', parent: 'base', joint_name: 'theta1', type: 'JOINT_TYPE_REVOLUTE',
      axis: { x: 0, y: 0, z: 1 } },
    { name: 'link2', parent: 'link1', joint_name: 'theta2', type: 'JOINT_TYPE_REVOLUTE',
      position: { x: L1, y: 0, z: 0 }, axis: { x: 0, y: 0, z: 1 } },
    { name: 'tip', parent: 'link2', type: 'JOINT_TYPE_FIXED', position: { x: L2, y: 0, z: 0 } },
  ],
};

// The lecture's closed form: tip position of the planar 2-link arm.
function tipOf(q1, q2) {
  return [L1 * Math.cos(q1) + L2 * Math.cos(q1 + q2), L1 * Math.sin(q1) + L2 * Math.sin(q1 + q2)];
}

function assertNear(actual, expected, tol, what) {
  assert.ok(Math.abs(actual - expected) <= tol,
    `${what}: got ${actual}, expected ${expected} (tolerance ${tol})`);
}

// Wraps an angle to (-pi, pi].
function wrap(a) {
  return Math.atan2(Math.sin(a), Math.cos(a));
}

// Rejects with the gRPC error of `promise`, asserting its exact code.
async function assertCode(promise, code, detailsPart) {
  await assert.rejects(promise, (err) => {
    assert.equal(err.code, code, `expected gRPC code ${code}, got ${err.code}: ${err.details}`);
    if (detailsPart) assert.ok(err.details.includes(detailsPart), err.details);
    return true;
  });
}

describe('kinematics service from Node.js', () => {
  let server;
  let client;

  before(async () => {
    server = await startServer();
    client = new KinematicsClient(server.address, { deadlineMs: 10000 });
  });

  after(async () => {
    if (client) client.close();
    if (server) {
      const exit = await server.stop();
      assert.deepEqual(exit, { code: 0, signal: null }, `server exit on SIGTERM\n${server.log()}`);
    }
  });

  test('health is SERVING', async () => {
    assert.equal(await client.health(), 'SERVING');
  });

  test('registering a URDF returns a content-hash id, the same on the second call', async () => {
    const first = await client.registerUrdf(TWO_LINK_URDF);
    assert.match(first.info.skeleton_id, /^[0-9a-f]{64}$/);
    assert.equal(first.info.name, 'two_link_urdf');
    assert.equal(first.info.nq, 2);
    assert.equal(first.info.nv, 2);
    assert.deepEqual(first.info.joint_names, ['theta1', 'theta2']);
    assertNear(first.info.lower[0], -3.14159, 1e-12, 'lower[0]');
    const second = await client.registerUrdf(TWO_LINK_URDF);
    assert.equal(second.info.skeleton_id, first.info.skeleton_id);
    assert.equal(second.already_registered, true);
  });

  test('FK of the URDF arm equals the closed form for a batch of configurations', async () => {
    const { info } = await client.registerUrdf(TWO_LINK_URDF);
    const qs = [[0, 0], [0.5, 0.5], [-1.2, 2.0], [3.0, -2.5], [Math.PI / 2, -Math.PI / 2]];
    const fk = await client.forwardKinematics({
      skeleton_id: info.skeleton_id, configurations: qs.flat(), frames: ['tip'],
    });
    assert.equal(fk.num_configurations, qs.length);
    assert.equal(fk.pose_size, 7);
    assert.deepEqual(fk.frames, ['tip']);
    assert.equal(fk.poses.length, qs.length * 7);
    qs.forEach(([q1, q2], i) => {
      const [x, y] = tipOf(q1, q2);
      const pose = fk.poses.slice(7 * i, 7 * i + 7);
      assertNear(pose[0], x, TOL, `x of q=${qs[i]}`);
      assertNear(pose[1], y, TOL, `y of q=${qs[i]}`);
      assertNear(pose[2], 0, TOL, `z of q=${qs[i]}`);
      // Rotation about z by q1 + q2: (w, x, y, z) = (cos(a/2), 0, 0, sin(a/2)) up to sign.
      const a = q1 + q2;
      const sign = Math.sign(pose[3] * Math.cos(a / 2) + pose[6] * Math.sin(a / 2)) || 1;
      assertNear(sign * pose[3], Math.cos(a / 2), TOL, 'qw');
      assertNear(pose[4], 0, TOL, 'qx');
      assertNear(pose[5], 0, TOL, 'qy');
      assertNear(sign * pose[6], Math.sin(a / 2), TOL, 'qz');
    });
  });

  test('a skeleton message and the URDF of the same arm agree; Jacobian = closed form',
    async () => {
      const { info } = await client.registerSkeleton(TWO_LINK_SKELETON);
      assert.match(info.skeleton_id, /^[0-9a-f]{64}$/);
      assert.equal(info.nq, 2);
      assert.equal(info.lower[0], -Infinity);
      const q = [0.3, 1.1];
      const fk = await client.forwardKinematics({
        skeleton_id: info.skeleton_id, configurations: q, frames: ['tip'],
      });
      const [x, y] = tipOf(...q);
      assertNear(fk.poses[0], x, TOL, 'x');
      assertNear(fk.poses[1], y, TOL, 'y');

      const jac = await client.computeJacobian({
        skeleton_id: info.skeleton_id, configuration: q, frame: 'tip',
      });
      assert.equal(jac.rows, 6);
      assert.equal(jac.cols, 2);
      const s1 = Math.sin(q[0]);
      const c1 = Math.cos(q[0]);
      const s12 = Math.sin(q[0] + q[1]);
      const c12 = Math.cos(q[0] + q[1]);
      const expected = [
        -L1 * s1 - L2 * s12, -L2 * s12, // vx
        L1 * c1 + L2 * c12, L2 * c12, //   vy
        0, 0, //                           vz
        0, 0, //                           wx
        0, 0, //                           wy
        1, 1, //                           wz
      ];
      expected.forEach((v, i) => assertNear(jac.jacobian[i], v, TOL, `J[${i}]`));
    });

  test('inline skeleton FK needs no registration and reports its id', async () => {
    const { info } = await client.registerSkeleton(TWO_LINK_SKELETON);
    const fk = await client.forwardKinematics({
      inline_skeleton: { skeleton: TWO_LINK_SKELETON }, configurations: [0, 0], frames: ['tip'],
    });
    assert.equal(fk.skeleton_id, info.skeleton_id);
    assertNear(fk.poses[0], L1 + L2, TOL, 'x');
  });

  test('IK analytic_2link returns both elbow branches of the closed form', async () => {
    const { info } = await client.registerUrdf(TWO_LINK_URDF);
    const target = [0.6, 0.5];
    const r2 = target[0] ** 2 + target[1] ** 2;
    const c2 = (r2 - L1 * L1 - L2 * L2) / (2 * L1 * L2); // Al-Kashi
    const expectedQ2 = [Math.acos(c2), -Math.acos(c2)];
    const res = await client.solveIk({
      skeleton_id: info.skeleton_id,
      options: { method: 'IK_METHOD_ANALYTIC_2LINK' },
      problems: [{
        seed: [0.1, 0.5],
        targets: [{ frame: 'tip', position: { x: target[0], y: target[1], z: 0 } }],
      }],
    });
    assert.equal(res.results.length, 1);
    const result = res.results[0];
    assert.equal(result.converged, true);
    assert.equal(result.method, 'IK_METHOD_ANALYTIC_2LINK');
    assert.equal(result.branches.length, 2);
    const got = result.branches.map((b) => wrap(b.values[1])).sort((a, b) => a - b);
    const want = expectedQ2.slice().sort((a, b) => a - b);
    got.forEach((v, i) => assertNear(v, want[i], 1e-9, `branch q2[${i}]`));
    // The seed has a positive elbow: the returned branch is the positive one.
    assertNear(wrap(result.configuration[1]), expectedQ2[0], 1e-9, 'returned q2');
    for (const b of result.branches) {
      const [x, y] = tipOf(b.values[0], b.values[1]);
      assertNear(x, target[0], 1e-9, 'branch x');
      assertNear(y, target[1], 1e-9, 'branch y');
    }
  });

  test('IK damped least squares: a batch of reachable targets, checked by FK', async () => {
    const { info } = await client.registerUrdf(TWO_LINK_URDF);
    const goals = [[0.5, 0.6], [-0.3, 0.8], [0.9, -0.2]];
    const res = await client.solveIk({
      skeleton_id: info.skeleton_id,
      options: { method: 'IK_METHOD_DAMPED_LEAST_SQUARES', position_tolerance: 1e-8,
                 random_seed: '7' },
      problems: goals.map(([x, y]) => ({
        seed: [0.2, 0.4], targets: [{ frame: 'tip', position: { x, y, z: 0 } }],
      })),
    });
    assert.equal(res.results.length, goals.length);
    res.results.forEach((r, i) => {
      assert.equal(r.converged, true, `goal ${goals[i]}: ${JSON.stringify(r)}`);
      assert.equal(r.stop_reason, 'STOP_REASON_CONVERGED');
      assert.ok(r.position_error <= 1e-8, `position_error ${r.position_error}`);
      const [x, y] = tipOf(r.configuration[0], r.configuration[1]);
      assertNear(x, goals[i][0], 1e-7, 'x');
      assertNear(y, goals[i][1], 1e-7, 'y');
    });
    // An unreachable target is an OK answer with converged = false.
    const far = await client.solveIk({
      skeleton_id: info.skeleton_id,
      options: { method: 'IK_METHOD_DAMPED_LEAST_SQUARES', max_iterations: 200,
                 restarts: { value: false } },
      problems: [{ targets: [{ frame: 'tip', position: { x: 5, y: 0, z: 0 } }] }],
    });
    assert.equal(far.results[0].converged, false);
  });

  test('IkSession follows a moving target with one answer per request, no jumps', async () => {
    const { info } = await client.registerUrdf(TWO_LINK_URDF);
    const session = await client.openIkSession({
      skeleton_id: info.skeleton_id,
      options: { position_tolerance: 1e-8 },
      seed: [0.3, 0.8],
    }, { deadlineMs: 20000 });
    assert.equal(session.info.skeleton_id, info.skeleton_id);
    assert.equal(session.info.nq, 2);
    let previous = null;
    const steps = 40;
    for (let k = 0; k < steps; ++k) {
      // A circle of radius 0.15 around (0.6, 0.4), reachable everywhere.
      const a = (2 * Math.PI * k) / steps;
      const goal = [0.6 + 0.15 * Math.cos(a), 0.4 + 0.15 * Math.sin(a)];
      const response = await session.solve({
        sequence: String(1000 + k),
        targets: [{ frame: 'tip', position: { x: goal[0], y: goal[1], z: 0 } }],
      });
      assert.equal(response.sequence, String(1000 + k));
      const r = response.result;
      assert.equal(r.converged, true, `step ${k}: ${JSON.stringify(r)}`);
      const [x, y] = tipOf(r.configuration[0], r.configuration[1]);
      assertNear(x, goal[0], 1e-7, `step ${k} x`);
      assertNear(y, goal[1], 1e-7, `step ${k} y`);
      // Continuity: consecutive targets are ~2.4 cm apart; the joints move little and the
      // elbow stays on the seed's side (q2 > 0).
      assert.ok(wrap(r.configuration[1]) > 0, `step ${k}: elbow flipped: ${r.configuration}`);
      if (previous) {
        const jump = Math.max(...r.configuration.map((v, i) => Math.abs(wrap(v - previous[i]))));
        assert.ok(jump < 0.2, `step ${k}: joint jump ${jump} rad`);
      }
      previous = r.configuration;
    }
    const status = await session.close();
    assert.equal(status.code, grpc.status.OK);
  });

  test('Panda URDF from the shared models: FK at zero and IK of a reachable pose',
    async (t) => {
      const file = path.join(modelsDir(), 'urdf', 'panda.urdf');
      if (!fs.existsSync(file)) {
        t.skip(`${file} absent (set KIN_MODELS_DIR)`);
        return;
      }
      const { info } = await client.registerUrdf(fs.readFileSync(file, 'utf8'));
      assert.equal(info.name, 'panda');
      assert.equal(info.nq, 8); // 7 arm joints + 1 finger (the second finger mimics it)
      const zero = new Array(info.nq).fill(0);
      const fk = await client.forwardKinematics({
        skeleton_id: info.skeleton_id, configurations: zero, frames: ['panda_link8'],
      });
      // Franka's published kinematics at q = 0: flange at (a7, 0, d1 + d3 + d5 - d_F) =
      // (0.088, 0, 0.333 + 0.316 + 0.384 - 0.107), z axis pointing down (180 deg about x).
      assertNear(fk.poses[0], 0.088, 1e-9, 'x');
      assertNear(fk.poses[1], 0, 1e-9, 'y');
      assertNear(fk.poses[2], 0.926, 1e-9, 'z');
      assertNear(Math.abs(fk.poses[4]), 1, 1e-9, '|qx|');

      // A pose reached by a known configuration: IK from another seed must reach it.
      const qGoal = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5, 0.02];
      const goal = await client.forwardKinematics({
        skeleton_id: info.skeleton_id, configurations: qGoal, frames: ['panda_link8'],
      });
      const p = goal.poses;
      const res = await client.solveIk({
        skeleton_id: info.skeleton_id,
        options: { method: 'IK_METHOD_DAMPED_LEAST_SQUARES', random_seed: '1',
                   timeout_ms: 1000 },
        problems: [{
          seed: [0, 0, 0, -1.5, 0, 1.5, 0, 0],
          targets: [{
            frame: 'panda_link8',
            position: { x: p[0], y: p[1], z: p[2] },
            orientation: { w: p[3], x: p[4], y: p[5], z: p[6] },
          }],
        }],
      });
      const r = res.results[0];
      assert.equal(r.converged, true, JSON.stringify(r));
      const check = await client.forwardKinematics({
        skeleton_id: info.skeleton_id, configurations: r.configuration, frames: ['panda_link8'],
      });
      for (let i = 0; i < 3; ++i) assertNear(check.poses[i], p[i], 1e-5, `position[${i}]`);
      // Same orientation: |<q_goal, q_reached>| = 1.
      const dot = [3, 4, 5, 6].reduce((s, i) => s + check.poses[i] * p[i], 0);
      assertNear(Math.abs(dot), 1, 1e-8, '|<q, q_goal>|');
    });

  test('errors carry the exact gRPC codes', async () => {
    await assertCode(
      client.forwardKinematics({ skeleton_id: 'ab'.repeat(32), configurations: [0, 0] }),
      grpc.status.NOT_FOUND, 'is not registered');
    const { info } = await client.registerUrdf(TWO_LINK_URDF);
    await assertCode(
      client.forwardKinematics({ skeleton_id: info.skeleton_id, configurations: [0, 0, 0] }),
      grpc.status.INVALID_ARGUMENT);
    await assertCode(
      client.forwardKinematics({ skeleton_id: info.skeleton_id, configurations: [0, 0],
                                 frames: ['no_such_frame'] }),
      grpc.status.NOT_FOUND, 'no_such_frame');
    await assertCode(client.registerUrdf('<robot name="broken">'), grpc.status.INVALID_ARGUMENT);
  });

  test('describeChain, interpolate, computeCartesianPath and playMotion wrap their RPCs',
    async (t) => {
      // The preloaded UR5 sample (its id is a content hash, the same on every server).
      const ur5 = '15b22eaf12419cd99bc173a019575eaa7abff4dd3cdc2e393f49a90f252b4714';
      const chain = await client.describeChain({ skeleton_id: ur5, tip: 'tool0' });
      assert.equal(chain.geometry, 'CHAIN_GEOMETRY_THREE_PARALLEL');
      assert.equal(chain.max_solutions, 8);
      const { info } = await client.registerUrdf(TWO_LINK_URDF);
      const interp = await client.interpolate({ skeleton_id: info.skeleton_id,
        sample_times: [0.5],
        keyframes: [{ time: 0, configuration: [0, 0] }, { time: 1, configuration: [1, -1] }] });
      assert.equal(interp.count, 1);
      assertNear(interp.positions[0], 0.5, 1e-12, 'q0(0.5)');
      assertNear(interp.positions[1], -0.5, 1e-12, 'q1(0.5)');
      const [x, y] = tipOf(0.3, 0.8);
      const cpath = await client.computeCartesianPath({ skeleton_id: info.skeleton_id,
        frame: 'tip', start: [0.3, 0.8], constrain_orientation: { value: false },
        waypoints: [{ position: { x: x - 0.05, y, z: 0 }, orientation: { w: 1 } }] });
      assert.equal(cpath.stop, 'CARTESIAN_PATH_STOP_COMPLETED');
      assert.equal(cpath.fraction, 1);
      const bvh = path.join(modelsDir(), 'bvh', 'cmu_131_01.bvh');
      if (!fs.existsSync(bvh)) {
        t.skip(`${bvh} absent (set KIN_MODELS_DIR)`);
        return;
      }
      const motion = await client.playMotion({ bvh: fs.readFileSync(bvh, 'utf8'), bvh_scale: 0.01,
        frames: ['Hips'], frame_count: 3 });
      assert.deepEqual(motion.motion_frames, [0, 1, 2]);
      assert.equal(motion.poses.length, 3 * 7);
    });
});

describe('transparent re-registration after an eviction', () => {
  let server;
  let client;

  before(async () => {
    // A cache of one skeleton: registering a second evicts the first.
    server = await startServer(['--max_skeletons=1', '--preload_samples=false']);
    client = new KinematicsClient(server.address);
  });

  after(async () => {
    if (client) client.close();
    if (server) {
      const exit = await server.stop();
      assert.deepEqual(exit, { code: 0, signal: null }, server.log());
    }
  });

  test('FK on an evicted id re-registers and succeeds', async () => {
    const a = await client.registerUrdf(TWO_LINK_URDF);
    const b = await client.registerSkeleton(TWO_LINK_SKELETON);
    assert.notEqual(a.info.skeleton_id, b.info.skeleton_id);
    // Another client that never registered `a` sees NOT_FOUND.
    const stranger = new KinematicsClient(server.address);
    await assertCode(
      stranger.forwardKinematics({ skeleton_id: a.info.skeleton_id, configurations: [0, 0] }),
      grpc.status.NOT_FOUND, 'is not registered');
    stranger.close();
    const fk = await client.forwardKinematics({
      skeleton_id: a.info.skeleton_id, configurations: [0.5, 0.5], frames: ['tip'],
    });
    const [x, y] = tipOf(0.5, 0.5);
    assertNear(fk.poses[0], x, TOL, 'x');
    assertNear(fk.poses[1], y, TOL, 'y');
    assert.equal(client.reregistrations, 1);
  });
});

describe('three replicas behind one round_robin channel', () => {
  const servers = [];
  let client;

  before(async () => {
    for (let i = 0; i < 3; ++i) servers.push(await startServer(['--preload_samples=false']));
    const target = `ipv4:${servers.map((s) => s.address).join(',')}`;
    client = new KinematicsClient(target, {
      channelOptions: { 'grpc.service_config': roundRobinServiceConfig() },
    });
  });

  after(async () => {
    if (client) client.close();
    for (const s of servers) {
      const exit = await s.stop();
      assert.deepEqual(exit, { code: 0, signal: null }, s.log());
    }
  });

  test('registered once, 60 FK calls succeed and every replica ends up with the same id',
    async () => {
      const { info } = await client.registerUrdf(TWO_LINK_URDF);
      for (let k = 0; k < 60; ++k) {
        const q = [0.05 * k, 1 - 0.03 * k];
        const fk = await client.forwardKinematics({
          skeleton_id: info.skeleton_id, configurations: q, frames: ['tip'],
        });
        const [x, y] = tipOf(...q);
        assertNear(fk.poses[0], x, TOL, `call ${k} x`);
        assertNear(fk.poses[1], y, TOL, `call ${k} y`);
      }
      assert.ok(client.reregistrations >= 1, `re-registrations: ${client.reregistrations}`);
      for (const s of servers) {
        const direct = new KinematicsClient(s.address, { reregister: false });
        const got = await direct.getSkeleton(info.skeleton_id);
        assert.equal(got.info.skeleton_id, info.skeleton_id);
        direct.close();
      }
    });
});
