// SPDX-License-Identifier: Apache-2.0
// Kinematics viewer: draws a registered skeleton from ForwardKinematics, drives it with joint
// sliders, an IK target gizmo (SolveIk), BVH playback (PlayMotion) and shows the tip's
// manipulability (ComputeJacobian). Every server call is POST v1/<Method>, relative to the page.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TransformControls } from 'three/addons/controls/TransformControls.js';
import { call, num, nums, stats } from './api.js';
import { manipulability, positionRank } from './linalg.js';
import { runSelfTest } from './selftest.js';

const $ = (id) => document.getElementById(id);

const JOINT_TYPES = ['UNSPECIFIED', 'FIXED', 'REVOLUTE', 'PRISMATIC', 'BALL', 'FREE'];
function jointType(t) {
  if (typeof t === 'number') return JOINT_TYPES[t] || 'UNSPECIFIED';
  return String(t || 'JOINT_TYPE_UNSPECIFIED').replace('JOINT_TYPE_', '');
}

export const TIP_COLOR = 0xff8800;
export const TARGET_COLOR = 0x39d0ff;

// ---------------------------------------------------------------------------------------------
// State
// ---------------------------------------------------------------------------------------------

const S = {
  serverInfo: null,
  id: '',
  info: null, // SkeletonInfo (camelCase)
  frames: [], // [{name, parent}] in the server's order
  index: new Map(), // frame name -> index in S.frames
  q: [],
  joints: [], // [{name, type, qi, lo, hi, continuous, input, label}]
  tip: '',
  up: 'z',
  extent: 1,
  origins: [], // current world (skeleton) position of each frame origin, [x, y, z]
  motion: null, // {names, poses, poseSize, count, frameTime, configs}
  playing: false,
  playT: 0,
  manip: null,
  wMax: 0,
  ik: null, // last IK result summary
  taskRank: new Map(), // tip frame -> rank of its position Jacobian at a generic configuration
};

// Rendering on demand: a frame is drawn when something changed (software WebGL is not cheap).
let needsRender = true;
export function redraw() {
  needsRender = true;
}

// ---------------------------------------------------------------------------------------------
// Scene
// ---------------------------------------------------------------------------------------------

const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2126);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(3, 5, 4);
scene.add(sun);

const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
camera.position.set(2, 2, 3);
const orbit = new OrbitControls(camera, renderer.domElement);
orbit.enableDamping = false;
orbit.addEventListener('change', redraw);

let grid = new THREE.GridHelper(4, 20, 0x56606b, 0x353c44);
scene.add(grid);

// Everything of the skeleton lives in skelRoot, whose local coordinates are the skeleton's world
// frame; its rotation maps the skeleton's up axis onto three.js's +y.
const skelRoot = new THREE.Group();
scene.add(skelRoot);

const boneMaterial = new THREE.MeshStandardMaterial({ color: 0xc8d0da, roughness: 0.6 });
const jointMaterial = new THREE.MeshStandardMaterial({ color: 0x8a96a3, roughness: 0.5 });
const cylinder = new THREE.CylinderGeometry(1, 1, 1, 12);
const ball = new THREE.SphereGeometry(1, 16, 12);
const tipMarker = new THREE.Mesh(ball, new THREE.MeshBasicMaterial({
  color: TIP_COLOR, depthTest: false, transparent: true, opacity: 1,
}));
tipMarker.renderOrder = 10;
tipMarker.visible = false;
skelRoot.add(tipMarker);

const ellipsoid = new THREE.Mesh(ball, new THREE.MeshStandardMaterial({
  color: 0x44dd66, transparent: true, opacity: 0.35, depthWrite: false, roughness: 0.8,
}));
ellipsoid.visible = false;
skelRoot.add(ellipsoid);

const target = new THREE.Mesh(ball, new THREE.MeshStandardMaterial({
  color: TARGET_COLOR, transparent: true, opacity: 0.75, roughness: 0.3,
}));
target.visible = false;
skelRoot.add(target);

const gizmo = new TransformControls(camera, renderer.domElement);
gizmo.setMode('translate');
gizmo.addEventListener('dragging-changed', (e) => { orbit.enabled = !e.value; });
gizmo.addEventListener('objectChange', () => requestIk(target.position));
gizmo.addEventListener('change', redraw);
const gizmoHelper = gizmo.getHelper();
scene.add(gizmoHelper);

let drawn = null; // {axes: [AxesHelper], bones: [{mesh, a, b}], dots: [Mesh]}

