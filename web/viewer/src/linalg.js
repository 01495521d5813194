// SPDX-License-Identifier: Apache-2.0
// Small dense linear algebra for the manipulability display.

// Eigen decomposition of a symmetric 3 x 3 matrix (row-major array of 9) by cyclic Jacobi
// rotations. Returns { values: [3], vectors: [3][3] } with vectors[k] the k-th unit eigenvector,
// values in decreasing order.
export function symEig3(m) {
  const a = [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]];
  const v = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  for (let sweep = 0; sweep < 50; sweep++) {
    const off = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2;
    if (off < 1e-30) break;
    for (const [p, q] of [[0, 1], [0, 2], [1, 2]]) {
      if (Math.abs(a[p][q]) < 1e-300) continue;
      const theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
      const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(t * t + 1);
      const s = t * c;
      for (let k = 0; k < 3; k++) {
        const akp = a[k][p];
        const akq = a[k][q];
        a[k][p] = c * akp - s * akq;
        a[k][q] = s * akp + c * akq;
      }
      for (let k = 0; k < 3; k++) {
        const apk = a[p][k];
        const aqk = a[q][k];
        a[p][k] = c * apk - s * aqk;
        a[q][k] = s * apk + c * aqk;
      }
      for (let k = 0; k < 3; k++) {
        const vkp = v[k][p];
        const vkq = v[k][q];
        v[k][p] = c * vkp - s * vkq;
        v[k][q] = s * vkp + c * vkq;
      }
    }
  }
  const order = [0, 1, 2].sort((i, j) => a[j][j] - a[i][i]);
  return {
    values: order.map((i) => a[i][i]),
    vectors: order.map((i) => [v[0][i], v[1][i], v[2][i]]),
  };
}

// Manipulability of the position rows of a 6 x cols geometric Jacobian (row-major), given the
// chain's task dimension r (the rank of those rows at a generic configuration: 2 for a planar
// arm, 3 for a spatial one): w = the product of the r largest singular values of the position
// block, Yoshikawa's sqrt(det(Jp Jp^T)) taken in the task space, so that a planar 2-link arm
// gives l1 l2 |sin theta2| (0 when stretched) instead of a constant 0. Also returns the velocity
// ellipsoid: its semi-axes (singular values) and their directions.
export function manipulability(jac, cols, r = 3) {
  const rows = [0, 1, 2].map((i) => jac.slice(i * cols, (i + 1) * cols));
  const jjt = new Array(9).fill(0);
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      let s = 0;
      for (let k = 0; k < cols; k++) s += rows[i][k] * rows[j][k];
      jjt[i * 3 + j] = s;
    }
  }
  const eig = symEig3(jjt);
  const axes = eig.values.map((x) => Math.sqrt(Math.max(0, x)));
  let w = r > 0 ? 1 : 0;
  for (let i = 0; i < r; i++) w *= axes[i];
  return { w, taskRows: r, axes, directions: eig.vectors };
}

// Numerical rank of the position rows (for the task dimension, at a generic configuration).
export function positionRank(jac, cols) {
  const { axes } = manipulability(jac, cols, 0);
  const tol = 1e-8 * Math.max(axes[0], 1e-300);
  return axes.filter((x) => x > tol && x > 1e-12).length;
}
