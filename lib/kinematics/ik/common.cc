// File: kinematics/ik/common.cc
//
// Shared IK parts: restricted FK, task error and Jacobian, integration, limits, the lecture's
// column removal, Cholesky.

#include "kinematics/ik/common.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kin {
namespace ik_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation of joint frame `r` by `angle` about its axis (r * R_axis(angle)).
inline void RotateAbout(const Eigen::Matrix3d& r, AxisKind kind, const Eigen::Vector3d& axis,
                        double angle, Eigen::Matrix3d& out) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  switch (kind) {
    case AxisKind::kZ:
      out.col(0) = c * r.col(0) + s * r.col(1);
      out.col(1) = c * r.col(1) - s * r.col(0);
      out.col(2) = r.col(2);
      return;
    case AxisKind::kX:
      out.col(0) = r.col(0);
      out.col(1) = c * r.col(1) + s * r.col(2);
      out.col(2) = c * r.col(2) - s * r.col(1);
      return;
    case AxisKind::kY:
      out.col(0) = c * r.col(0) - s * r.col(2);
      out.col(1) = r.col(1);
      out.col(2) = s * r.col(0) + c * r.col(2);
      return;
    case AxisKind::kGeneral:
    default: {
      const Eigen::Matrix3d m = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      out.noalias() = r * m;
      return;
    }
  }
}

inline Eigen::Quaterniond QuaternionAt(const double* p) {
  Eigen::Quaterniond quat(p[0], p[1], p[2], p[3]);
  quat.normalize();
  return quat;
}

inline void StoreQuaternion(const Eigen::Quaterniond& quat, double* p) {
  double sign = quat.w() < 0.0 ? -1.0 : 1.0;
  p[0] = sign * quat.w();
  p[1] = sign * quat.x();
  p[2] = sign * quat.y();
  p[3] = sign * quat.z();
}

inline Eigen::Quaterniond ExpQuaternion(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) {
    Eigen::Quaterniond quat(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z());
    quat.normalize();
    return quat;
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * w.x(), s * w.y(), s * w.z());
}

inline Eigen::Vector3d LogQuaternion(const Eigen::Quaterniond& quat_in) {
  Eigen::Quaterniond quat = quat_in;
  if (quat.w() < 0.0) quat.coeffs() = -quat.coeffs();
  const Eigen::Vector3d v = quat.vec();
  const double n = v.norm();
  if (n < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(n, quat.w());
  return v * (angle / n);
}

inline double WrapPi(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

}  // namespace

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& rotation) {
  return LogQuaternion(Eigen::Quaterniond(rotation));
}

void ChainFk(const Model& model, IkWorkspace& ws, const Eigen::VectorXd& q) {
  std::vector<Pose>& poses = ws.world_T_frame;
  const double* qd = q.data();
  for (int32_t f : ws.frames) {
    if (f == 0) {
      poses[0] = Pose();
      continue;
    }
    const Pose& parent = poses[model.parent[f]];
    const Pose& rest = model.parent_T_joint[f];
    Pose& out = poses[f];
    const JointType type = model.joint_type[f];
    if (type == JointType::kRevolute) {
      Eigen::Matrix3d joint_rotation;
      joint_rotation.noalias() = parent.rotation * rest.rotation;
      out.translation.noalias() = parent.rotation * rest.translation;
      out.translation += parent.translation;
      double value = qd[model.idx_q[f]];
      if (model.mimic_leader[f] >= 0) {
        value = model.mimic_multiplier[f] * value + model.mimic_offset[f];
      }
      RotateAbout(joint_rotation, model.axis_kind[f], model.axis[f], value, out.rotation);
    } else if (type == JointType::kFixed) {
      out = parent * rest;
    } else if (type == JointType::kPrismatic) {
      out = parent * rest;
      double value = qd[model.idx_q[f]];
      if (model.mimic_leader[f] >= 0) {
        value = model.mimic_multiplier[f] * value + model.mimic_offset[f];
      }
      out.translation.noalias() += out.rotation * (model.axis[f] * value);
    } else if (type == JointType::kBall) {
      const Pose joint = parent * rest;
      const Eigen::Matrix3d m = QuaternionAt(qd + model.idx_q[f]).toRotationMatrix();
      out.translation = joint.translation;
      out.rotation.noalias() = joint.rotation * m;
    } else {  // kFree
      const Pose joint = parent * rest;
      const double* p = qd + model.idx_q[f];
      const Eigen::Matrix3d m = QuaternionAt(p + 3).toRotationMatrix();
      out.translation.noalias() = joint.rotation * Eigen::Vector3d(p[0], p[1], p[2]);
      out.translation += joint.translation;
      out.rotation.noalias() = joint.rotation * m;
    }
  }
}

