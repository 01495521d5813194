// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/common.cc
//
// Shared IK parts: restricted FK, task error and Jacobian, integration, limits, the lecture's
// column removal, Cholesky. The per-joint math comes from the core library: FK from
// fk_kernel.h, Jacobian columns from jacobian_kernel.h, rotations from rotation.h, the ball clamp
// and SO(3) sampling from configuration.h.

#include "kinematics/ik/common.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kinematics/fk_kernel.h"
#include "kinematics/jacobian_kernel.h"
#include "kinematics/rotation.h"

namespace kin {
namespace ik_internal {

void ChainFk(const Model& model, IkWorkspace& ws, const Eigen::VectorXd& q) {
  Pose* poses = ws.world_T_frame.data();
  const FkStep* steps = model.fk_steps.data();
  for (int32_t f : ws.frames) {
    if (f == 0) {
      poses[0] = Pose();
      continue;
    }
    internal::UpdateFrame(steps[f], poses[steps[f].parent], q.data(), poses[f]);
  }
}

bool EvaluateTasks(IkWorkspace& ws, const Settings& settings, int begin, int end,
                   Eigen::VectorXd& error) {
  bool converged = true;
  for (int t = begin; t < end; ++t) {
    Task& task = ws.tasks[t];
    if (task.general) {
      if (!EvaluateGeneralTask(ws, settings, task, error.data())) converged = false;
      continue;
    }
    const Pose& pose = ws.world_T_frame[task.frame];
    task.point_world.noalias() = pose.rotation * task.point;
    task.point_world += pose.translation;
    int row = task.row;
    if (task.has_position) {
      const Eigen::Vector3d e = task.position - task.point_world;
      task.position_error = e.norm();
      error.segment<3>(row) = task.sqrt_wp * e;
      row += 3;
      if (!(task.position_error <= settings.position_tolerance)) converged = false;
    }
    if (task.has_orientation) {
      Eigen::Matrix3d r_err;
      r_err.noalias() = task.rotation * pose.rotation.transpose();
      const Eigen::Vector3d w = RotationLog(r_err);
      task.orientation_error = w.norm();
      error.segment<3>(row) = task.sqrt_wo * w;
      if (!(task.orientation_error <= settings.orientation_tolerance)) converged = false;
    }
  }
  return converged;
}

Evaluation Evaluate(const Model& model, IkWorkspace& ws, const Settings& settings,
                    const Eigen::VectorXd& q, Eigen::VectorXd& error) {
  ChainFk(model, ws, q);
  Evaluation ev;
  ev.converged = EvaluateTasks(ws, settings, 0, ws.primary_tasks, error);
  ev.cost = 0.5 * error.head(ws.rows).squaredNorm();
  if (!std::isfinite(ev.cost)) ev.converged = false;
  return ev;
}

void TaskRows(const Model& model, IkWorkspace& ws, int begin, int end, Eigen::MatrixXd& jac) {
  jac.setZero();
  const FkStep* steps = model.fk_steps.data();
  for (int t = begin; t < end; ++t) {
    const Task& task = ws.tasks[t];
    if (task.general) {
      GeneralTaskRows(model, ws, task, jac);
      continue;
    }
    const int pos_row = task.row;
    const int rot_row = task.row + (task.has_position ? 3 : 0);
    for (int32_t k = task.path_begin; k < task.path_end; ++k) {
      const PathEntry& entry = ws.path[k];
      const FkStep& st = steps[entry.frame];
      // Mimic joints add multiplier * their column to their leader's (entry.column).
      const double gp = entry.multiplier * task.sqrt_wp;
      const double go = entry.multiplier * task.sqrt_wo;
      internal::JointJacobianColumns(
          st, ws.world_T_frame[entry.frame], ws.world_T_frame[st.parent], task.point_world,
          [&](int i, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
            if (task.has_position) jac.block<3, 1>(pos_row, entry.column + i) += gp * lin;
            if (task.has_orientation) jac.block<3, 1>(rot_row, entry.column + i) += go * ang;
          });
    }
  }
}

void TaskJacobian(const Model& model, IkWorkspace& ws) {
  TaskRows(model, ws, 0, ws.primary_tasks, ws.jacobian);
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
      internal::ClampBallRotation(model, col.v, q.data() + col.q);
    } else if (col.type == JointType::kFree && col.sub == 3) {
      internal::ClampBallRotation(model, col.v, q.data() + col.q + 3);
    }
  }
}

