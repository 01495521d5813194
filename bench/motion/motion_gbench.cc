// SPDX-License-Identifier: Apache-2.0
// File: bench/motion/motion_gbench.cc
//
// kin-motion-gbench: frames per second of the motion-level IK tools (kinematics/motion_ik.h).
// The clip: CMU 131_01 in metres (BvhOptions::scale = 0.0254 / 0.45), played forward then back
// (ping-pong, so it stays continuous) to 1000 frames. The fixture builds the models, the clip and
// the goals in SetUp:
//   - SolveMotion/threads: both toes planted (DetectContacts' runs) and the right wrist offset by
//     10 cm (kOffset), position tolerance 1e-4 m, posture weight 1e-3; threads 1 and 2.
//   - PerFrameSolveIk: the peer, the same goals as plain SolveIk calls, one per frame, each seeded
//     with the clip's own frame (the default request otherwise: restarts on).
//   - RetargetTalosLegs: RetargetMotion of the clip onto TALOS' legs (Hips -> base_link, ankles
//     -> leg_*_6_link, Y-up facing +z onto Z-up facing +x).
// Counters: fps (frames per second of wall time), converged (fraction of frames),
// max_joint_step (rad, largest per-joint change between consecutive solved frames).
//
// Run: build/bin/kin-motion-gbench (KIN_MODELS_DIR overrides the models folder).

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "kinematics/bvh.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/ik.h"
#include "kinematics/motion_ik.h"
#include "kinematics/urdf.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace {

constexpr int kFrames = 1000;

std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  return env ? env : KIN_DEFAULT_MODELS_DIR;
}

// Largest per-joint change between consecutive columns (Difference: angles wrapped), frame k.
double Step(const kin::Model& model, const Eigen::MatrixXd& q, int k, Eigen::VectorXd& dq) {
  kin::Difference(model, q.col(k - 1), q.col(k), dq);
  return dq.cwiseAbs().maxCoeff();
}

// How much more the solved clip jumps than the input did: max over frames of (solved step -
// clip step), radians.
double ExcessStep(const kin::Model& model, const Eigen::MatrixXd& clip,
                  const Eigen::MatrixXd& solved) {
  Eigen::VectorXd dq(model.nv);
  double excess = 0.0;
  for (int k = 1; k < clip.cols(); ++k) {
    excess = std::max(excess, Step(model, solved, k, dq) - Step(model, clip, k, dq));
  }
  return excess;
}

class MotionFixture : public benchmark::Fixture {
 public:
  void SetUp(const benchmark::State&) override {
    if (model_ != nullptr) return;
    kin::BvhOptions bvh;
    bvh.scale = 0.0254 / 0.45;
    absl::StatusOr<kin::BvhClip> clip = kin::LoadBvhFile(ModelsDir() + "/bvh/cmu_131_01.bvh", bvh);
    if (!clip.ok()) return;
    model_ = *kin::CompileSkeleton(clip->skeleton);
    const int n = clip->frame_count;
    motion_.frame_time = clip->frame_time;
    motion_.frames.resize(model_->nq, kFrames);
    for (int k = 0; k < kFrames; ++k) {
      const int period = 2 * (n - 1);
      const int i = k % period;
      motion_.frames.col(k) = clip->frames.col(i < n ? i : period - i);
    }
    options_.ik.position_tolerance = 1e-4;
    options_.contact_frames = {"LeftToe_End", "RightToe_End"};
    kin::MotionGoal hand;
    hand.kind = kin::MotionGoalKind::kOffset;
    hand.frame = "RightWrist";
    hand.offset = Eigen::Vector3d(0.10, 0, 0);
    options_.goals.push_back(hand);
    contacts_ = *kin::DetectContacts(*model_, motion_, options_.contact_frames, options_.contacts);
    // The peer's goals per frame: the plants active at the frame, then the hand.
    kin::Workspace fk(*model_);
    const int wrist = model_->FindFrame("RightWrist")->value;
    peer_targets_.resize(kFrames);
    for (int k = 0; k < kFrames; ++k) {
      for (const kin::Contact& c : contacts_) {
        if (k < c.first_frame || k >= c.first_frame + c.frame_count) continue;
        kin::IkTarget t;
        t.frame = c.frame;
        t.position = c.position;
        peer_targets_[k].push_back(t);
      }
      kin::IkTarget t;
      t.frame = "RightWrist";
      (void)kin::ForwardKinematics(*model_, fk, motion_.frames.col(k));
      t.position = fk.world_T_frame[wrist].translation + hand.offset;
      peer_targets_[k].push_back(t);
    }

    absl::StatusOr<kin::Skeleton> talos =
        kin::LoadUrdfFile(ModelsDir() + "/urdf/talos_full_v2.urdf");
    if (!talos.ok()) return;
    talos_ = *kin::CompileSkeleton(*talos);
    retarget_.frame_map = {{"Hips", "base_link"},
                           {"LeftAnkle", "leg_left_6_link"},
                           {"RightAnkle", "leg_right_6_link"}};
    retarget_.source_to_target = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
    retarget_.ik.position_tolerance = 1e-4;
  }