Evaluation Evaluate(const Model& model, IkWorkspace& ws, const Settings& settings,
                    const Eigen::VectorXd& q, Eigen::VectorXd& error) {
  ChainFk(model, ws, q);
  Evaluation ev;
  ev.converged = true;
  for (Task& task : ws.tasks) {
    const Pose& pose = ws.world_T_frame[task.frame];
    task.point_world.noalias() = pose.rotation * task.point;
    task.point_world += pose.translation;
    int row = task.row;
    if (task.has_position) {
      const Eigen::Vector3d e = task.position - task.point_world;
      task.position_error = e.norm();
      error.segment<3>(row) = task.sqrt_wp * e;
      row += 3;
      if (!(task.position_error <= settings.position_tolerance)) ev.converged = false;
    }
    if (task.has_orientation) {
      Eigen::Matrix3d r_err;
      r_err.noalias() = task.rotation * pose.rotation.transpose();
      const Eigen::Vector3d w = RotationLog(r_err);
      task.orientation_error = w.norm();
      error.segment<3>(row) = task.sqrt_wo * w;
      if (!(task.orientation_error <= settings.orientation_tolerance)) ev.converged = false;
    }
  }
  ev.cost = 0.5 * error.squaredNorm();
  if (!std::isfinite(ev.cost)) ev.converged = false;
  return ev;
}

void TaskJacobian(const Model& model, IkWorkspace& ws) {
  Eigen::MatrixXd& jac = ws.jacobian;
  jac.setZero();
  for (const Task& task : ws.tasks) {
    const Eigen::Vector3d& p = task.point_world;
    const int pos_row = task.row;
    const int rot_row = task.row + (task.has_position ? 3 : 0);
    for (int32_t k = task.path_begin; k < task.path_end; ++k) {
      const PathEntry& entry = ws.path[k];
      const Pose& pose = ws.world_T_frame[entry.frame];
      const JointType type = model.joint_type[entry.frame];
      const double m = entry.multiplier;
      if (type == JointType::kRevolute) {
        const Eigen::Vector3d a = pose.rotation * model.axis[entry.frame];
        if (task.has_position) {
          jac.block<3, 1>(pos_row, entry.column) +=
              (m * task.sqrt_wp) * a.cross(p - pose.translation);
        }
        if (task.has_orientation) jac.block<3, 1>(rot_row, entry.column) += (m * task.sqrt_wo) * a;
      } else if (type == JointType::kPrismatic) {
        if (task.has_position) {
          jac.block<3, 1>(pos_row, entry.column) +=
              (m * task.sqrt_wp) * (pose.rotation * model.axis[entry.frame]);
        }
      } else if (type == JointType::kBall || type == JointType::kFree) {
        int c = entry.column;
        if (type == JointType::kFree) {
          // Translations along the parent-side joint frame axes.
          Eigen::Matrix3d joint_rotation;
          joint_rotation.noalias() = ws.world_T_frame[model.parent[entry.frame]].rotation *
                                     model.parent_T_joint[entry.frame].rotation;
          if (task.has_position) {
            for (int i = 0; i < 3; ++i) {
              jac.block<3, 1>(pos_row, c + i) += task.sqrt_wp * joint_rotation.col(i);
            }
          }
          c += 3;
        }
        for (int i = 0; i < 3; ++i) {
          const Eigen::Vector3d e = pose.rotation.col(i);
          if (task.has_position) {
            jac.block<3, 1>(pos_row, c + i) += task.sqrt_wp * e.cross(p - pose.translation);
          }
          if (task.has_orientation) jac.block<3, 1>(rot_row, c + i) += task.sqrt_wo * e;
        }
      }
    }
  }
}

