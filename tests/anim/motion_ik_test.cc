// SPDX-License-Identifier: Apache-2.0
// Motion-level IK (motion_ik.h): contacts of a synthetic leg whose plants are known by
// construction and of the CMU clip; SolveMotion's planted feet and offset hand checked by forward
// kinematics of every solved frame; the parallel split; retargeting onto a scaled copy of the
// CMU skeleton (checked against the scaled source positions) and onto TALOS' legs (checked
// against the goals recomputed here); error paths.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/bvh.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"
#include "kinematics/motion_ik.h"
#include "kinematics/urdf.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

constexpr double kCmuScale = 0.0254 / 0.45;  // CMU's unit (as given), to metres

std::string ModelsDir() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return dir ? dir : KIN_DEFAULT_MODELS_DIR;
}
std::string ClipPath() { return ModelsDir() + "/bvh/cmu_131_01.bvh"; }
std::string TalosPath() { return ModelsDir() + "/urdf/talos_full_v2.urdf"; }

// The CMU clip in metres, parsed once.
struct Cmu {
  BvhClip clip;
  std::shared_ptr<const Model> model;
};
const Cmu* LoadCmu() {
  static const Cmu* cmu = []() -> const Cmu* {
    if (!std::ifstream(ClipPath()).good()) return nullptr;
    BvhOptions options;
    options.scale = kCmuScale;
    absl::StatusOr<BvhClip> clip = LoadBvhFile(ClipPath(), options);
    if (!clip.ok()) return nullptr;
    absl::StatusOr<std::shared_ptr<const Model>> model = CompileSkeleton(clip->skeleton);
    if (!model.ok()) return nullptr;
    return new Cmu{*std::move(clip), *std::move(model)};
  }();
  return cmu;
}

#define KIN_REQUIRE_CMU(cmu)                                                                    \
  const Cmu* cmu = LoadCmu();                                                                   \
  if (cmu == nullptr) {                                                                         \
    if (!std::ifstream(ClipPath()).good()) {                                                    \
      GTEST_SKIP() << "shared models folder absent (" << ClipPath() << "): set KIN_MODELS_DIR"; \
    }                                                                                           \
    FAIL() << "the CMU clip does not load";                                                     \
  }

Motion Cut(const Cmu& cmu, int first, int count) {
  Motion m;
  m.frame_time = cmu.clip.frame_time;
  m.frames = cmu.clip.frames.middleCols(first, count);
  return m;
}

Eigen::Vector3d WorldPoint(const Model& model, const Eigen::VectorXd& q, const std::string& frame,
                           const Eigen::Vector3d& point = Eigen::Vector3d::Zero()) {
  Workspace ws(model);
  absl::StatusOr<Pose> pose = ComputeFramePose(model, ws, q, *model.FindFrame(frame));
  EXPECT_TRUE(pose.ok()) << pose.status();
  return pose->Act(point);
}

// Largest per-value change between consecutive columns, angles wrapped (every BVH joint is an
// unbounded revolute one but the root's three prismatic ones, which move far less than pi).
double LargestStep(const Eigen::MatrixXd& frames) {
  double largest = 0.0;
  for (int k = 1; k < frames.cols(); ++k) {
    for (int i = 0; i < frames.rows(); ++i) {
      largest =
          std::max(largest, std::abs(std::remainder(frames(i, k) - frames(i, k - 1), 2 * M_PI)));
    }
  }
  return largest;
}

// ---------------------------------------------------------------------------------------------
// DetectContacts

// A planar 2-link leg (thigh L1, shin L2) under a hip moving along x at 1 m/s, 0.8 m above the
// ground (y up). The foot is planted at x = 0.07 on frames 0..14 and x = 0.37 on frames 30..44,
// and swings (up to 12 cm high, ~1.9 m/s) in between and after: the contacts are exactly those
// two runs. Joint values from the leg's closed form, checked by FK.
constexpr double kL1 = 0.45, kL2 = 0.45, kHipHeight = 0.8, kDt = 0.01;

struct Leg {
  std::shared_ptr<const Model> model;
  Motion motion;
  std::vector<Eigen::Vector3d> foot;  // designed world positions
};