namespace {

// p <- p * exp(w), renormalized, w >= 0 (p: a quaternion (w, x, y, z) in a configuration).
void RotateStored(const Eigen::Vector3d& w, double* p) {
  const Eigen::Quaterniond quat = LoadQuaternion(p).normalized() * QuatExp(w);
  StoreQuaternion(CanonicalQuaternion(quat.normalized()), p);
}

}  // namespace

void IntegrateColumns(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& step,
                      bool respect_limits, Eigen::VectorXd& out) {
  if (&out != &q) out = q;
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    switch (col.type) {
      case JointType::kRevolute:
      case JointType::kPrismatic: out[col.q] += step[c]; break;
      case JointType::kBall:
        if (col.sub == 0) RotateStored(step.segment<3>(c), out.data() + col.q);
        break;
      case JointType::kFree:
        if (col.sub < 3) {
          out[col.q + col.sub] += step[c];
        } else if (col.sub == 3) {
          RotateStored(step.segment<3>(c), out.data() + col.q + 3);
        }
        break;
      default: break;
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
      double* p = q.data() + col.q + (col.type == JointType::kFree ? 3 : 0);
      StoreQuaternion(RandomQuaternion(rng), p);
      internal::ClampBallRotation(*ws.model, col.v, p);
    }
  }
}

namespace {

// Calls visit(d) with each moving joint's difference between q and the seed: the absolute
// scalar difference (unbounded revolute modulo 2 pi) or a ball / free rotation's angle.
template <typename Visit>
void ForEachJointDifference(const IkWorkspace& ws, const Eigen::VectorXd& q,
                            const Eigen::VectorXd& seed, Visit&& visit) {
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    const bool scalar = col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
                        (col.type == JointType::kFree && col.sub < 3);
    if (scalar) {
      double d = q[col.q + col.sub] - seed[col.q + col.sub];
      if (col.type == JointType::kRevolute && !col.bounded) d = WrapAngle(d);
      visit(std::abs(d));
    } else if ((col.type == JointType::kBall && col.sub == 0) ||
               (col.type == JointType::kFree && col.sub == 3)) {
      const int off = col.type == JointType::kFree ? 3 : 0;
      const Eigen::Quaterniond a = LoadQuaternion(q.data() + col.q + off).normalized();
      const Eigen::Quaterniond b = LoadQuaternion(seed.data() + col.q + off).normalized();
      visit(QuatLog(b.conjugate() * a).norm());
    }
  }
}

}  // namespace

double SeedDistance(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& seed) {
  double sum = 0.0;
  ForEachJointDifference(ws, q, seed, [&sum](double d) { sum += d * d; });
  return sum;
}

double MaxJointStep(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& seed) {
  double largest = 0.0;
  ForEachJointDifference(ws, q, seed, [&largest](double d) { largest = std::max(largest, d); });
  return largest;
}

void WrapContinuous(const IkWorkspace& ws, const Eigen::VectorXd& seed, Eigen::VectorXd& q) {
  for (const Column& col : ws.columns) {
    if (col.type != JointType::kRevolute || col.bounded) continue;
    const double s = seed[col.q];
    q[col.q] = s + WrapAngle(q[col.q] - s);
  }
}