void ClampBall(const double* lower, const double* upper, double* quaternion) {
  bool bounded = false;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(lower[i]) || std::isfinite(upper[i])) bounded = true;
  }
  if (!bounded) return;
  Eigen::Vector3d w = LogQuaternion(QuaternionAt(quaternion));
  bool changed = false;
  for (int i = 0; i < 3; ++i) {
    if (w[i] < lower[i]) {
      w[i] = lower[i];
      changed = true;
    } else if (w[i] > upper[i]) {
      w[i] = upper[i];
      changed = true;
    }
  }
  if (changed) StoreQuaternion(ExpQuaternion(w), quaternion);
}

void ClampColumns(const IkWorkspace& ws, Eigen::VectorXd& q) {
  const Model& model = *ws.model;
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    if (col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
        (col.type == JointType::kFree && col.sub < 3)) {
      if (col.bounded) {
        double& value = q[col.q + col.sub];
        value = std::min(std::max(value, col.lower), col.upper);
      }
    } else if (col.type == JointType::kBall && col.sub == 0) {
      ClampBall(model.lower.data() + col.v, model.upper.data() + col.v, q.data() + col.q);
    } else if (col.type == JointType::kFree && col.sub == 3) {
      ClampBall(model.lower.data() + col.v, model.upper.data() + col.v, q.data() + col.q + 3);
    }
  }
}

void IntegrateColumns(const Model& model, const IkWorkspace& ws, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& step, bool respect_limits, Eigen::VectorXd& out) {
  if (&out != &q) out = q;
  (void)model;
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    switch (col.type) {
      case JointType::kRevolute:
      case JointType::kPrismatic:
        out[col.q] += step[c];
        break;
      case JointType::kBall:
        if (col.sub == 0) {
          const Eigen::Quaterniond quat =
              QuaternionAt(out.data() + col.q) * ExpQuaternion(step.segment<3>(c));
          StoreQuaternion(quat.normalized(), out.data() + col.q);
        }
        break;
      case JointType::kFree:
        if (col.sub < 3) {
          out[col.q + col.sub] += step[c];
        } else if (col.sub == 3) {
          const Eigen::Quaterniond quat =
              QuaternionAt(out.data() + col.q + 3) * ExpQuaternion(step.segment<3>(c));
          StoreQuaternion(quat.normalized(), out.data() + col.q + 3);
        }
        break;
      default:
        break;
    }
  }
  if (respect_limits) ClampColumns(ws, out);
}

void RandomColumns(const IkWorkspace& ws, Rng& rng, Eigen::VectorXd& q) {
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    const bool scalar = col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
                        (col.type == JointType::kFree && col.sub < 3);
    if (scalar) {
      double lo = col.lower;
      double hi = col.upper;
      const double half = col.type == JointType::kRevolute ? kPi : 1.0;
      if (!std::isfinite(lo)) lo = std::isfinite(hi) ? std::min(-half, hi) : -half;
      if (!std::isfinite(hi)) hi = std::max(half, lo);
      q[col.q + col.sub] = rng.Uniform(lo, hi);
    } else if ((col.type == JointType::kBall && col.sub == 0) ||
               (col.type == JointType::kFree && col.sub == 3)) {
      // Uniform on SO(3) (Shoemake).
      const double u1 = rng.Uniform01();
      const double u2 = rng.Uniform01();
      const double u3 = rng.Uniform01();
      const double a = std::sqrt(1.0 - u1);
      const double b = std::sqrt(u1);
      Eigen::Quaterniond quat(a * std::sin(2 * kPi * u2), a * std::cos(2 * kPi * u2),
                              b * std::sin(2 * kPi * u3), b * std::cos(2 * kPi * u3));
      double* p = q.data() + col.q + (col.type == JointType::kFree ? 3 : 0);
      StoreQuaternion(quat, p);
      const Model& model = *ws.model;
      ClampBall(model.lower.data() + col.v, model.upper.data() + col.v, p);
    }
  }
}