 protected:
  void Report(benchmark::State& state, int converged, double max_step) {
    state.counters["fps"] = benchmark::Counter(static_cast<double>(kFrames),
                                               benchmark::Counter::kIsIterationInvariantRate);
    state.counters["converged"] = static_cast<double>(converged) / kFrames;
    state.counters["max_joint_step"] = max_step;
  }

  static std::shared_ptr<const kin::Model> model_;
  static std::shared_ptr<const kin::Model> talos_;
  static kin::Motion motion_;
  static kin::SolveMotionOptions options_;
  static std::vector<kin::Contact> contacts_;
  static std::vector<std::vector<kin::IkTarget>> peer_targets_;
  static kin::RetargetOptions retarget_;
};
std::shared_ptr<const kin::Model> MotionFixture::model_;
std::shared_ptr<const kin::Model> MotionFixture::talos_;
kin::Motion MotionFixture::motion_;
kin::SolveMotionOptions MotionFixture::options_;
std::vector<kin::Contact> MotionFixture::contacts_;
std::vector<std::vector<kin::IkTarget>> MotionFixture::peer_targets_;
kin::RetargetOptions MotionFixture::retarget_;

BENCHMARK_DEFINE_F(MotionFixture, SolveMotion)(benchmark::State& state) {
  if (model_ == nullptr) {
    state.SkipWithError("shared models folder absent: set KIN_MODELS_DIR");
    return;
  }
  kin::SolveMotionOptions options = options_;
  options.threads = static_cast<int>(state.range(0));
  if (state.range(1) == 0) options.posture_weight = 0.0;
  int converged = 0;
  double max_step = 0.0, clip_step = 0.0, seam = 0.0;
  long iterations = 0;
  Eigen::MatrixXd solved;
  for (auto _ : state) {
    absl::StatusOr<kin::SolveMotionResult> r = kin::SolveMotion(*model_, motion_, options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    converged = r->frames_converged;
    max_step = r->max_joint_step;
    iterations = 0;
    for (const kin::MotionFrameResult& f : r->frames) iterations += f.iterations;
    clip_step = r->clip_max_joint_step;
    seam = r->chunk_starts.size() > 1 ? r->frames[r->chunk_starts[1]].joint_step : 0.0;
    benchmark::DoNotOptimize(r->motion.frames.data());
    solved = r->motion.frames;
  }
  Report(state, converged, max_step);
  state.counters["clip_max_joint_step"] = clip_step;
  state.counters["seam_joint_step"] = seam;
  state.counters["iterations_per_frame"] = static_cast<double>(iterations) / kFrames;
  state.counters["excess_step"] = ExcessStep(*model_, motion_.frames, solved);
}
BENCHMARK_REGISTER_F(MotionFixture, SolveMotion)
    ->ArgNames({"threads", "posture"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_DEFINE_F(MotionFixture, PerFrameSolveIk)(benchmark::State& state) {
  if (model_ == nullptr) {
    state.SkipWithError("shared models folder absent: set KIN_MODELS_DIR");
    return;
  }
  kin::IkWorkspace ws(*model_);
  kin::IkRequest request;
  request.position_tolerance = options_.ik.position_tolerance;
  int converged = 0;
  double max_step = 0.0;
  Eigen::MatrixXd solved(model_->nq, kFrames);
  long iterations = 0;
  for (auto _ : state) {
    converged = 0;
    iterations = 0;
    for (int k = 0; k < kFrames; ++k) {
      request.seed = motion_.frames.col(k);
      request.targets = peer_targets_[k];
      absl::StatusOr<kin::IkResult> r = kin::SolveIk(*model_, ws, request);
      if (!r.ok()) {
        state.SkipWithError(std::string(r.status().message()).c_str());
        return;
      }
      converged += r->converged ? 1 : 0;
      iterations += r->iterations + r->objective_iterations;
      solved.col(k) = r->q;
    }
    benchmark::DoNotOptimize(solved.data());
  }
  Eigen::VectorXd dq(model_->nv);
  for (int k = 1; k < kFrames; ++k) max_step = std::max(max_step, Step(*model_, solved, k, dq));
  Report(state, converged, max_step);
  state.counters["excess_step"] = ExcessStep(*model_, motion_.frames, solved);
  state.counters["iterations_per_frame"] = static_cast<double>(iterations) / kFrames;
}
BENCHMARK_REGISTER_F(MotionFixture, PerFrameSolveIk)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_DEFINE_F(MotionFixture, RetargetTalosLegs)(benchmark::State& state) {
  if (talos_ == nullptr) {
    state.SkipWithError("shared models folder absent: set KIN_MODELS_DIR");
    return;
  }
  int converged = 0;
  double max_step = 0.0;
  for (auto _ : state) {
    absl::StatusOr<kin::RetargetResult> r =
        kin::RetargetMotion(*model_, motion_, *talos_, retarget_);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    converged = r->frames_converged;
    max_step = r->max_joint_step;
    benchmark::DoNotOptimize(r->motion.frames.data());
  }
  Report(state, converged, max_step);
}
BENCHMARK_REGISTER_F(MotionFixture, RetargetTalosLegs)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
