// SPDX-License-Identifier: Apache-2.0
// node --test: the manipulability arithmetic of src/linalg.js against closed forms.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { manipulability, positionRank, symEig3 } from '../src/linalg.js';

// Geometric Jacobian (6 x n, row-major) of the tip of a planar chain in the xy plane, pins about z.
function planarJacobian(lengths, q) {
  const n = q.length;
  const jac = new Array(6 * n).fill(0);
  for (let j = 0; j < n; j++) {
    let a = 0;
    for (let i = 0; i < j; i++) a += q[i];
    for (let i = j; i < n; i++) {
      a += q[i];
      jac[0 * n + j] -= lengths[i] * Math.sin(a);
      jac[1 * n + j] += lengths[i] * Math.cos(a);
    }
    jac[5 * n + j] = 1;
  }
  return jac;
}

test('symEig3 diagonalizes a symmetric matrix', () => {
  const m = [4, 1, 2, 1, 3, 0.5, 2, 0.5, 5];
  const { values, vectors } = symEig3(m);
  assert.ok(values[0] >= values[1] && values[1] >= values[2]);
  for (let k = 0; k < 3; k++) {
    const v = vectors[k];
    for (let r = 0; r < 3; r++) {
      const mv = m[3 * r] * v[0] + m[3 * r + 1] * v[1] + m[3 * r + 2] * v[2];
      assert.ok(Math.abs(mv - values[k] * v[r]) < 1e-12);
    }
  }
  assert.ok(Math.abs(values[0] + values[1] + values[2] - 12) < 1e-12); // trace
});

test('planar 2-link: w = l1 l2 |sin t2|, 0 when stretched', () => {
  const l = [1.0, 0.7];
  for (const q of [[0.5, 0.3], [-1.2, 2.0], [2.0, -0.4], [0.3, 0]]) {
    const jac = planarJacobian(l, q);
    const r = positionRank(planarJacobian(l, [0.4, 0.9]), 2);
    assert.equal(r, 2);
    const m = manipulability(jac, 2, r);
    assert.ok(Math.abs(m.w - l[0] * l[1] * Math.abs(Math.sin(q[1]))) < 1e-12, `${q}: ${m.w}`);
    assert.equal(m.axes[2], 0);
  }
});

test('planar 3-link (redundant): w = sqrt(det(J J^T)) of the 2 x 3 planar block', () => {
  const l = [1, 0.8, 0.5];
  const q = [0.3, -0.6, 1.1];
  const jac = planarJacobian(l, q);
  const x = jac.slice(0, 3);
  const y = jac.slice(3, 6);
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const expected = Math.sqrt(dot(x, x) * dot(y, y) - dot(x, y) ** 2);
  assert.equal(positionRank(jac, 3), 2);
  assert.ok(Math.abs(manipulability(jac, 3, 2).w - expected) < 1e-12);
});

test('spatial chain: w = sqrt(det(Jp Jp^T)) with 3 rows', () => {
  const cols = 4;
  const jp = [0.3, -1.1, 0.4, 0.9, 1.2, 0.2, -0.5, 0.1, -0.7, 0.6, 0.8, -0.3];
  const jac = [...jp, ...new Array(3 * cols).fill(0)];
  const g = [];
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      let s = 0;
      for (let k = 0; k < cols; k++) s += jp[i * cols + k] * jp[j * cols + k];
      g.push(s);
    }
  }
  const det = g[0] * (g[4] * g[8] - g[5] * g[7]) - g[1] * (g[3] * g[8] - g[5] * g[6]) +
    g[2] * (g[3] * g[7] - g[4] * g[6]);
  assert.equal(positionRank(jac, cols), 3);
  assert.ok(Math.abs(manipulability(jac, cols, 3).w - Math.sqrt(det)) < 1e-12);
});