bool CholeskySolveInPlace(double* a, int n, int lda, double* b) {
  // Lower triangle, column-major: a[i + j * lda] = A(i, j) for i >= j.
  for (int j = 0; j < n; ++j) {
    double* col_j = a + static_cast<std::ptrdiff_t>(j) * lda;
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

// Largest squared norm of a free (not held) column of ws.jacobian.
double MaxFreeColumnNorm(const IkWorkspace& ws) {
  const int m = ws.rows;
  const double* jac = ws.jacobian.data();  // m x n, column-major
  double max_diag = 0.0;
  for (int c = 0; c < ws.cols; ++c) {
    if (ws.held[c]) continue;
    const double* col = jac + static_cast<std::ptrdiff_t>(c) * m;
    double d = 0.0;
    for (int i = 0; i < m; ++i) d += col[i] * col[i];
    max_diag = std::max(max_diag, d);
  }
  return max_diag;
}

// dq = J^T (J J^T + reg I)^-1 r over the free columns (the m x m system; lower triangle only).
void SolveRowSystem(IkWorkspace& ws, double reg) {
  const int m = ws.rows;
  const int n = ws.cols;
  const double* jac = ws.jacobian.data();
  const char* held = ws.held.data();
  double* a = ws.normal.data();
  const int lda = static_cast<int>(ws.normal.rows());
  double* y = ws.rhs.data();
  for (int j = 0; j < m; ++j) {
    for (int i = j; i < m; ++i) a[i + j * lda] = 0.0;
  }
  for (int c = 0; c < n; ++c) {
    if (held[c]) continue;
    const double* col = jac + static_cast<std::ptrdiff_t>(c) * m;
    for (int j = 0; j < m; ++j) {
      const double cj = col[j];
      if (cj == 0.0) continue;
      double* aj = a + static_cast<std::ptrdiff_t>(j) * lda;
      for (int i = j; i < m; ++i) aj[i] += col[i] * cj;
    }
  }
  for (int j = 0; j < m; ++j) a[j + j * lda] += reg;
  for (int i = 0; i < m; ++i) y[i] = ws.residual[i];
  if (!CholeskySolveInPlace(a, m, lda, y)) return;
  for (int c = 0; c < n; ++c) {
    if (held[c]) continue;
    const double* col = jac + static_cast<std::ptrdiff_t>(c) * m;
    double s = 0.0;
    for (int i = 0; i < m; ++i) s += col[i] * y[i];
    ws.step[c] = s;
  }
}

// dq = (J^T J + reg I)^-1 J^T r (the n x n system), held rows / columns replaced by identity.
void SolveColumnSystem(IkWorkspace& ws, double reg) {
  const int m = ws.rows;
  const int n = ws.cols;
  const double* jac = ws.jacobian.data();
  const char* held = ws.held.data();
  const double* r = ws.residual.data();
  double* a = ws.normal.data();
  const int lda = static_cast<int>(ws.normal.rows());
  double* y = ws.rhs.data();
  for (int j = 0; j < n; ++j) {
    const double* cj = jac + static_cast<std::ptrdiff_t>(j) * m;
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
      const double* ci = jac + static_cast<std::ptrdiff_t>(i) * m;
      double v = 0.0;
      for (int k = 0; k < m; ++k) v += ci[k] * cj[k];
      a[i + j * lda] = v;
    }
    a[j + j * lda] += reg;
  }
  if (!CholeskySolveInPlace(a, n, lda, y)) return;
  for (int c = 0; c < n; ++c) {
    if (!held[c]) ws.step[c] = y[c];
  }
}

// Step over the free (not held) columns for residual ws.residual, through the smaller normal
// system given the number of free columns. A relative regularization keeps lambda = 0
// factorizable.
void SolveFree(IkWorkspace& ws, double lambda, int free_count) {
  ws.step.setZero();
  if (free_count == 0) return;
  const double reg = lambda + 1e-12 * (1.0 + MaxFreeColumnNorm(ws));
  if (free_count >= ws.rows) {
    SolveRowSystem(ws, reg);
  } else {
    SolveColumnSystem(ws, reg);
  }
}

}  // namespace

int SolveStep(IkWorkspace& ws, const Eigen::VectorXd& q, double lambda, bool respect_limits) {
  const int n = ws.cols;
  // Joint weights: solve for y = W^(1/2) dq with the columns scaled by W^(-1/2) (the weighted
  // least-norm step), then map back; `scale` is 1 for every column without weights.
  const double* scale = ws.weighted ? ws.column_scale.data() : nullptr;
  if (scale != nullptr) {
    for (int c = 0; c < n; ++c) ws.jacobian.col(c) *= scale[c];
  }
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
      const double s = scale != nullptr ? scale[c] : 1.0;
      const double next = value + s * ws.step[c];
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
      ws.held_step[c] = (target - value) / s;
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
  if (scale != nullptr) {
    for (int c = 0; c < n; ++c) {
      ws.step[c] *= scale[c];
      ws.jacobian.col(c) /= scale[c];
    }
  }
  return held_count;
}