Leg MakeLeg() {
  auto spec = [](const char* name, const char* parent, JointType type, const Eigen::Vector3d& axis,
                 const Eigen::Vector3d& position) {
    FrameSpec f;
    f.name = name;
    f.parent = parent;
    f.type = type;
    f.axis = axis;
    f.position = position;
    return f;
  };
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), z = Eigen::Vector3d::UnitZ();
  Skeleton s;
  s.name = "leg";
  s.frames = {spec("world", "", JointType::kFixed, z, zero),
              spec("hip_x", "world", JointType::kPrismatic, Eigen::Vector3d::UnitX(), zero),
              spec("hip_y", "hip_x", JointType::kPrismatic, Eigen::Vector3d::UnitY(), zero),
              spec("hip", "hip_y", JointType::kRevolute, z, zero),
              spec("knee", "hip", JointType::kRevolute, z, Eigen::Vector3d(0, -kL1, 0)),
              spec("foot", "knee", JointType::kFixed, z, Eigen::Vector3d(0, -kL2, 0))};
  Leg leg;
  leg.model = *CompileSkeleton(s);
  const int n = 60;
  leg.motion.frame_time = kDt;
  leg.motion.frames.resize(leg.model->nq, n);
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d f;
    const int phase = k / 15;  // 0 stance, 1 swing, 2 stance, 3 swing
    const double x0 = phase < 2 ? 0.07 : 0.37;
    if (phase % 2 == 0) {
      f = Eigen::Vector3d(x0, 0, 0);
    } else {
      const double u = (k - 15 * phase + 1) / 16.0;
      f = Eigen::Vector3d(x0 + 0.3 * u, 0.12 * std::sin(M_PI * u), 0);
    }
    leg.foot.push_back(f);
    const double hx_k = kDt * k;
    const Eigen::Vector2d d(f.x() - hx_k, f.y() - kHipHeight);  // foot from the hip
    const double c2 = (d.squaredNorm() - kL1 * kL1 - kL2 * kL2) / (2 * kL1 * kL2);
    const double t2 = -std::acos(std::clamp(c2, -1.0, 1.0));  // knee bent backwards
    // Rz(t) (0, -1) = (sin t, -cos t): the angle of d from -y toward +x.
    const double t1 =
        std::atan2(d.x(), -d.y()) - std::atan2(kL2 * std::sin(t2), kL1 + kL2 * std::cos(t2));
    leg.motion.frames.col(k) << hx_k, kHipHeight, t1, t2;
  }
  return leg;
}

TEST(DetectContactsTest, SyntheticLegFindsExactlyThePlantedRuns) {
  const Leg leg = MakeLeg();
  for (int k = 0; k < leg.motion.frame_count(); ++k) {
    ASSERT_LT((WorldPoint(*leg.model, leg.motion.frames.col(k), "foot") - leg.foot[k]).norm(), 1e-9)
        << "the synthetic leg's closed form is wrong at frame " << k;
  }
  absl::StatusOr<std::vector<Contact>> contacts = DetectContacts(*leg.model, leg.motion, {"foot"});
  ASSERT_TRUE(contacts.ok()) << contacts.status();
  ASSERT_EQ(contacts->size(), 2u);
  EXPECT_EQ((*contacts)[0].frame, "foot");
  EXPECT_EQ((*contacts)[0].first_frame, 0);
  EXPECT_EQ((*contacts)[0].frame_count, 15);
  EXPECT_LT(((*contacts)[0].position - Eigen::Vector3d(0.07, 0, 0)).norm(), 1e-9);
  EXPECT_EQ((*contacts)[1].first_frame, 30);
  EXPECT_EQ((*contacts)[1].frame_count, 15);
  EXPECT_LT(((*contacts)[1].position - Eigen::Vector3d(0.37, 0, 0)).norm(), 1e-9);

  // Runs shorter than min_frames are dropped; a ground far below puts nothing in contact; a
  // speed threshold above the swing's speed keeps the low swing frames (below 5 cm) in contact.
  ContactOptions longer;
  longer.min_frames = 16;
  EXPECT_TRUE(DetectContacts(*leg.model, leg.motion, {"foot"}, longer)->empty());
  ContactOptions below;
  below.ground_height = -0.2;
  EXPECT_TRUE(DetectContacts(*leg.model, leg.motion, {"foot"}, below)->empty());
  ContactOptions fast;
  fast.speed_threshold = 10.0;
  absl::StatusOr<std::vector<Contact>> wide =
      DetectContacts(*leg.model, leg.motion, {"foot"}, fast);
  ASSERT_TRUE(wide.ok());
  ASSERT_FALSE(wide->empty());
  EXPECT_EQ((*wide)[0].first_frame, 0);
  EXPECT_GT((*wide)[0].frame_count, 15);
}