function clearDrawing() {
  if (!drawn) return;
  for (const o of [...drawn.axes, ...drawn.bones.map((b) => b.mesh), ...drawn.dots]) {
    skelRoot.remove(o);
    if (o.geometry && o.geometry !== cylinder && o.geometry !== ball) o.geometry.dispose();
  }
  drawn = null;
}

function buildDrawing() {
  clearDrawing();
  const e = S.extent;
  drawn = { axes: [], bones: [], dots: [] };
  S.frames.forEach((f, i) => {
    // BVH channel chains name their inner frames "<joint>:<channel>": axes only on the bone.
    const axes = new THREE.AxesHelper(1);
    axes.scale.setScalar(f.name.includes(':') ? 0 : 0.12 * e);
    axes.visible = $('show-axes').checked;
    axes.userData.frame = f.name;
    skelRoot.add(axes);
    drawn.axes.push(axes);
    const p = S.index.get(f.parent);
    if (p !== undefined) {
      const mesh = new THREE.Mesh(cylinder, boneMaterial);
      skelRoot.add(mesh);
      drawn.bones.push({ mesh, a: p, b: i });
    }
    const dot = new THREE.Mesh(ball, jointMaterial);
    dot.scale.setScalar(0.022 * e);
    skelRoot.add(dot);
    drawn.dots.push(dot);
  });
  tipMarker.scale.setScalar(0.035 * e);
  target.scale.setScalar(0.05 * e);
  gizmo.size = 0.8;
}

const _up = new THREE.Vector3(0, 1, 0);
const _dir = new THREE.Vector3();

// poses: flat [frames][poseSize] for the frame names `names`, skeleton world coordinates.
function applyPoses(names, poses, poseSize) {
  if (!drawn) return;
  names.forEach((name, k) => {
    const i = S.index.get(name);
    if (i === undefined) return;
    const o = k * poseSize;
    const axes = drawn.axes[i];
    if (poseSize === 16) {
      const m = new THREE.Matrix4().fromArray(poses.slice(o, o + 16)).transpose();
      m.decompose(axes.position, axes.quaternion, new THREE.Vector3());
    } else {
      axes.position.set(poses[o], poses[o + 1], poses[o + 2]);
      axes.quaternion.set(poses[o + 4], poses[o + 5], poses[o + 6], poses[o + 3]);
    }
    S.origins[i] = [axes.position.x, axes.position.y, axes.position.z];
    drawn.dots[i].position.copy(axes.position);
  });
  const r = 0.012 * S.extent;
  for (const b of drawn.bones) {
    const pa = drawn.axes[b.a].position;
    const pb = drawn.axes[b.b].position;
    _dir.subVectors(pb, pa);
    const len = _dir.length();
    b.mesh.visible = len > 1e-9;
    if (!b.mesh.visible) continue;
    b.mesh.position.copy(pa).addScaledVector(_dir, 0.5);
    b.mesh.quaternion.setFromUnitVectors(_up, _dir.normalize());
    b.mesh.scale.set(r, len, r);
  }
  placeTipMarker();
  redraw();
}

function tipIndex() {
  return S.index.get(S.tip);
}

function placeTipMarker() {
  const i = tipIndex();
  if (!drawn || i === undefined) {
    tipMarker.visible = false;
    return;
  }
  tipMarker.visible = true;
  tipMarker.position.copy(drawn.axes[i].position);
  ellipsoid.position.copy(tipMarker.position);
}

function setUp(up) {
  S.up = up;
  skelRoot.quaternion.identity();
  if (up === 'z') skelRoot.rotation.set(-Math.PI / 2, 0, 0);
  skelRoot.updateMatrixWorld(true);
}

// Camera and grid sized to the drawn skeleton, or to `points` (skeleton world coordinates).
function frameView(points = null) {
  if (!drawn) return;
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  skelRoot.updateMatrixWorld(true);
  if (points) for (const p of points) box.expandByPoint(skelRoot.localToWorld(v.set(p[0], p[1], p[2])));
  else for (const a of drawn.axes) box.expandByPoint(a.getWorldPosition(v));
  const center = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 0.2);
  scene.remove(grid);
  const gsize = Math.pow(10, Math.ceil(Math.log10(size * 2)));
  grid = new THREE.GridHelper(gsize, 20, 0x56606b, 0x353c44);
  grid.position.y = Math.min(0, box.min.y);
  scene.add(grid);
  orbit.target.copy(center);
  camera.position.copy(center).add(new THREE.Vector3(0.55, 0.75, 1.0).normalize().multiplyScalar(size * 1.7));
  camera.near = size / 200;
  camera.far = size * 200;
  camera.updateProjectionMatrix();
  orbit.update();
  redraw();
}

