// SPDX-License-Identifier: Apache-2.0
// ?selftest=1: drives the viewer the way a person would (load a sample, move sliders, drag the IK
// target, play and scrub a BVH clip, start a load while another is in flight) and writes what it measured as JSON into <pre id="selftest">, then
// sets document.title to "selftest: done" (or "selftest: failed: ..."). It judges nothing: the
// driver (web/viewer/tests/selftest_driver.py) compares the numbers with closed forms.
// ?pause=1 additionally stops at each checkpoint (title "selftest: checkpoint NAME") until the
// driver sets window.__selftestResume = NAME, so that it can take a screenshot there (and choose
// a file in the file input at the checkpoints "upload" and, with ?robot=1, "robot-upload").

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

// Known "ready" poses (radians) of the robots in ../shared/models; other robots: every slider at
// 30 % of its range.
const READY = {
  panda: { panda_joint1: 0.4, panda_joint2: -0.6, panda_joint3: 0, panda_joint4: -2.3, panda_joint5: 0,
    panda_joint6: 1.7, panda_joint7: 0.785, panda_finger_joint1: 0.03 },
  ur5: { shoulder_pan_joint: 0.4, shoulder_lift_joint: -1.1, elbow_joint: 1.5, wrist_1_joint: -1.9,
    wrist_2_joint: -1.57, wrist_3_joint: 0 },
};
const TIPS = ['panda_hand_tcp', 'panda_link8', 'tool0', 'ee_link'];

async function robotPicture(v) {
  const pose = READY[v.S.info && v.S.info.name] || {};
  for (const jt of v.S.joints) {
    if (!jt.input) continue;
    const lo = Number(jt.input.min);
    const hi = Number(jt.input.max);
    v.setSlider(jt.name, jt.name in pose ? pose[jt.name] : lo + 0.3 * (hi - lo));
  }
  const tip = TIPS.find((f) => v.S.index.has(f));
  if (tip) {
    const sel = document.getElementById('tip');
    sel.value = tip;
    sel.dispatchEvent(new Event('change'));
  }
  await v.waitIdle();
  v.fitView();
  v.setIk(true);
  const p = v.tipPosition();
  if (p) await v.dragTarget([p[0] + 0.06 * v.S.extent, p[1] - 0.04 * v.S.extent, p[2] + 0.03 * v.S.extent]);
}