TEST(DetectContactsTest, CmuClipHasAlternatingToeContacts) {
  KIN_REQUIRE_CMU(cmu);
  Motion m;
  m.frame_time = cmu->clip.frame_time;
  m.frames = cmu->clip.frames;
  absl::StatusOr<std::vector<Contact>> contacts =
      DetectContacts(*cmu->model, m, {"LeftToe_End", "RightToe_End"});
  ASSERT_TRUE(contacts.ok()) << contacts.status();
  std::vector<Contact> left, right;
  for (const Contact& c : *contacts) (c.frame == "LeftToe_End" ? left : right).push_back(c);
  EXPECT_GE(left.size(), 1u);
  EXPECT_GE(right.size(), 1u);
  for (const std::vector<Contact>* foot : {&left, &right}) {
    for (size_t i = 0; i + 1 < foot->size(); ++i) {
      EXPECT_LE((*foot)[i].first_frame + (*foot)[i].frame_count, (*foot)[i + 1].first_frame);
    }
    for (const Contact& c : *foot) {
      EXPECT_GE(c.frame_count, 3);
      // Planted: the toe stays within a few cm of its planted position over the run.
      for (int k = c.first_frame; k < c.first_frame + c.frame_count; ++k) {
        EXPECT_LT((WorldPoint(*cmu->model, m.frames.col(k), c.frame) - c.position).norm(), 0.05)
            << c.frame << " frame " << k;
      }
    }
  }
  // Stepping, not standing: each foot is planted on some frame where the other is not (the clip,
  // 131_01, is no walk cycle: one foot's plants are sometimes split by a brief lift, e.g. the
  // left toe at 370 (5 frames) then 385, so strict left / right alternation does not hold).
  auto planted = [](const std::vector<Contact>& foot, int k) {
    return std::any_of(foot.begin(), foot.end(), [k](const Contact& c) {
      return k >= c.first_frame && k < c.first_frame + c.frame_count;
    });
  };
  bool left_only = false, right_only = false;
  for (int k = 0; k < m.frame_count(); ++k) {
    left_only = left_only || (planted(left, k) && !planted(right, k));
    right_only = right_only || (planted(right, k) && !planted(left, k));
  }
  EXPECT_TRUE(left_only);
  EXPECT_TRUE(right_only);
  EXPECT_GE(left.size() + right.size(), 4u);
}

// ---------------------------------------------------------------------------------------------
// SolveMotion

SolveMotionOptions PlantedFeetAndHand(const Eigen::Vector3d& offset) {
  SolveMotionOptions o;
  o.ik.position_tolerance = 1e-4;
  o.ik.orientation_tolerance = 1e-3;
  o.contact_frames = {"LeftToe_End", "RightToe_End"};
  MotionGoal hand;
  hand.kind = MotionGoalKind::kOffset;
  hand.frame = "RightWrist";
  hand.offset = offset;
  o.goals.push_back(hand);
  return o;
}

// Every planted toe at its contact position over its run, the hand at the clip's position plus
// the offset, by FK of the solved frames; joint limits respected.
void ExpectGoalsMet(const Model& model, const Motion& clip, const SolveMotionResult& r,
                    const Eigen::Vector3d& offset, double tolerance) {
  ASSERT_EQ(r.motion.frame_count(), clip.frame_count());
  for (const Contact& c : r.contacts) {
    for (int k = c.first_frame; k < c.first_frame + c.frame_count; ++k) {
      EXPECT_LT((WorldPoint(model, r.motion.frames.col(k), c.frame) - c.position).norm(), tolerance)
          << c.frame << " frame " << k;
    }
  }
  for (int k = 0; k < clip.frame_count(); ++k) {
    const Eigen::Vector3d want = WorldPoint(model, clip.frames.col(k), "RightWrist") + offset;
    EXPECT_LT((WorldPoint(model, r.motion.frames.col(k), "RightWrist") - want).norm(), tolerance)
        << "hand, frame " << k;
    EXPECT_TRUE(WithinLimits(model, r.motion.frames.col(k), 1e-9)) << "frame " << k;
  }
}