double SeedDistance(const IkWorkspace& ws, const Eigen::VectorXd& q,
                    const Eigen::VectorXd& seed) {
  double sum = 0.0;
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    const bool scalar = col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
                        (col.type == JointType::kFree && col.sub < 3);
    if (scalar) {
      double d = q[col.q + col.sub] - seed[col.q + col.sub];
      if (col.type == JointType::kRevolute && !col.bounded) d = WrapPi(d);
      sum += d * d;
    } else if ((col.type == JointType::kBall && col.sub == 0) ||
               (col.type == JointType::kFree && col.sub == 3)) {
      const int off = col.type == JointType::kFree ? 3 : 0;
      const Eigen::Quaterniond a = QuaternionAt(q.data() + col.q + off);
      const Eigen::Quaterniond b = QuaternionAt(seed.data() + col.q + off);
      sum += LogQuaternion(b.conjugate() * a).squaredNorm();
    }
  }
  return sum;
}

bool CholeskySolveInPlace(double* a, int n, int lda, double* b) {
  // Lower triangle, column-major: a[i + j * lda] = A(i, j) for i >= j.
  for (int j = 0; j < n; ++j) {
    double* col_j = a + j * lda;
    double d = col_j[j];
    for (int k = 0; k < j; ++k) {
      const double l = a[j + k * lda];
      d -= l * l;
    }
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    col_j[j] = d;
    const double inv = 1.0 / d;
    for (int i = j + 1; i < n; ++i) {
      double s = col_j[i];
      for (int k = 0; k < j; ++k) s -= a[i + k * lda] * a[j + k * lda];
      col_j[i] = s * inv;
    }
  }
  for (int i = 0; i < n; ++i) {  // L y = b
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[i + k * lda] * b[k];
    b[i] = s / a[i + i * lda];
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= a[k + i * lda] * b[k];
    b[i] = s / a[i + i * lda];
  }
  return true;
}

namespace {

// Step over the free (not held) columns for residual ws.residual. Chooses the smaller normal
// system given the number of free columns.
void SolveFree(IkWorkspace& ws, double lambda, int free_count) {
  const int m = ws.rows;
  const int n = ws.cols;
  const double* jac = ws.jacobian.data();  // m x n, column-major
  const char* held = ws.held.data();
  double* step = ws.step.data();
  const double* r = ws.residual.data();
  ws.step.setZero();
  if (free_count == 0) return;
  // Relative regularization so that lambda = 0 stays factorizable.
  double max_diag = 0.0;
  for (int c = 0; c < n; ++c) {
    if (held[c]) continue;
    const double* col = jac + c * m;
    double d = 0.0;
    for (int i = 0; i < m; ++i) d += col[i] * col[i];
    max_diag = std::max(max_diag, d);
  }
  const double reg = lambda + 1e-12 * (1.0 + max_diag);
  double* a = ws.normal.data();
  const int lda = static_cast<int>(ws.normal.rows());
  double* y = ws.rhs.data();
  if (free_count >= m) {
    // dq = J^T (J J^T + reg I)^-1 r over the free columns (lower triangle only).
    for (int j = 0; j < m; ++j) {
      for (int i = j; i < m; ++i) a[i + j * lda] = 0.0;
    }
    for (int c = 0; c < n; ++c) {
      if (held[c]) continue;
      const double* col = jac + c * m;
      for (int j = 0; j < m; ++j) {
        const double cj = col[j];
        if (cj == 0.0) continue;
        double* aj = a + j * lda;
        for (int i = j; i < m; ++i) aj[i] += col[i] * cj;
      }
    }
    for (int j = 0; j < m; ++j) a[j + j * lda] += reg;
    for (int i = 0; i < m; ++i) y[i] = r[i];
    if (!CholeskySolveInPlace(a, m, lda, y)) return;
    for (int c = 0; c < n; ++c) {
      if (held[c]) continue;
      const double* col = jac + c * m;
      double s = 0.0;
      for (int i = 0; i < m; ++i) s += col[i] * y[i];
      step[c] = s;
    }
  } else {
    // dq = (J^T J + reg I)^-1 J^T r, held rows / columns replaced by identity.
    for (int j = 0; j < n; ++j) {
      const double* cj = jac + j * m;
      if (held[j]) {
        for (int i = j; i < n; ++i) a[i + j * lda] = 0.0;
        a[j + j * lda] = 1.0;
        y[j] = 0.0;
        continue;
      }
      double s = 0.0;
      for (int k = 0; k < m; ++k) s += cj[k] * r[k];
      y[j] = s;
      for (int i = j; i < n; ++i) {
        if (held[i]) {
          a[i + j * lda] = 0.0;
          continue;
        }
        const double* ci = jac + i * m;
        double v = 0.0;
        for (int k = 0; k < m; ++k) v += ci[k] * cj[k];
        a[i + j * lda] = v;
      }
      a[j + j * lda] += reg;
    }
    if (!CholeskySolveInPlace(a, n, lda, y)) return;
    for (int c = 0; c < n; ++c) {
      if (!held[c]) step[c] = y[c];
    }
  }
}

}  // namespace