function resize() {
  const w = view.clientWidth || 1;
  const h = view.clientHeight || 1;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  redraw();
}
window.addEventListener('resize', resize);
resize();

let lastTime = performance.now();
function animate(now) {
  const dt = Math.min(0.1, (now - lastTime) / 1000);
  lastTime = now;
  if (S.playing && S.motion) {
    S.playT += dt;
    const k = Math.floor(S.playT / Math.max(1e-3, S.motion.frameTime)) % S.motion.count;
    if (k !== Number($('timeline').value)) {
      showMotionFrame(k);
      followClip(k);
    }
  }
  if (needsRender) {
    needsRender = false;
    renderer.render(scene, camera);
  }
  requestAnimationFrame(animate);
}
requestAnimationFrame(animate);

// Page (CSS pixel) coordinates of a point given in skeleton world coordinates.
export function pageOf(p) {
  const v = new THREE.Vector3(p[0], p[1], p[2]);
  skelRoot.localToWorld(v);
  v.project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
}

// ---------------------------------------------------------------------------------------------
// Status
// ---------------------------------------------------------------------------------------------

function status(text, isError = false) {
  const el = $('status');
  el.textContent = text;
  el.classList.toggle('error', isError);
  if (isError) console.warn(text);
}

function fmt(x, d = 3) {
  return Number.isFinite(x) ? x.toFixed(d) : String(x);
}

// ---------------------------------------------------------------------------------------------
// Skeleton loading
// ---------------------------------------------------------------------------------------------

// Loads are generations: every load (a registered id, a sample, a chosen file) takes the next
// number, and each of its asynchronous steps goes on only while that number is still the current
// one (`isCurrent`), so that a slower, older load (or its clip) never rebuilds the page after a
// newer one. A load reads everything it needs first and then commits the skeleton in one
// synchronous step (state, drawing, sliders, tip list), so the page is never half old, half new.
let loadGen = 0;
const loadsInFlight = new Set();

// Thrown (and ignored by the controls) when a newer load took over.
export class Superseded extends Error {
  constructor() {
    super('superseded by a newer load');
    this.name = 'Superseded';
  }
}

// Starts a new load generation: playback stops at once (the clip belongs to the old skeleton),
// in-flight IK targets are dropped. Returns a check that throws Superseded once a newer load began.
function beginLoad() {
  const gen = ++loadGen;
  stopPlayback();
  ikGoal = null;
  return () => {
    if (gen !== loadGen) throw new Superseded();
  };
}

// Runs fn(check) as the current load, tracked so that waitIdle() waits for it.
function trackLoad(fn) {
  const check = beginLoad();
  const p = (async () => fn(check))();
  const tracked = p.catch(() => {}).finally(() => loadsInFlight.delete(tracked));
  loadsInFlight.add(tracked);
  return p;
}

export function loadSkeleton(id, { up = 'auto' } = {}) {
  return trackLoad((check) => loadSkeletonIn(check, id, { up }));
}