export async function runSelfTest(v, params) {
  const pause = params.get('pause') === '1';
  const out = document.getElementById('selftest');
  const R = { ok: false, checkpoints: [], errors: window.__viewerErrors, marks: {} };
  const mark = (name) => { R.marks[name] = Math.round(performance.now()); };
  mark('selftest');
  const publish = () => { out.textContent = JSON.stringify(R); };

  async function settle() {
    await v.waitIdle();
    await v.rendered();
  }

  async function checkpoint(name, extra = {}) {
    await settle();
    R.checkpoints.push({ name, rect: rectOf(v.canvasRect()), ...extra });
    publish();
    document.title = `selftest: checkpoint ${name}`;
    if (!pause) return;
    for (let t = 0; t < 30000 && window.__selftestResume !== name; t += 20) await sleep(20);
  }

  const rectOf = (r) => ({ left: r.left, top: r.top, width: r.width, height: r.height });
  const snapshot = () => {
    const tip = v.tipPosition();
    return { q: v.S.q.slice(), tip, page: tip && v.pageOf(tip), tipFrame: v.S.tip };
  };

  try {
    document.title = 'selftest: running';
    R.devicePixelRatio = window.devicePixelRatio || 1;
    R.serverVersion = v.S.serverInfo && v.S.serverInfo.version;

    // 1. The planar 2-link arm: register, draw at q = 0.
    await v.rendered();
    mark('firstFrame');
    const reg = await v.loadSample('planar_2link.urdf');
    R.arm = {
      id: reg.id,
      nq: v.S.info.nq,
      joints: v.S.joints.map((j) => j.name),
      frames: v.S.frames.map((f) => f.name),
      sliders: document.querySelectorAll('#joints input[type=range]').length,
    };
    await settle();
    mark('armLoaded');
    R.arm.before = snapshot();
    await checkpoint('arm0');

    // 2. Sliders moved as a person would (input events), FK + Jacobian redrawn.
    v.setSlider('theta1', 0.5);
    v.setSlider('theta2', 0.3);
    await settle();
    R.arm.after = snapshot();
    R.arm.manipulability = v.S.manip && { w: v.S.manip.w, taskRows: v.S.manip.taskRows, axes: v.S.manip.axes };
    await checkpoint('arm1');

    // 2b. The zero button, then the sliders again.
    document.getElementById('zero').click();
    await settle();
    R.arm.zeroed = snapshot();
    v.setSlider('theta1', 0.5);
    v.setSlider('theta2', 0.3);
    await settle();

    // 3. The IK target dragged to (1.2, 0.5, 0): SolveIk seeded with the current q.
    v.setIk(true);
    await v.dragTarget([1.2, 0.5, 0]);
    await settle();
    R.ik = { goal: [1.2, 0.5, 0], result: v.S.ik, ...snapshot() };

    // 3b. With the driver (pause=1): a real mouse drag of the gizmo's X arrow (TransformControls
    // -> SolveIk while dragging). Without it nothing moves and the driver checks nothing here.
    if (pause) {
      const solves = v.stats.countByMethod.SolveIk || 0;
      const from = v.targetPosition();
      await checkpoint('drag', v.gizmoHandle());
      await settle();
      R.drag = { from, to: v.targetPosition(), solves: (v.stats.countByMethod.SolveIk || 0) - solves,
        result: v.S.ik, ...snapshot() };
    }
    v.setIk(false);

    // 4. The BVH walk: register (cm -> m), PlayMotion, scrub to frame 30.
    document.getElementById('bvh-scale').value = '0.01';
    const breg = await v.loadSample('walk_cycle.bvh');
    const m = v.S.motion;
    R.bvh = {
      id: breg.id,
      nq: v.S.info.nq,
      up: v.S.up,
      frames: v.S.frames.length,
      motion: m && {
        skeletonId: m.skeletonId, clipFrames: m.clipFrames, count: m.count,
        frameTime: m.frameTime, poseFrames: m.names.length, configs: !!m.configs,
      },
    };
    if (m) {
      // Play for a moment (the Play button, real time), then pause.
      const play = document.getElementById('play');
      const timeline = document.getElementById('timeline');
      play.click();
      const t = performance.now();
      while (performance.now() - t < 5000 && Number(timeline.value) < 3) await sleep(20);
      R.bvh.played = { frame: Number(timeline.value), ms: performance.now() - t, label: play.textContent };
      play.click();
      await settle();
      const k = Math.min(30, m.count - 1);
      await v.seekMotion(k);
      await settle();
      const ti = m.names.indexOf(v.S.tip);
      const o = (k * m.names.length + ti) * m.poseSize;
      R.bvh.seek = { frame: k, playMotionTip: m.poses.slice(o, o + 3), ...snapshot() };
      R.bvh.manipulability = v.S.manip && { w: v.S.manip.w, taskRows: v.S.manip.taskRows };
    }
    v.setIk(true);

    // 4b. Two loads racing, while the walk plays: the walk again, and once its clip is being
    // fetched (the first PlayMotion answered, the next chunk and EditMotion to come), the planar
    // arm, which commits first. The later load must win: the walk's steps still in flight must
    // not rebuild the page nor attach its clip, and playback stops.
    const play = document.getElementById('play');
    if (v.S.motion) play.click();
    const playMotions = () => v.stats.countByMethod.PlayMotion || 0;
    const pm = playMotions();
    const racing = [v.loadSample('walk_cycle.bvh')];
    for (let t = 0; t < 10000 && playMotions() === pm; t += 2) await sleep(2);
    racing.push(v.loadSample('planar_2link.urdf'));
    const settled = await Promise.allSettled(racing);
    await settle();
    R.race = {
      outcomes: settled.map((o) => (o.status === 'fulfilled' ? 'ok' : (o.reason && o.reason.name) || 'rejected')),
      name: v.S.info && v.S.info.name, nq: v.S.info && v.S.info.nq,
      sliders: document.querySelectorAll('#joints input[type=range]').length,
      frames: v.S.frames.length, motion: !!v.S.motion, playing: v.S.playing, playDisabled: play.disabled,
      ...snapshot(),
    };
    // Some time for a stale step to land, had one escaped.
    await sleep(300);
    await settle();
    R.race.later = { name: v.S.info && v.S.info.name, sliders: document.querySelectorAll('#joints input[type=range]').length,
      motion: !!v.S.motion, ...snapshot() };

    // 5. With the driver: a file chosen in the file input (samples/two_arm.urdf) while the walk
    // plays.
    if (pause) {
      await v.loadSample('walk_cycle.bvh');
      play.click();
      await sleep(100);
      const before = v.S.id;
      const playingBefore = v.S.playing;
      await checkpoint('upload');
      for (let t = 0; t < 20000 && (v.S.id === before || !v.S.info || v.S.info.name !== 'two_arm'); t += 20) {
        await sleep(20);
      }
      await settle();
      R.upload = { id: v.S.id, name: v.S.info && v.S.info.name, nq: v.S.info && v.S.info.nq,
        sliders: document.querySelectorAll('#joints input[type=range]').length,
        frames: v.S.frames.length, tip: v.tipPosition(), tipFrame: v.S.tip,
        playingBefore, playing: v.S.playing, motion: !!v.S.motion };
      // Back to the walk for the final picture.
      await v.loadSample('walk_cycle.bvh');
      await v.seekMotion(Math.min(30, v.S.motion.count - 1));
      v.setIk(true);
    }
    await checkpoint('bvh');

    // 6. With the driver and ?robot=1: the robot it puts in the file input (e.g. the Panda), in a
    // pose, with the IK target on (moved a little, SolveIk) and the manipulability ellipsoid: the
    // README's picture.
    if (pause && params.get('robot') === '1') {
      const before = v.S.id;
      await checkpoint('robot-upload');
      for (let t = 0; t < 20000 && v.S.id === before; t += 20) await sleep(20);
      await settle();
      await robotPicture(v);
      await settle();
      R.robot = { name: v.S.info && v.S.info.name, nq: v.S.info && v.S.info.nq, result: v.S.ik,
        manipulability: v.S.manip && { w: v.S.manip.w, taskRows: v.S.manip.taskRows }, ...snapshot() };
      await checkpoint('robot');
    }
    // An unknown id: the HTTP error contract as the page sees it (status, {code, message}).
    try {
      await v.call('GetSkeleton', { skeletonId: 'f'.repeat(64) });
      R.notFound = { thrown: false };
    } catch (e) {
      R.notFound = { thrown: true, httpStatus: e.httpStatus, code: e.code, message: e.grpcMessage };
    }

    // Round trips as the page sees them: 20 sequential ForwardKinematics calls.
    const times = [];
    for (let i = 0; i < 20; i++) {
      const t = performance.now();
      await v.call('ForwardKinematics', { skeletonId: R.arm.id, configurations: [0.1 * i, 0.3] });
      times.push(performance.now() - t);
    }
    times.sort((a, b) => a - b);
    R.fkRoundTripMs = { median: times[10], max: times[19] };
    R.stats = { calls: v.stats.calls, byMethodMs: v.stats.byMethod, countByMethod: v.stats.countByMethod };
    R.ok = true;
    publish();
    document.title = 'selftest: done';
  } catch (e) {
    R.failure = String((e && e.stack) || e);
    publish();
    document.title = `selftest: failed: ${e && e.message}`;
  }
}