int SolveStep(IkWorkspace& ws, const Eigen::VectorXd& q, double lambda, bool respect_limits) {
  const int n = ws.cols;
  std::fill(ws.held.begin(), ws.held.end(), 0);
  ws.held_step.setZero();
  ws.residual = ws.error;
  int free_count = n;
  int held_count = 0;
  for (int pass = 0; pass <= n; ++pass) {
    SolveFree(ws, lambda, free_count);
    if (!respect_limits) break;
    bool any = false;
    for (int c = 0; c < n; ++c) {
      const Column& col = ws.columns[c];
      if (ws.held[c] || !col.bounded) continue;
      const double value = q[col.q + col.sub];
      const double next = value + ws.step[c];
      double target;
      if (next > col.upper) {
        target = col.upper;
      } else if (next < col.lower) {
        target = col.lower;
      } else {
        continue;
      }
      // Hold the joint at its limit and remove its column.
      ws.held[c] = 1;
      ws.held_step[c] = target - value;
      ws.residual.noalias() -= ws.jacobian.col(c) * ws.held_step[c];
      --free_count;
      ++held_count;
      any = true;
    }
    if (!any) break;
  }
  for (int c = 0; c < n; ++c) {
    if (ws.held[c]) ws.step[c] = ws.held_step[c];
  }
  return held_count;
}

void RecordBest(IkWorkspace& ws, const Eigen::VectorXd& q, double cost) {
  if (cost < ws.best_cost) {
    ws.best_cost = cost;
    ws.q_best = q;
  }
}

void AddToScalar(const IkWorkspace& ws, int c, double delta, bool respect_limits,
                 Eigen::VectorXd& q) {
  const Column& col = ws.columns[c];
  double& value = q[col.q + col.sub];
  value += delta;
  if (respect_limits && col.bounded) value = std::min(std::max(value, col.lower), col.upper);
}

void RotateBall(const Model& model, const IkWorkspace& ws, int c,
                const Eigen::Matrix3d& world_rotation, const Eigen::Matrix3d& frame_rotation,
                bool respect_limits, Eigen::VectorXd& q) {
  const Column& col = ws.columns[c];
  // frame' = world_rotation * frame = joint * M * (frame^T world_rotation frame).
  const Eigen::Matrix3d local = frame_rotation.transpose() * world_rotation * frame_rotation;
  double* p = q.data() + col.q;
  const Eigen::Quaterniond quat = QuaternionAt(p) * Eigen::Quaterniond(local);
  StoreQuaternion(quat.normalized(), p);
  if (respect_limits) ClampBall(model.lower.data() + col.v, model.upper.data() + col.v, p);
}

}  // namespace ik_internal
}  // namespace kin