void RecordBest(IkWorkspace& ws, const Eigen::VectorXd& q, double cost) {
  if (cost < ws.best_cost) {
    if (ws.max_joint_step > 0.0 && MaxJointStep(ws, q, ws.q_seed) > ws.max_joint_step) return;
    ws.best_cost = cost;
    ws.q_best = q;
  }
}

bool AttemptLoop::Start(const Model& model, IkWorkspace& ws, Evaluation* ev) {
  const Evaluation start = Evaluate(model, ws, settings_, ws.q, ws.error);
  if (ev != nullptr) *ev = start;
  RecordBest(ws, ws.q, start.cost);
  window_cost_ = start.cost;
  if (start.converged) {
    stop_ = AttemptStop::kConverged;
    return false;
  }
  if (ws.cols == 0) {
    stop_ = AttemptStop::kStalled;
    return false;
  }
  return true;
}

bool AttemptLoop::Next() {
  if (iteration_ >= settings_.attempt_iterations) {
    stop_ = AttemptStop::kStalled;
    return false;
  }
  if (!budget_.Tick()) {
    stop_ = budget_.stop();
    return false;
  }
  ++iteration_;
  return true;
}

bool AttemptLoop::EvaluateAndEnd(const Model& model, IkWorkspace& ws) {
  return End(ws, Evaluate(model, ws, settings_, ws.q, ws.error));
}

bool AttemptLoop::StepAndEnd(const Model& model, IkWorkspace& ws) {
  IntegrateColumns(ws, ws.q, ws.step, settings_.respect_limits, ws.q);
  return EvaluateAndEnd(model, ws);
}

bool AttemptLoop::End(IkWorkspace& ws, const Evaluation& ev) {
  RecordBest(ws, ws.q, ev.cost);
  if (ev.converged) {
    stop_ = AttemptStop::kConverged;
    return false;
  }
  if (iteration_ % window_ == 0) {
    if (!(ev.cost < decrease_ * window_cost_)) {
      stop_ = AttemptStop::kStalled;
      return false;
    }
    window_cost_ = ev.cost;
  }
  return true;
}

bool TaskMovedBy(const IkWorkspace& ws, const Task& task, int frame) {
  for (int32_t k = task.path_begin; k < task.path_end; ++k) {
    if (ws.path[k].frame == frame) return true;
  }
  return false;
}

void TurnToOptimum(const IkWorkspace& ws, int c, double a, double b, bool respect_limits,
                   Eigen::VectorXd& q) {
  if (a == 0.0 && b == 0.0) return;
  AddToScalar(ws, c, std::atan2(b, a), respect_limits, q);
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
  const Eigen::Quaterniond quat = LoadQuaternion(p).normalized() * Eigen::Quaterniond(local);
  StoreQuaternion(CanonicalQuaternion(quat.normalized()), p);
  if (respect_limits) internal::ClampBallRotation(model, col.v, p);
}

bool FitAngle(double value, double seed, double lower, double upper, double* out) {
  // Nearest to the seed first.
  double best = value + 2.0 * kPi * std::round((seed - value) / (2.0 * kPi));
  if (best >= lower && best <= upper) {
    *out = best;
    return true;
  }
  double chosen = std::numeric_limits<double>::quiet_NaN();
  double distance = std::numeric_limits<double>::infinity();
  for (int k = -3; k <= 3; ++k) {
    const double v = best + 2.0 * kPi * k;
    if (v >= lower && v <= upper && std::abs(v - seed) < distance) {
      distance = std::abs(v - seed);
      chosen = v;
    }
  }
  if (std::isnan(chosen)) {
    *out = std::min(std::max(best, lower), upper);
    return false;
  }
  *out = chosen;
  return true;
}

}  // namespace ik_internal
}  // namespace kin