TEST(SolveMotionTest, PlantedFeetAndOffsetHandOnCmuClip) {
  KIN_REQUIRE_CMU(cmu);
  const Motion clip = Cut(*cmu, 0, 120);
  const Eigen::Vector3d offset(0.10, 0, 0);
  absl::StatusOr<SolveMotionResult> r = SolveMotion(*cmu->model, clip, PlantedFeetAndHand(offset));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->contacts.empty());
  EXPECT_EQ(r->frames_converged, clip.frame_count());
  ExpectGoalsMet(*cmu->model, clip, *r, offset, 1.01e-4);
  const double clip_step = LargestStep(clip.frames);
  EXPECT_NEAR(r->clip_max_joint_step, clip_step, 1e-9);
  EXPECT_NEAR(r->max_joint_step, LargestStep(r->motion.frames), 1e-9);
  EXPECT_LT(r->max_joint_step, 3.0 * clip_step)
      << "frame " << r->max_joint_step_frame << "; the clip's own largest step " << clip_step;
  EXPECT_EQ(r->motion.frame_time, clip.frame_time);
}

TEST(SolveMotionTest, TwoThreadsMeetEveryGoal) {
  KIN_REQUIRE_CMU(cmu);
  const Motion clip = Cut(*cmu, 0, 120);
  const Eigen::Vector3d offset(0.10, 0, 0);
  SolveMotionOptions o = PlantedFeetAndHand(offset);
  absl::StatusOr<SolveMotionResult> serial = SolveMotion(*cmu->model, clip, o);
  o.threads = 2;
  absl::StatusOr<SolveMotionResult> parallel = SolveMotion(*cmu->model, clip, o);
  ASSERT_TRUE(serial.ok() && parallel.ok());
  EXPECT_THAT(parallel->chunk_starts, ::testing::ElementsAre(0, 60));
  for (int k = 0; k < clip.frame_count(); ++k) {
    EXPECT_EQ(parallel->frames[k].converged, serial->frames[k].converged) << "frame " << k;
  }
  ExpectGoalsMet(*cmu->model, clip, *parallel, offset, 1.01e-4);
  // The chunk before the seam is the serial solve itself.
  EXPECT_TRUE(parallel->motion.frames.leftCols(60).isApprox(serial->motion.frames.leftCols(60)));
}

TEST(SolveMotionTest, FollowClipWithoutOtherGoalsReturnsTheClip) {
  KIN_REQUIRE_CMU(cmu);
  const Motion clip = Cut(*cmu, 200, 30);
  SolveMotionOptions o;
  MotionGoal g;
  g.frame = "LeftWrist";
  g.orientation = true;
  o.goals.push_back(g);
  absl::StatusOr<SolveMotionResult> r = SolveMotion(*cmu->model, clip, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->frames_converged, 30);
  // The clip meets the goal at its seed: nothing moves.
  EXPECT_LT(r->max_position_error, 1e-9);
  for (int k = 0; k < 30; ++k) EXPECT_LT(r->frames[k].clip_deviation, 1e-9) << k;
}

// ---------------------------------------------------------------------------------------------
// RetargetMotion

TEST(RetargetMotionTest, OntoTheCmuSkeletonScaledBy13) {
  KIN_REQUIRE_CMU(cmu);
  Skeleton big = cmu->clip.skeleton;
  for (FrameSpec& f : big.frames) f.position *= 1.3;
  absl::StatusOr<std::shared_ptr<const Model>> target = CompileSkeleton(big);
  ASSERT_TRUE(target.ok()) << target.status();
  const Motion clip = Cut(*cmu, 0, 120);
  RetargetOptions o;
  o.ik.position_tolerance = 1e-4;
  absl::StatusOr<RetargetResult> r = RetargetMotion(*cmu->model, clip, **target, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->scale, 1.3, 1e-9);
  EXPECT_TRUE(r->root_moving);
  EXPECT_EQ(r->source_root_used, "Hips");
  EXPECT_EQ(r->target_root_used, "Hips");
  EXPECT_EQ(r->frames_converged, clip.frame_count());
  ASSERT_GE(r->end_effectors_used.size(), 5u);
  // Every end effector (the end sites) at 1.3 times its source world position.
  for (int k = 0; k < clip.frame_count(); ++k) {
    EXPECT_LE(r->tracking_error[k], 1e-4) << k;
    for (const auto& [s, t] : r->end_effectors_used) {
      const Eigen::Vector3d want = 1.3 * WorldPoint(*cmu->model, clip.frames.col(k), s);
      EXPECT_LT((WorldPoint(**target, r->motion.frames.col(k), t) - want).norm(), 1.5e-4)
          << t << " frame " << k;
    }
  }
}