async function loadSkeletonIn(check, id, { up = 'auto' } = {}) {
  const g = await call('GetSkeleton', { skeletonId: id });
  check();
  const info = g.info || {};
  const sid = info.skeletonId || id;
  const frames = ((g.skeleton && g.skeleton.frames) || []).map((f) => ({ name: f.name, parent: f.parent || '' }));
  const { q, joints } = jointsOf(info);
  // Rest pose first (for the extent), then the drawing at the current configuration.
  const fk = await call('ForwardKinematics', { skeletonId: sid, configurations: q });
  check();
  const poses = nums(fk.poses);
  const ps = fk.poseSize || 7;
  // Extent: the diagonal of the frame origins' bounding box (metres).
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let k = 0; k < (fk.frames || []).length; k++) {
    const o = ps === 16 ? [poses[k * ps + 3], poses[k * ps + 7], poses[k * ps + 11]] : poses.slice(k * ps, k * ps + 3);
    for (let c = 0; c < 3; c++) {
      lo[c] = Math.min(lo[c], o[c]);
      hi[c] = Math.max(hi[c], o[c]);
    }
  }
  const extent = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);

  // Commit: from here to the end of this block nothing awaits.
  stopPlayback();
  S.motion = null;
  updateMotionUi();
  S.id = sid;
  S.info = info;
  S.frames = frames;
  S.index = new Map(frames.map((f, i) => [f.name, i]));
  S.origins = frames.map(() => [0, 0, 0]);
  S.q = q;
  S.joints = joints;
  S.manip = null;
  S.ik = null;
  $('ik-status').textContent = '';
  $('manip').textContent = '';
  const bvhLike = frames.some((f) => f.name.includes(':'));
  setUp(up === 'auto' ? (bvhLike ? 'y' : 'z') : up);
  $('skel-id').value = S.id;
  // Tip: the last leaf in the server's order (the deepest end of the last chain).
  const hasChild = new Set(frames.map((f) => f.parent));
  const leaves = frames.filter((f) => !hasChild.has(f.name));
  const tipSelect = $('tip');
  tipSelect.innerHTML = '';
  for (const f of frames) {
    const o = document.createElement('option');
    o.value = f.name;
    o.textContent = f.name;
    tipSelect.appendChild(o);
  }
  S.tip = leaves.length ? leaves[leaves.length - 1].name : (frames.at(-1) || {}).name || '';
  tipSelect.value = S.tip;
  S.wMax = 0;
  S.sigmaMax = 0;
  S.taskRank = new Map();
  S.extent = extent > 1e-6 ? extent : 1;
  buildDrawing();
  buildSliders();
  applyPoses(fk.frames || [], poses, ps);
  frameView();
  $('skel-info').textContent =
    `${info.name || '(unnamed)'}: ${frames.length} frames, nq ${info.nq || 0}, nv ${info.nv || 0}, ` +
    `up +${S.up}, id ${S.id.slice(0, 12)}…`;
  setIk($('ik-on').checked);
  // End of the commit.
  await update();
  check();
  status(`loaded ${info.name || S.id}`);
}

// The joints of a SkeletonInfo and the configuration every slider starts from (0 within limits).
function jointsOf(info) {
  const names = info.jointNames || [];
  const types = info.jointTypes || [];
  const qIndex = info.jointQIndex || [];
  const vIndex = info.jointVIndex || qIndex;
  const lower = nums(info.lower);
  const upper = nums(info.upper);
  const continuous = info.jointContinuous || [];
  const nq = info.nq || 0;
  const q = new Array(nq).fill(0);
  const joints = names.map((name, j) => {
    const type = jointType(types[j]);
    const qi = qIndex[j] ?? j;
    const vi = vIndex[j] ?? qi;
    const jt = { name, type, qi, lo: lower[vi] ?? -Infinity, hi: upper[vi] ?? Infinity,
      continuous: !!continuous[j] };
    if (type === 'BALL') q[qi] = 1; // identity quaternion w
    if (type === 'FREE') q[qi + 3] = 1;
    if (type === 'REVOLUTE' || type === 'PRISMATIC') {
      q[qi] = Math.min(Math.max(0, jt.lo), jt.hi);
    }
    return jt;
  });
  return { q, joints };
}

function sliderRange(jt) {
  if (jt.type === 'REVOLUTE') {
    return [Number.isFinite(jt.lo) ? jt.lo : -Math.PI, Number.isFinite(jt.hi) ? jt.hi : Math.PI];
  }
  const span = 2 * S.extent;
  return [Number.isFinite(jt.lo) ? jt.lo : -span, Number.isFinite(jt.hi) ? jt.hi : span];
}

function buildSliders() {
  const box = $('joints');
  box.innerHTML = '';
  box.classList.toggle('muted', S.joints.length === 0);
  if (!S.joints.length) box.textContent = 'no moving joints';
  for (const jt of S.joints) {
    const row = document.createElement('div');
    row.className = 'joint';
    const name = document.createElement('span');
    name.className = 'name';
    name.textContent = jt.name;
    name.title = `${jt.name} (${jt.type.toLowerCase()})`;
    row.appendChild(name);
    if (jt.type === 'REVOLUTE' || jt.type === 'PRISMATIC') {
      const [lo, hi] = sliderRange(jt);
      const input = document.createElement('input');
      input.type = 'range';
      input.min = String(lo);
      input.max = String(hi);
      input.step = 'any';
      input.value = String(S.q[jt.qi]);
      input.dataset.joint = jt.name;
      const value = document.createElement('span');
      value.className = 'value';
      input.addEventListener('input', () => {
        stopPlayback();
        S.q[jt.qi] = Number(input.value);
        value.textContent = fmt(S.q[jt.qi]);
        requestUpdate();
      });
      jt.input = input;
      jt.label = value;
      value.textContent = fmt(S.q[jt.qi]);
      row.appendChild(input);
      row.appendChild(value);
    } else {
      const note = document.createElement('span');
      note.className = 'muted';
      note.textContent = `${jt.type.toLowerCase()}: IK / motion only`;
      note.style.gridColumn = 'span 2';
      row.appendChild(note);
    }
    box.appendChild(row);
  }
}

function refreshSliders() {
  for (const jt of S.joints) {
    if (!jt.input) continue;
    const v = S.q[jt.qi];
    if (v < Number(jt.input.min)) jt.input.min = String(v);
    if (v > Number(jt.input.max)) jt.input.max = String(v);
    jt.input.value = String(v);
    jt.label.textContent = fmt(v);
  }
}

// Sets one joint through its slider, as a person would (used by the self-test too).
export function setSlider(jointName, value) {
  const jt = S.joints.find((j) => j.name === jointName);
  if (!jt || !jt.input) throw new Error(`no slider for joint ${jointName}`);
  jt.input.value = String(value);
  jt.input.dispatchEvent(new Event('input', { bubbles: true }));
}

// RegisterSkeleton with a URDF or BVH text, then the skeleton drawn (and a BVH's clip fetched),
// within the caller's load generation.
async function registerTextIn(check, text, fileName) {
  const isBvh = /\.bvh$/i.test(fileName) || /^\s*HIERARCHY/.test(text);
  const scale = Number($('bvh-scale').value) || 0;
  const source = isBvh ? { bvh: text, bvhScale: scale } : { urdf: text };
  const r = await call('RegisterSkeleton', { source });
  check();
  const id = r.info.skeletonId;
  await loadSkeletonIn(check, id, { up: $('up').value });
  if (isBvh && /\bMOTION\b/.test(text)) await loadMotion(check, text, scale);
  return { id, alreadyRegistered: !!r.alreadyRegistered, bvh: isBvh };
}

export function loadSample(name) {
  return trackLoad(async (check) => {
    const resp = await fetch(`samples/${name}`);
    if (!resp.ok) throw new Error(`samples/${name}: HTTP ${resp.status}`);
    const text = await resp.text();
    check();
    if ([...$('sample').options].some((o) => o.value === name)) $('sample').value = name;
    return registerTextIn(check, text, name);
  });
}

// A file chosen in the file input (the page's control; the self-test's robot picture too).
function loadFile(file) {
  return trackLoad(async (check) => {
    const text = await file.text();
    check();
    return registerTextIn(check, text, file.name);
  });
}

// ---------------------------------------------------------------------------------------------
// FK + Jacobian updates (coalesced: at most one round trip in flight, the latest q wins)
// ---------------------------------------------------------------------------------------------

let wanted = 0;
let served = 0;
let updating = null;

function requestUpdate() {
  wanted += 1;
  if (!updating) updating = runUpdates().finally(() => { updating = null; });
}

export function update() {
  requestUpdate();
  return updating;
}

async function runUpdates() {
  while (served < wanted) {
    const goal = wanted;
    const q = S.q.slice();
    const id = S.id;
    const tip = S.tip;
    const gen = loadGen;
    // An answer is drawn only for the skeleton still shown, and no newer load under way.
    const current = () => gen === loadGen && id === S.id;
    try {
      if (tip && !S.taskRank.has(tip)) {
        const rank = await genericRank(id, tip);
        if (current()) S.taskRank.set(tip, rank);
      }
      const [fk, jac] = await Promise.all([
        call('ForwardKinematics', { skeletonId: id, configurations: q }),
        tip ? call('ComputeJacobian', { skeletonId: id, configuration: q, frame: tip }) : null,
      ]);
      if (current()) {
        // While playing, the clip's own poses are drawn (an FK answer would lag a frame behind).
        if (!S.playing) applyPoses(fk.frames || [], nums(fk.poses), fk.poseSize || 7);
        if (jac && tip === S.tip) applyJacobian(jac);
        status(`FK + Jacobian ${fmt(stats.lastMs, 1)} ms`);
      }
    } catch (e) {
      status(String(e.message || e), true);
    }
    served = goal;
  }
}

// The task dimension of a tip: the rank of its position Jacobian at a pseudo-random
// configuration within the sliders' ranges (2 for a planar arm, 3 for a spatial chain).
async function genericRank(id, tip) {
  let seed = 12345;
  const rand = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
  const q = S.q.slice();
  for (const jt of S.joints) {
    if (!jt.input) continue;
    const [lo, hi] = sliderRange(jt);
    q[jt.qi] = lo + (hi - lo) * (0.1 + 0.8 * rand());
  }
  const jac = await call('ComputeJacobian', { skeletonId: id, configuration: q, frame: tip });
  return positionRank(nums(jac.jacobian), jac.cols || 0);
}