TEST(RetargetMotionTest, PlantedToesStayPutOnTheScaledSkeleton) {
  KIN_REQUIRE_CMU(cmu);
  Skeleton big = cmu->clip.skeleton;
  for (FrameSpec& f : big.frames) f.position *= 1.3;
  std::shared_ptr<const Model> target = *CompileSkeleton(big);
  const Motion clip = Cut(*cmu, 0, 120);
  RetargetOptions o;
  o.ik.position_tolerance = 1e-4;
  o.contact_frames = {"LeftToe_End", "RightToe_End"};
  absl::StatusOr<RetargetResult> r = RetargetMotion(*cmu->model, clip, *target, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_FALSE(r->contacts.empty());
  EXPECT_EQ(r->frames_converged, clip.frame_count());
  for (const Contact& c : r->contacts) {
    // Planted at 1.3 times the source's mean toe position over the run (world, as the root
    // moves), and held there by the target's toe on every frame of the run.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = c.first_frame; k < c.first_frame + c.frame_count; ++k) {
      mean += WorldPoint(*cmu->model, clip.frames.col(k), c.frame);
    }
    mean *= 1.3 / c.frame_count;
    EXPECT_LT((c.position - mean).norm(), 1e-9) << c.frame << " at " << c.first_frame;
    for (int k = c.first_frame; k < c.first_frame + c.frame_count; ++k) {
      EXPECT_LT((WorldPoint(*target, r->motion.frames.col(k), c.frame) - c.position).norm(),
                1.01e-4)
          << c.frame << " frame " << k;
    }
  }
}

// TALOS' leg: the hip joints' common centre in base_link (leg_*_1_joint's origin; joints 2 and 3
// share it) and the straight leg's reach to the ankle (thigh 0.38 m + shin 0.325 m), from the
// URDF.
constexpr double kTalosLegReach = 0.38 + 0.325;
Eigen::Vector3d TalosHip(const std::string& ankle) {
  return Eigen::Vector3d(-0.02, ankle == "leg_left_6_link" ? 0.085 : -0.085, -0.27105);
}

// A goal a frame did not meet is either beyond the straight leg (and then missed by no more
// than its excess distance, plus 1 mm) or the leg holds a joint at one of its limits.
void ExpectUnmetGoalsExplained(const Model& talos, const Eigen::VectorXd& q, int k,
                               const std::vector<std::pair<std::string, Eigen::Vector3d>>& goals) {
  for (const auto& [ankle, goal] : goals) {
    const double error = (WorldPoint(talos, q, ankle) - goal).norm();
    if (error <= 1e-4) continue;
    const double distance = (goal - TalosHip(ankle)).norm();
    if (distance >= kTalosLegReach) {
      EXPECT_LT(error, distance - kTalosLegReach + 1e-3) << ankle << " frame " << k;
      continue;
    }
    const std::string side = ankle.substr(0, ankle.size() - std::string("6_link").size());
    bool at_limit = false;
    for (int j = 1; j <= 6; ++j) {
      const int f = talos.FindJoint(side + std::to_string(j) + "_joint")->value;
      const int v = talos.idx_v[f], i = talos.idx_q[f];
      at_limit = at_limit || q[i] <= talos.lower[v] + 1e-6 || q[i] >= talos.upper[v] - 1e-6;
    }
    EXPECT_TRUE(at_limit) << ankle << " frame " << k << ": goal within reach (" << distance
                          << " m), missed by " << error << " m, no joint at a limit";
  }
}