function applyJacobian(jac) {
  const cols = jac.cols || 0;
  const m = manipulability(nums(jac.jacobian), cols, S.taskRank.get(S.tip) ?? 3);
  S.manip = m;
  S.wMax = Math.max(S.wMax, m.w);
  S.sigmaMax = Math.max(S.sigmaMax || 0, m.axes[0]);
  const rel = S.wMax > 0 ? m.w / S.wMax : 0;
  const color = new THREE.Color().setHSL(0.33 * rel, 0.85, 0.5);
  ellipsoid.material.color.copy(color);
  // Semi-axes: the singular values of the position block, the largest seen drawn 0.15 extents.
  const k = (0.15 * S.extent) / Math.max(S.sigmaMax, 1e-12);
  const floor = 0.004 * S.extent;
  const [a, b] = [m.directions[0], m.directions[1]];
  const ax = new THREE.Vector3(...a);
  const bx = new THREE.Vector3(...b);
  const cx = new THREE.Vector3().crossVectors(ax, bx);
  ellipsoid.quaternion.setFromRotationMatrix(new THREE.Matrix4().makeBasis(ax, bx, cx));
  ellipsoid.scale.set(Math.max(floor, k * m.axes[0]), Math.max(floor, k * m.axes[1]),
    Math.max(floor, k * m.axes[2]));
  ellipsoid.visible = $('ellipsoid').checked && tipIndex() !== undefined;
  redraw();
  const el = $('manip');
  el.innerHTML = '';
  const sw = document.createElement('span');
  sw.style.cssText = `display:inline-block;width:10px;height:10px;margin-right:6px;background:#${color.getHexString()}`;
  el.appendChild(sw);
  el.appendChild(document.createTextNode(
    `manipulability w = ${fmt(m.w, 4)} (${m.taskRows}-D task, ${fmt(100 * rel, 0)}% of the largest seen); ` +
    `σ = ${m.axes.map((x) => fmt(x, 3)).join(', ')}`));
}

// ---------------------------------------------------------------------------------------------
// IK target gizmo
// ---------------------------------------------------------------------------------------------

let ikGoal = null;
let ikRunning = null;

function setIk(on) {
  const i = tipIndex();
  if (on && drawn && i !== undefined) {
    target.position.copy(drawn.axes[i].position);
    target.visible = true;
    gizmo.attach(target);
  } else {
    gizmo.detach();
    target.visible = false;
  }
  gizmoHelper.visible = on;
  redraw();
}

// Queues an IK solve for the tip at p (skeleton world coordinates); while one is in flight only
// the latest target is kept.
export function requestIk(p) {
  ikGoal = [p.x ?? p[0], p.y ?? p[1], p.z ?? p[2]];
  if (!ikRunning) ikRunning = runIk().finally(() => { ikRunning = null; });
  return ikRunning;
}

async function runIk() {
  while (ikGoal) {
    const goal = ikGoal;
    ikGoal = null;
    const id = S.id;
    const gen = loadGen;
    try {
      stopPlayback();
      const r = await call('SolveIk', {
        skeletonId: id,
        // Interactive: no random restarts (they may jump to another branch), a short budget.
        options: { restarts: false, timeoutMs: 50 },
        problems: [{ seed: S.q.slice(), targets: [{ frame: S.tip, position: { x: goal[0], y: goal[1], z: goal[2] } }] }],
      });
      if (gen !== loadGen || id !== S.id) continue;
      const res = (r.results || [])[0] || {};
      const q = nums(res.configuration);
      if (q.length === S.q.length) {
        for (const jt of S.joints) {
          if (jt.continuous) q[jt.qi] = Math.atan2(Math.sin(q[jt.qi]), Math.cos(q[jt.qi]));
        }
        S.q = q;
        refreshSliders();
      }
      S.ik = {
        converged: !!res.converged,
        positionError: num(res.positionError),
        iterations: res.iterations || 0,
        stopReason: res.stopReason || '',
        elapsedMs: num(res.elapsedMs),
        goal,
      };
      $('ik-status').textContent =
        `${S.ik.converged ? 'converged' : 'not converged'}: error ${fmt(S.ik.positionError * 1000, 2)} mm, ` +
        `${S.ik.iterations} iterations, ${fmt(S.ik.elapsedMs, 2)} ms (${stats.lastMs.toFixed(1)} ms round trip)`;
      await update();
    } catch (e) {
      status(String(e.message || e), true);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// BVH motion playback
// ---------------------------------------------------------------------------------------------

async function loadMotion(check, bvh, bvhScale) {
  const maxBatch = Math.min(1000, (S.serverInfo && S.serverInfo.limits && S.serverInfo.limits.maxBatch) || 1000);
  let first = 0;
  let total = Infinity;
  let names = null;
  let poseSize = 7;
  let frameTime = 0;
  let skeletonId = '';
  const chunks = [];
  while (first < total) {
    // The first call plays one frame and tells the clip's length; then chunks of maxBatch.
    const count = first === 0 ? 1 : Math.min(maxBatch, total - first);
    const r = await call('PlayMotion', { bvh, bvhScale, firstFrame: first, frameCount: count });
    check();
    total = r.clipFrames || 0;
    names = r.frames || [];
    poseSize = r.poseSize || 7;
    frameTime = num(r.frameTime);
    skeletonId = r.skeletonId;
    const n = (r.motionFrames || []).length;
    if (n === 0) break;
    chunks.push(nums(r.poses));
    first += n;
  }
  const poses = [].concat(...chunks);
  const count = names.length ? poses.length / (names.length * poseSize) : 0;
  // The clip's configurations (for the sliders, IK seeds and the Jacobian when paused).
  let configs = null;
  try {
    const e = await call('EditMotion', {
      motion: { inlineSkeleton: { bvh, bvhScale } }, cut: { firstFrame: 0, frameCount: 0 },
    });
    check();
    const clip = e.motion || {};
    if ((clip.nq || 0) === S.q.length && clip.frameCount === count) configs = nums(clip.frames);
  } catch (err) {
    if (err instanceof Superseded) throw err;
    console.warn(`EditMotion (clip configurations) unavailable: ${err.message}`);
  }
  S.motion = { names, poses, poseSize, count, frameTime, configs, skeletonId, clipFrames: total };
  S.playT = 0;
  updateMotionUi();
  // The view holds the whole clip (the root travels).
  const pts = [];
  const every = Math.max(1, Math.floor(count / 30));
  for (let k = 0; k < count; k += every) {
    for (let i = 0; i < names.length; i++) {
      const o = (k * names.length + i) * poseSize;
      pts.push(poseSize === 16 ? [poses[o + 3], poses[o + 7], poses[o + 11]] : [poses[o], poses[o + 1], poses[o + 2]]);
    }
  }
  if (pts.length) frameView(pts);
}

function updateMotionUi() {
  const m = S.motion;
  $('play').disabled = !m;
  $('timeline').disabled = !m;
  $('timeline').max = m ? String(m.count - 1) : '0';
  $('timeline').value = '0';
  $('play').textContent = 'Play';
  $('motion-info').textContent = m
    ? `${m.count} frames at ${fmt(1 / Math.max(1e-9, m.frameTime), 1)} fps (${fmt(m.count * m.frameTime, 2)} s)`
    : 'load a BVH file for playback';
}

function showMotionFrame(k) {
  const m = S.motion;
  if (!m) return;
  const per = m.names.length * m.poseSize;
  applyPoses(m.names, m.poses.slice(k * per, (k + 1) * per), m.poseSize);
  $('timeline').value = String(k);
  $('motion-info').textContent = `frame ${k + 1} / ${m.count}, t = ${fmt(k * m.frameTime, 3)} s`;
  if (target.visible && !gizmo.dragging) placeTargetAtTip();
  redraw();
}

function placeTargetAtTip() {
  const i = tipIndex();
  if (drawn && i !== undefined) target.position.copy(drawn.axes[i].position);
}

// The sliders, the IK seed and the Jacobian follow the clip's configuration of frame k (when the
// server gave the configurations).
function followClip(k) {
  const m = S.motion;
  if (!m || !m.configs) return false;
  const nq = S.q.length;
  S.q = m.configs.slice(k * nq, (k + 1) * nq);
  refreshSliders();
  requestUpdate();
  return true;
}

// Paused on frame k: the sliders take the clip's configuration (when the server gave it).
export async function seekMotion(k) {
  stopPlayback();
  showMotionFrame(k);
  if (followClip(k)) await updating;
}

function stopPlayback() {
  if (!S.playing) return;
  S.playing = false;
  $('play').textContent = 'Play';
}

$('play').addEventListener('click', () => {
  if (!S.motion) return;
  if (S.playing) {
    seekMotion(Number($('timeline').value));
  } else {
    S.playing = true;
    S.playT = Number($('timeline').value) * S.motion.frameTime;
    $('play').textContent = 'Pause';
  }
});
$('timeline').addEventListener('input', () => seekMotion(Number($('timeline').value)));

// ---------------------------------------------------------------------------------------------
// Controls
// ---------------------------------------------------------------------------------------------

function guard(fn) {
  return async (...args) => {
    try {
      await fn(...args);
    } catch (e) {
      if (!(e instanceof Superseded)) status(String(e.message || e), true);
    }
  };
}

$('load-id').addEventListener('click', guard(async () => {
  const id = $('skel-id').value.trim();
  if (!id) throw new Error('enter a skeleton id');
  await loadSkeleton(id, { up: $('up').value });
}));
$('load-sample').addEventListener('click', guard(() => loadSample($('sample').value)));
$('file').addEventListener('change', guard(async () => {
  const f = $('file').files[0];
  if (f) await loadFile(f);
}));
$('up').addEventListener('change', () => {
  if (!drawn) return;
  setUp($('up').value === 'auto' ? S.up : $('up').value);
  frameView();
  redraw();
});
$('zero').addEventListener('click', () => {
  if (!S.info) return;
  stopPlayback();
  ({ q: S.q, joints: S.joints } = jointsOf(S.info));
  buildSliders();
  requestUpdate();
});
$('tip').addEventListener('change', () => {
  S.tip = $('tip').value;
  S.wMax = 0;
  S.sigmaMax = 0;
  placeTipMarker();
  setIk($('ik-on').checked);
  requestUpdate();
});
$('ik-on').addEventListener('change', () => setIk($('ik-on').checked));
$('ellipsoid').addEventListener('change', () => {
  ellipsoid.visible = $('ellipsoid').checked && !!S.manip;
  redraw();
});
$('show-axes').addEventListener('change', () => {
  if (drawn) for (const a of drawn.axes) a.visible = $('show-axes').checked;
  redraw();
});

// ---------------------------------------------------------------------------------------------
// Start
// ---------------------------------------------------------------------------------------------

// The hooks the self-test (and a person at the console) can use.
export const viewer = {
  S, call, loadSample, loadSkeleton, setSlider, seekMotion, update, pageOf, stats,
  // As if the target sphere were dragged to p (skeleton world coordinates).
  dragTarget: (p) => {
    target.position.set(p[0], p[1], p[2]);
    redraw();
    return requestIk(target.position);
  },
  setIk: (on) => { $('ik-on').checked = on; setIk(on); },
  tipPosition: () => {
    const i = tipIndex();
    if (!drawn || i === undefined) return null;
    const p = drawn.axes[i].position;
    return [p.x, p.y, p.z];
  },
  // Resolves once no load, FK / Jacobian update or IK solve is in flight.
  waitIdle: async () => {
    for (let n = 0; n < 100 && (loadsInFlight.size || updating || ikRunning); n++) {
      await Promise.all([...loadsInFlight, ikRunning, updating]);
    }
  },
  loadFile,
  fitView: () => frameView(),
  rendered: () => { redraw(); return new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))); },
  canvasRect: () => renderer.domElement.getBoundingClientRect(),
  targetPosition: () => [target.position.x, target.position.y, target.position.z],
  // Page coordinates of the gizmo's X arrow (a point on its picker) and of its centre, with the
  // arrow's size as TransformControls computes it (for a real mouse drag in the self-test).
  gizmoHandle: () => {
    const c = target.getWorldPosition(new THREE.Vector3());
    const factor = c.distanceTo(camera.position) *
      Math.min((1.9 * Math.tan((Math.PI * camera.fov) / 360)) / camera.zoom, 7);
    const tip = c.clone().add(new THREE.Vector3(0.45 * factor * gizmo.size / 4, 0, 0));
    const page = (v) => {
      v.project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
    };
    return { center: page(c.clone()), handle: page(tip) };
  },
  renderer,
};
window.kinematicsViewer = viewer;

async function start() {
  try {
    const info = await call('GetServerInfo', {});
    S.serverInfo = info;
    $('server').textContent = `server ${info.version || '?'} (${(info.apiVersions || []).join(', ')}), ` +
      `max batch ${(info.limits || {}).maxBatch ?? '?'}`;
  } catch (e) {
    $('server').textContent = `server: ${e.message}`;
  }
  const params = new URLSearchParams(location.search);
  if (params.get('selftest')) {
    await runSelfTest(viewer, params);
  } else if (params.get('skeleton')) {
    await guard(() => loadSkeleton(params.get('skeleton'), { up: $('up').value }))();
  } else if (params.get('sample')) {
    await guard(() => loadSample(params.get('sample')))();
  }
}

start();