TEST(RetargetMotionTest, OntoTalosLegs) {
  KIN_REQUIRE_CMU(cmu);
  if (!std::ifstream(TalosPath()).good()) GTEST_SKIP() << "no " << TalosPath();
  absl::StatusOr<Skeleton> talos_skeleton = LoadUrdfFile(TalosPath());
  ASSERT_TRUE(talos_skeleton.ok()) << talos_skeleton.status();
  std::shared_ptr<const Model> talos = *CompileSkeleton(*talos_skeleton);
  const Motion clip = Cut(*cmu, 0, 240);
  RetargetOptions o;
  o.frame_map = {
      {"Hips", "base_link"}, {"LeftAnkle", "leg_left_6_link"}, {"RightAnkle", "leg_right_6_link"}};
  // CMU is Y-up facing +z; TALOS Z-up facing +x.
  o.source_to_target = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
  o.ik.position_tolerance = 1e-4;
  absl::StatusOr<RetargetResult> r = RetargetMotion(*cmu->model, clip, *talos, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->root_moving);
  EXPECT_EQ(r->target_root_used, "base_link");
  ASSERT_EQ(r->end_effectors_used.size(), 2u);
  const int n = clip.frame_count();
  const Eigen::Matrix3d c = o.source_to_target.toRotationMatrix();
  std::vector<double> errors;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd q = r->motion.frames.col(k);
    EXPECT_TRUE(WithinLimits(*talos, q, 1e-9)) << "frame " << k;
    // The goal recomputed here: the ankle relative to the hips, in the hips' axes (their rest
    // orientation is the identity), mapped to TALOS' axes and scaled; base_link is the world.
    Workspace ws(*cmu->model);
    const Pose hips =
        *ComputeFramePose(*cmu->model, ws, clip.frames.col(k), *cmu->model->FindFrame("Hips"));
    double worst = 0.0;
    std::vector<std::pair<std::string, Eigen::Vector3d>> goals;
    for (const auto& [s, t] : r->end_effectors_used) {
      const Eigen::Vector3d rel =
          hips.rotation.transpose() *
          (WorldPoint(*cmu->model, clip.frames.col(k), s) - hips.translation);
      goals.emplace_back(t, r->scale * c * rel);
      worst = std::max(worst, (WorldPoint(*talos, q, t) - goals.back().second).norm());
    }
    EXPECT_NEAR(r->tracking_error[k], worst, 1e-9) << "frame " << k;
    if (!r->frames[k].converged) ExpectUnmetGoalsExplained(*talos, q, k, goals);
    errors.push_back(worst);
  }
  std::sort(errors.begin(), errors.end());
  const double median = errors[n / 2];
  std::printf(
      "talos legs: scale %.4f, %d/%d frames converged, tracking error median %.4g m, "
      "max %.4g m, max joint step %.4g rad (frame %d)\n",
      r->scale, r->frames_converged, n, median, errors.back(), r->max_joint_step,
      r->max_joint_step_frame);
  // Measured: 209 of 240 converge; the others are explained above (reach, limits).
  EXPECT_GE(r->frames_converged, n * 8 / 10);
  EXPECT_LT(median, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Error paths

TEST(MotionIkErrorsTest, UnknownFramesAreNamed) {
  const Leg leg = MakeLeg();
  absl::StatusOr<std::vector<Contact>> c =
      DetectContacts(*leg.model, leg.motion, {"foot", "toe", "heel"});
  EXPECT_EQ(c.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(c.status().message(), HasSubstr("'toe', 'heel'"));
  SolveMotionOptions o;
  MotionGoal g;
  g.frame = "hand";
  o.goals.push_back(g);
  absl::StatusOr<SolveMotionResult> r = SolveMotion(*leg.model, leg.motion, o);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("'hand'"));
  RetargetOptions ro;
  ro.frame_map = {{"foot", "paw"}};
  absl::StatusOr<RetargetResult> rr = RetargetMotion(*leg.model, leg.motion, *leg.model, ro);
  EXPECT_EQ(rr.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(rr.status().message(), HasSubstr("'paw'"));
}

TEST(MotionIkErrorsTest, MalformedRequests) {
  const Leg leg = MakeLeg();
  SolveMotionOptions o;
  o.ik.seed = Eigen::VectorXd::Zero(leg.model->nq);
  absl::StatusOr<SolveMotionResult> r = SolveMotion(*leg.model, leg.motion, o);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("ik.seed"));

  Motion wrong = leg.motion;
  wrong.frames.conservativeResize(leg.model->nq + 1, Eigen::NoChange);
  r = SolveMotion(*leg.model, wrong, SolveMotionOptions{});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("motion.frames has 5 rows"));

  Motion no_time = leg.motion;
  no_time.frame_time = 0;
  EXPECT_EQ(DetectContacts(*leg.model, no_time, {"foot"}).status().code(),
            absl::StatusCode::kInvalidArgument);

  SolveMotionOptions range;
  MotionGoal g;
  g.frame = "foot";
  g.first_frame = 50;
  g.frame_count = 20;
  range.goals.push_back(g);
  r = SolveMotion(*leg.model, leg.motion, range);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("goals[0].frame_count = 20"));

  SolveMotionOptions threads;
  threads.threads = 0;
  EXPECT_EQ(SolveMotion(*leg.model, leg.motion, threads).status().code(),
            absl::StatusCode::kInvalidArgument);

  RetargetOptions ro;
  ro.ik.targets.emplace_back();
  EXPECT_EQ(RetargetMotion(*leg.model, leg.motion, *leg.model, ro).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace kin
