// SPDX-License-Identifier: Apache-2.0
// Motion clip utilities against closed forms: resampling a linear-in-time clip, cut indices,
// the loop / crossfade blend formulas and seam continuity, the mirror's world-pose closed form
// (M * world_T_f * M on the partner) on symmetric synthetic skeletons (ball, free, revolute and
// prismatic joints; a BVH text), and root-motion recomposition on the CMU clip and a free root.

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/bvh.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"
#include "kinematics/workspace.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

std::string ClipPath() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return std::string(dir ? dir : KIN_DEFAULT_MODELS_DIR) + "/bvh/cmu_131_01.bvh";
}

std::shared_ptr<const Model> Compile(const Skeleton& skeleton) {
  auto model = CompileSkeleton(skeleton);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? *model : nullptr;
}

FrameSpec Frame(const std::string& name, const std::string& parent, JointType type,
                const Eigen::Vector3d& position,
                const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ(),
                const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = position;
  f.axis = axis;
  f.orientation = orientation;
  return f;
}

Eigen::Quaterniond FromMatrix(const Eigen::Matrix3d& r) { return Eigen::Quaterniond(r); }

// Reflection across the plane x = 0 applied to a rotation: M R M.
Eigen::Matrix3d MirrorX(const Eigen::Matrix3d& r) {
  const Eigen::Matrix3d m = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  return m * r * m;
}

// A skeleton symmetric across x = 0: free pelvis, ball spine, revolute / prismatic / ball legs
// and arms with rotated rest frames; every axis-sign case of the mirror (revolute axis = +-M a,
// prismatic axis = +-M a).
Skeleton SymmetricSkeleton() {
  Skeleton s;
  s.name = "symmetric";
  s.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  s.frames.push_back(Frame("pelvis", "world", JointType::kFree, Eigen::Vector3d(0, 1, 0)));
  s.frames.push_back(Frame("spine", "pelvis", JointType::kBall, Eigen::Vector3d(0, 0.2, 0.01)));
  s.frames.push_back(Frame("head", "spine", JointType::kFixed, Eigen::Vector3d(0, 0.5, 0.1)));
  const Eigen::Quaterniond shoulder =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 0.5, 0.8).normalized()));
  const Eigen::Vector3d elbow_axis = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
  const Eigen::Vector3d slide_axis = Eigen::Vector3d(1, 1, 0).normalized();
  for (const int side : {1, -1}) {
    const std::string p = side > 0 ? "Left" : "Right";
    const std::string l = side > 0 ? "l_" : "r_";
    const double x = side;
    // Hip: revolute about x (M a = -a: the value keeps its sign).
    s.frames.push_back(Frame(p + "Hip", "pelvis", JointType::kRevolute,
                             Eigen::Vector3d(0.2 * x, -0.1, 0.05), Eigen::Vector3d::UnitX()));
    // Knee: revolute about an axis in the mirror plane (M a = a: the value flips).
    s.frames.push_back(Frame(p + "Knee", p + "Hip", JointType::kRevolute,
                             Eigen::Vector3d(0.05 * x, -0.4, 0),
                             Eigen::Vector3d(0, 1, 0.3).normalized()));
    s.frames.push_back(
        Frame(p + "Foot", p + "Knee", JointType::kBall, Eigen::Vector3d(0.01 * x, -0.4, 0.02)));
    // Slide: prismatic, the right axis is M times the left one (the value keeps its sign).
    s.frames.push_back(Frame(p + "Slide", p + "Foot", JointType::kPrismatic,
                             Eigen::Vector3d(0.03 * x, 0, 0.1),
                             Eigen::Vector3d(x * slide_axis.x(), slide_axis.y(), 0)));
    // Shoulder: a rotated rest frame (right = M R M); elbow axis: right = -M a.
    s.frames.push_back(
        Frame(p + "Shoulder", "spine", JointType::kFixed, Eigen::Vector3d(0.15 * x, 0.4, 0),
              Eigen::Vector3d::UnitZ(),
              side > 0 ? shoulder : FromMatrix(MirrorX(shoulder.toRotationMatrix()))));
    s.frames.push_back(Frame(
        p + "Elbow", p + "Shoulder", JointType::kRevolute, Eigen::Vector3d(0.1 * x, 0.02, 0.3),
        side > 0 ? elbow_axis : Eigen::Vector3d(elbow_axis.x(), -elbow_axis.y(), -elbow_axis.z())));
    s.frames.push_back(
        Frame(l + "tip", p + "Elbow", JointType::kFixed, Eigen::Vector3d(0.2 * x, 0.01, 0.02)));
    // Wrist: a ball under a rotated frame.
    s.frames.push_back(
        Frame(p + "Wrist", p + "Elbow", JointType::kBall, Eigen::Vector3d(0.25 * x, 0, 0)));
  }
  return s;
}

// Its partners, written out (not the library's name rule).
std::string SymmetricPartner(const std::string& name) {
  static const std::map<std::string, std::string> pairs = [] {
    std::map<std::string, std::string> m;
    for (const char* part : {"Hip", "Knee", "Foot", "Slide", "Shoulder", "Elbow", "Wrist"}) {
      m[std::string("Left") + part] = std::string("Right") + part;
      m[std::string("Right") + part] = std::string("Left") + part;
    }
    m["l_tip"] = "r_tip";
    m["r_tip"] = "l_tip";
    return m;
  }();
  const auto it = pairs.find(name);
  return it == pairs.end() ? name : it->second;
}

Motion RandomMotion(const Model& model, int frames, uint64_t seed, double frame_time = 1.0 / 30) {
  Rng rng(seed);
  Motion m;
  m.frame_time = frame_time;
  m.frames.resize(model.nq, frames);
  for (int k = 0; k < frames; ++k) m.frames.col(k) = RandomConfiguration(model, rng);
  return m;
}

std::vector<Pose> Fk(const Model& model, const Eigen::VectorXd& q) {
  Workspace ws(model);
  EXPECT_TRUE(ForwardKinematics(model, ws, q).ok());
  return ws.world_T_frame;
}

// The mirror's closed form on every frame of every configuration.
void ExpectMirrored(const Model& model, const Motion& motion, const Motion& mirrored, int axis,
                    const std::function<std::string(const std::string&)>& partner_of) {
  ASSERT_EQ(mirrored.frames.rows(), motion.frames.rows());
  ASSERT_EQ(mirrored.frame_count(), motion.frame_count());
  EXPECT_EQ(mirrored.frame_time, motion.frame_time);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(axis, axis) = -1;
  int paired = 0;
  for (int k = 0; k < motion.frame_count(); ++k) {
    const std::vector<Pose> original = Fk(model, motion.frames.col(k));
    const std::vector<Pose> result = Fk(model, mirrored.frames.col(k));
    for (int f = 0; f < model.num_frames(); ++f) {
      const std::string partner = partner_of(model.frame_names[f]);
      const int g = model.frame_by_name.at(partner);
      if (g != f) ++paired;
      const Eigen::Matrix3d expected_r = m * original[f].rotation * m;
      const Eigen::Vector3d expected_p = m * original[f].translation;
      EXPECT_LT((result[g].rotation - expected_r).norm(), 1e-9)
          << "frame " << k << " " << model.frame_names[f] << " -> " << partner;
      EXPECT_LT((result[g].translation - expected_p).norm(), 1e-9)
          << "frame " << k << " " << model.frame_names[f] << " -> " << partner;
    }
  }
  EXPECT_GT(paired, 0);
}

// ---------------------------------------------------------------- CheckMotion

TEST(CheckMotionTest, NamesTheFieldAndValue) {
  auto model = Compile(SymmetricSkeleton());
  Motion m = RandomMotion(*model, 3, 1);
  EXPECT_TRUE(CheckMotion(*model, m).ok());
  Motion bad = m;
  bad.frame_time = 0;
  EXPECT_EQ(CheckMotion(*model, bad).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(CheckMotion(*model, bad).message(), HasSubstr("frame_time = 0"));
  bad.frame_time = std::nan("");
  EXPECT_THAT(CheckMotion(*model, bad).message(), HasSubstr("frame_time = nan"));
  bad = m;
  bad.frames.conservativeResize(model->nq - 1, 3);
  EXPECT_THAT(CheckMotion(*model, bad).message(), HasSubstr("rows"));
  bad = m;
  bad.frames.resize(model->nq, 0);
  EXPECT_THAT(CheckMotion(*model, bad).message(), HasSubstr("0 columns"));
  bad = m;
  bad.frames(5, 2) = std::nan("");
  const absl::Status s = CheckMotion(*model, bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("frames[2].configuration[5]"));
}

// ---------------------------------------------------------------- ResampleMotion

TEST(ResampleMotionTest, SameRateIsTheIdentity) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 12, 2, 1.0 / 30);
  auto out = ResampleMotion(*model, m, 30.0);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->frame_count(), 12);
  EXPECT_DOUBLE_EQ(out->frame_time, 1.0 / 30);
  EXPECT_LT((out->frames - m.frames).cwiseAbs().maxCoeff(), 1e-12);
}

// A clip linear in time (scalars a + b t, the ball turning at a constant rate about a fixed
// axis, the free position linear): linear + slerp and cubic + slerp resampling are exact.
TEST(ResampleMotionTest, LinearInTimeClipIsExact) {
  Skeleton s;
  s.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  s.frames.push_back(Frame("root", "world", JointType::kFree, Eigen::Vector3d(0, 1, 0)));
  s.frames.push_back(Frame("a", "root", JointType::kRevolute, Eigen::Vector3d(1, 0, 0)));
  s.frames.push_back(Frame("b", "a", JointType::kPrismatic, Eigen::Vector3d(1, 0, 0)));
  s.frames.push_back(Frame("c", "b", JointType::kBall, Eigen::Vector3d(0, 1, 0)));
  auto model = Compile(s);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  auto at = [&](double t) {
    Eigen::VectorXd q(model->nq);
    q.segment<3>(0) = Eigen::Vector3d(1 + 2 * t, -t, 0.5 * t);
    StoreQuaternion(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + 0.8 * t, axis)), &q[3]);
    q[7] = -0.4 + 1.5 * t;
    q[8] = 0.2 - 0.7 * t;
    StoreQuaternion(Eigen::Quaterniond(Eigen::AngleAxisd(-0.5 + 1.1 * t, axis)), &q[9]);
    return q;
  };
  Motion m;
  m.frame_time = 0.1;
  m.frames.resize(model->nq, 11);  // 1 second
  for (int k = 0; k < 11; ++k) m.frames.col(k) = at(k * 0.1);
  for (const ScalarInterpolation scalar :
       {ScalarInterpolation::kLinear, ScalarInterpolation::kCubic}) {
    InterpolationOptions options;
    options.scalar = scalar;
    auto out = ResampleMotion(*model, m, 48.0, options);
    ASSERT_TRUE(out.ok()) << out.status();
    ASSERT_EQ(out->frame_count(), 49);  // 0, 1/48, ..., 48/48 = the end
    EXPECT_DOUBLE_EQ(out->frame_time, 1.0 / 48);
    for (int j = 0; j < out->frame_count(); ++j) {
      const Eigen::VectorXd expected = at(j / 48.0);
      Eigen::VectorXd dq(model->nv);
      Difference(*model, expected, out->frames.col(j), dq);
      EXPECT_LT(dq.cwiseAbs().maxCoeff(), 1e-9) << "frame " << j;
    }
  }
  // The last frame is at or before the end: 6.5 Hz over 1 s gives 0, ..., 6 / 6.5.
  auto out = ResampleMotion(*model, m, 6.5);
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->frame_count(), 7);
}

TEST(ResampleMotionTest, OneFrameStaysOneFrame) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 1, 20);
  auto out = ResampleMotion(*model, m, 120.0);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->frame_count(), 1);
  EXPECT_LT((out->frames - m.frames).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_DOUBLE_EQ(out->frame_time, 1.0 / 120);
}

TEST(ResampleMotionTest, RefusesBadRates) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 4, 3);
  EXPECT_EQ(ResampleMotion(*model, m, 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(ResampleMotion(*model, m, -2).status().message(), HasSubstr("rate_hz = -2"));
  EXPECT_EQ(ResampleMotion(*model, m, std::nan("")).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ResampleMotion(*model, m, 1e12).status().code(), absl::StatusCode::kResourceExhausted);
}

// ---------------------------------------------------------------- CutMotion

TEST(CutMotionTest, Indices) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 10, 4);
  auto cut = CutMotion(m, 3, 4);
  ASSERT_TRUE(cut.ok());
  ASSERT_EQ(cut->frame_count(), 4);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(cut->frames.col(k), m.frames.col(3 + k));
  EXPECT_EQ(cut->frame_time, m.frame_time);
  auto rest = CutMotion(m, 7, 0);
  ASSERT_TRUE(rest.ok());
  ASSERT_EQ(rest->frame_count(), 3);
  EXPECT_EQ(rest->frames.col(2), m.frames.col(9));
  EXPECT_TRUE(CutMotion(m, 0, 10).ok());
  EXPECT_TRUE(CutMotion(m, 9, 1).ok());
  for (const auto& [first, count] :
       std::vector<std::pair<int, int>>{{-1, 1}, {10, 0}, {3, 8}, {0, -1}}) {
    const absl::Status s = CutMotion(m, first, count).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << first << " " << count;
  }
  EXPECT_THAT(CutMotion(m, 10, 0).status().message(), HasSubstr("first_frame = 10"));
  EXPECT_THAT(CutMotion(m, 3, 8).status().message(), HasSubstr("frame_count = 8"));
}

// ---------------------------------------------------------------- BlendConfigurations

TEST(BlendConfigurationsTest, ClosedForms) {
  auto model = Compile(SymmetricSkeleton());
  Rng rng(5);
  const Eigen::VectorXd a = RandomConfiguration(*model, rng);
  Eigen::VectorXd b = RandomConfiguration(*model, rng);
  const int spine = model->idx_q[model->frame_by_name.at("spine")];
  const int hip = model->idx_q[model->frame_by_name.at("LeftHip")];
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.4, 0.5).normalized();
  Eigen::VectorXd a2 = a;
  StoreQuaternion(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, axis)), &a2[spine]);
  // b's spine: the same axis at 1.6 rad, stored with w < 0 (shortest arc must ignore the sign).
  Eigen::Quaterniond qb(Eigen::AngleAxisd(1.6, axis));
  qb.coeffs() *= -1;
  StoreQuaternion(qb, &b[spine]);
  for (const double w : {0.0, 0.25, 0.5, 1.0}) {
    const Eigen::VectorXd out = BlendConfigurations(*model, a2, b, w);
    EXPECT_NEAR(out[hip], (1 - w) * a2[hip] + w * b[hip], 1e-15);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[k], (1 - w) * a2[k] + w * b[k], 1e-15);
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(0.4 + w * 1.2, axis));
    EXPECT_NEAR(std::abs(LoadQuaternion(&out[spine]).dot(expected)), 1.0, 1e-12) << w;
  }
  EXPECT_TRUE(BlendConfigurations(*model, a, b, 0.0).isApprox(a, 1e-15));
}

// ---------------------------------------------------------------- LoopMotion

// Two scalar joints following sines whose period does not fit the clip: a visible seam.
struct SineClip {
  std::shared_ptr<const Model> model;
  Motion motion;
};
SineClip MakeSineClip(int frames) {
  Skeleton s;
  s.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  s.frames.push_back(Frame("a", "world", JointType::kRevolute, Eigen::Vector3d(0, 1, 0)));
  s.frames.push_back(
      Frame("b", "a", JointType::kRevolute, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitX()));
  s.frames.push_back(Frame("c", "b", JointType::kBall, Eigen::Vector3d(1, 0, 0)));
  SineClip clip;
  clip.model = Compile(s);
  clip.motion.frame_time = 1.0 / 30;
  clip.motion.frames.resize(clip.model->nq, frames);
  for (int k = 0; k < frames; ++k) {
    const double t = k / 30.0;
    clip.motion.frames(0, k) = std::sin(2.0 * t);
    clip.motion.frames(1, k) = 0.5 * std::cos(1.3 * t + 0.2);
    const Eigen::Quaterniond r(
        Eigen::AngleAxisd(0.8 * std::sin(1.7 * t), Eigen::Vector3d(0, 0.6, 0.8)));
    StoreQuaternion(r, &clip.motion.frames(2, k));
  }
  return clip;
}

double Step(const Model& model, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd dq(model.nv);
  Difference(model, a, b, dq);
  return dq.norm();
}

TEST(LoopMotionTest, SeamIsContinuousAndTheRestUnchanged) {
  const SineClip clip = MakeSineClip(100);
  const Model& model = *clip.model;
  const Motion& m = clip.motion;
  const int b = 20;
  auto loop = LoopMotion(model, m, b);
  ASSERT_TRUE(loop.ok()) << loop.status();
  ASSERT_EQ(loop->frame_count(), 80);
  for (int k = b; k < 80; ++k) EXPECT_EQ(loop->frames.col(k), m.frames.col(k)) << k;
  // The blend formula on the scalar joints (smoothstep written out here).
  for (int i = 0; i < b; ++i) {
    const double x = (i + 1.0) / (b + 1.0);
    const double w = 3 * x * x - 2 * x * x * x;
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(loop->frames(j, i), (1 - w) * m.frames(j, 100 - b + i) + w * m.frames(j, i),
                  1e-15);
    }
  }
  double max_step = 0;
  for (int k = 0; k + 1 < 100; ++k) {
    max_step = std::max(max_step, Step(model, m.frames.col(k), m.frames.col(k + 1)));
  }
  const double original_seam = Step(model, m.frames.col(99), m.frames.col(0));
  ASSERT_GT(original_seam, 5 * max_step);  // the test is meaningful: the clip has a seam
  const double seam = Step(model, loop->frames.col(79), loop->frames.col(0));
  EXPECT_LT(seam, 1.5 * max_step);
  // No step inside the loop is much larger than a normal one either.
  for (int k = 0; k + 1 < 80; ++k) {
    EXPECT_LT(Step(model, loop->frames.col(k), loop->frames.col(k + 1)), 3 * max_step) << k;
  }
}

TEST(LoopMotionTest, BlendFramesRange) {
  const SineClip clip = MakeSineClip(10);
  auto same = LoopMotion(*clip.model, clip.motion, 0);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->frames, clip.motion.frames);
  EXPECT_TRUE(LoopMotion(*clip.model, clip.motion, 5).ok());
  EXPECT_EQ(LoopMotion(*clip.model, clip.motion, 6).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(LoopMotion(*clip.model, clip.motion, -1).status().message(),
              HasSubstr("blend_frames = -1"));
}

// ---------------------------------------------------------------- CrossfadeMotions

TEST(CrossfadeMotionsTest, StartsAsAEndsAsBWithMonotoneWeights) {
  const SineClip clip = MakeSineClip(30);
  const Model& model = *clip.model;
  Motion a = clip.motion;
  Motion b = clip.motion;
  a.frames.row(0).setConstant(0.0);
  b.frames.conservativeResize(Eigen::NoChange, 25);
  b.frames.row(0).setConstant(1.0);
  const int k = 10;
  auto out = CrossfadeMotions(model, a, b, k);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->frame_count(), 30 + 25 - k);
  for (int f = 0; f < 20; ++f) EXPECT_EQ(out->frames.col(f), a.frames.col(f));
  for (int f = 0; f < 15; ++f) EXPECT_EQ(out->frames.col(30 + f), b.frames.col(k + f));
  double previous = 0.0;
  for (int i = 0; i < k; ++i) {
    const double w = out->frames(0, 20 + i);  // a = 0, b = 1: the weight itself
    EXPECT_GT(w, previous);
    EXPECT_LT(w, 1.0);
    const double x = (i + 1.0) / (k + 1.0);
    EXPECT_NEAR(w, 3 * x * x - 2 * x * x * x, 1e-15);
    previous = w;
  }
}

TEST(CrossfadeMotionsTest, Refusals) {
  const SineClip clip = MakeSineClip(8);
  Motion b = clip.motion;
  b.frame_time = 1.0 / 60;
  const absl::Status s = CrossfadeMotions(*clip.model, clip.motion, b, 2).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("a.frame_time = 0.03333"));
  EXPECT_THAT(s.message(), HasSubstr("b.frame_time = 0.01666"));
  EXPECT_EQ(CrossfadeMotions(*clip.model, clip.motion, clip.motion, 9).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(CrossfadeMotions(*clip.model, clip.motion, clip.motion, 8).ok());
  Motion bad = clip.motion;
  bad.frames(0, 3) = std::nan("");
  EXPECT_THAT(CrossfadeMotions(*clip.model, clip.motion, bad, 2).status().message(),
              HasSubstr("b: frames[3]"));
}

// ---------------------------------------------------------------- MirrorMotion

TEST(MirrorPartnerNameTest, Rules) {
  EXPECT_EQ(MirrorPartnerName("LeftArm"), "RightArm");
  EXPECT_EQ(MirrorPartnerName("RightArm:Zrotation"), "LeftArm:Zrotation");
  EXPECT_EQ(MirrorPartnerName("left_hand"), "right_hand");
  EXPECT_EQ(MirrorPartnerName("LHipJoint"), "RHipJoint");
  EXPECT_EQ(MirrorPartnerName("RThumb"), "LThumb");
  EXPECT_EQ(MirrorPartnerName("LowerBack"), "LowerBack");
  EXPECT_EQ(MirrorPartnerName("l_arm"), "r_arm");
  EXPECT_EQ(MirrorPartnerName("R_leg"), "L_leg");
  EXPECT_EQ(MirrorPartnerName("hand_l"), "hand_r");
  EXPECT_EQ(MirrorPartnerName("arm_R:Xrotation"), "arm_L:Xrotation");
  EXPECT_EQ(MirrorPartnerName("arm_lower"), "arm_lower");
  EXPECT_EQ(MirrorPartnerName("Spine"), "Spine");
}

TEST(MirrorMotionTest, WorldPoseClosedFormOnASymmetricSkeleton) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 20, 6);
  auto mirrored = MirrorMotion(*model, m, {});
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  ExpectMirrored(*model, m, *mirrored, 0, SymmetricPartner);
  // Twice is the identity.
  auto twice = MirrorMotion(*model, *mirrored, {});
  ASSERT_TRUE(twice.ok());
  EXPECT_EQ(twice->frames, m.frames);
}

TEST(MirrorMotionTest, ExplicitPairsGiveTheSameResult) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 5, 7);
  MirrorOptions options;
  for (const char* part : {"Hip", "Knee", "Foot", "Slide", "Shoulder", "Elbow", "Wrist"}) {
    options.pairs.push_back({std::string("Right") + part, std::string("Left") + part});
  }
  options.pairs.push_back({"l_tip", "r_tip"});
  auto mirrored = MirrorMotion(*model, m, options);
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  ExpectMirrored(*model, m, *mirrored, 0, SymmetricPartner);
  options.pairs.push_back({"head", "nope"});
  EXPECT_EQ(MirrorMotion(*model, m, options).status().code(), absl::StatusCode::kNotFound);
  options.pairs.back() = {"LeftHip", "head"};
  EXPECT_THAT(MirrorMotion(*model, m, options).status().message(), HasSubstr("already paired"));
}

// The same skeleton built symmetric across z = 0 instead, mirrored with axis 2.
TEST(MirrorMotionTest, OtherAxis) {
  Skeleton s = SymmetricSkeleton();
  // Swap x and z in every rest placement and axis: a symmetric skeleton across z = 0.
  Eigen::Matrix3d p;
  p << 0, 0, 1, 0, 1, 0, 1, 0, 0;
  for (FrameSpec& f : s.frames) {
    f.position = p * f.position;
    f.axis = p * f.axis;
    // p is a reflection itself; conjugating keeps a rotation.
    f.orientation = Eigen::Quaterniond(p * f.orientation.toRotationMatrix() * p);
  }
  auto model = Compile(s);
  const Motion m = RandomMotion(*model, 5, 8);
  MirrorOptions z_axis;
  z_axis.axis = 2;
  auto mirrored = MirrorMotion(*model, m, z_axis);
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  ExpectMirrored(*model, m, *mirrored, 2, SymmetricPartner);
  // Across x = 0 this skeleton is not symmetric.
  EXPECT_EQ(MirrorMotion(*model, m, {}).status().code(), absl::StatusCode::kInvalidArgument);
  MirrorOptions bad_axis;
  bad_axis.axis = 3;
  EXPECT_EQ(MirrorMotion(*model, m, bad_axis).status().code(), absl::StatusCode::kInvalidArgument);
}

// A symmetric BVH text: one revolute / prismatic frame per channel, pairs by name.
TEST(MirrorMotionTest, SymmetricBvhSkeleton) {
  const std::string text = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 10 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftUpLeg
  {
    OFFSET 2 -1 0.5
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLeg
    {
      OFFSET 0.5 -5 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      End Site
      {
        OFFSET 0 -5 1
      }
    }
  }
  JOINT RightUpLeg
  {
    OFFSET -2 -1 0.5
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightLeg
    {
      OFFSET -0.5 -5 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      End Site
      {
        OFFSET 0 -5 1
      }
    }
  }
  JOINT Spine
  {
    OFFSET 0 3 0
    CHANNELS 3 Zrotation Yrotation Xrotation
  }
}
MOTION
Frames: 0
Frame Time: 0.0333333
)";
  auto clip = ParseBvh(text);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  const Motion m = RandomMotion(*model, 10, 9);
  auto mirrored = MirrorMotion(*model, m, {});
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  auto swap = [](const std::string& name) {
    std::string out = name;
    if (name.rfind("Left", 0) == 0) out = "Right" + name.substr(4);
    if (name.rfind("Right", 0) == 0) out = "Left" + name.substr(5);
    return out;
  };
  ExpectMirrored(*model, m, *mirrored, 0, swap);
  // The usual BVH rule across x: X positions and Y / Z rotations change sign on the root.
  EXPECT_EQ(mirrored->frames(0, 3), -m.frames(0, 3));
  EXPECT_EQ(mirrored->frames(1, 3), m.frames(1, 3));
  EXPECT_EQ(mirrored->frames(3, 3), -m.frames(3, 3));  // Zrotation
  EXPECT_EQ(mirrored->frames(4, 3), -m.frames(4, 3));  // Yrotation
  EXPECT_EQ(mirrored->frames(5, 3), m.frames(5, 3));   // Xrotation
}

// Mimic joints: fingers following the elbows (value = 2 * elbow + 0.1) mirror when their axes
// map with the same sign as their leaders'; otherwise refused.
TEST(MirrorMotionTest, MimicJoints) {
  for (const bool consistent : {true, false}) {
    SCOPED_TRACE(consistent);
    Skeleton s = SymmetricSkeleton();
    for (const std::string side : {"Left", "Right"}) {
      FrameSpec f = Frame(side + "Finger", side + "Elbow", JointType::kRevolute,
                          Eigen::Vector3d(side == "Left" ? 0.1 : -0.1, 0.2, 0),
                          consistent ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
      f.mimic = Mimic{side + "Elbow", 2.0, 0.1};
      s.frames.push_back(f);
    }
    auto model = Compile(s);
    const Motion m = RandomMotion(*model, 6, 18);
    auto mirrored = MirrorMotion(*model, m, {});
    if (consistent) {
      ASSERT_TRUE(mirrored.ok()) << mirrored.status();
      ExpectMirrored(*model, m, *mirrored, 0, [](const std::string& name) {
        if (name == "LeftFinger") return std::string("RightFinger");
        if (name == "RightFinger") return std::string("LeftFinger");
        return SymmetricPartner(name);
      });
    } else {
      EXPECT_EQ(mirrored.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_THAT(mirrored.status().message(), HasSubstr("mimic"));
    }
  }
}

TEST(MirrorMotionTest, RefusesAnAsymmetricSkeletonNamingThePair) {
  {
    Skeleton s = SymmetricSkeleton();
    for (FrameSpec& f : s.frames) {
      if (f.name == "RightKnee") f.position.x() += 1e-3;
    }
    auto model = Compile(s);
    const absl::Status st = MirrorMotion(*model, RandomMotion(*model, 2, 10), {}).status();
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(st.message(), HasSubstr("RightKnee"));
    EXPECT_THAT(st.message(), HasSubstr("rest position"));
  }
  {
    Skeleton s = SymmetricSkeleton();
    for (FrameSpec& f : s.frames) {
      if (f.name == "LeftElbow") f.axis = Eigen::Vector3d::UnitX();
    }
    auto model = Compile(s);
    const absl::Status st = MirrorMotion(*model, RandomMotion(*model, 2, 11), {}).status();
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(st.message(), HasSubstr("LeftElbow"));
    EXPECT_THAT(st.message(), HasSubstr("axis"));
  }
  {
    Skeleton s = SymmetricSkeleton();
    for (FrameSpec& f : s.frames) {
      if (f.name == "RightFoot") f.type = JointType::kRevolute;
    }
    auto model = Compile(s);
    const absl::Status st = MirrorMotion(*model, RandomMotion(*model, 2, 12), {}).status();
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(st.message(), HasSubstr("joint types"));
  }
}

// The CMU skeleton is not symmetric at rest (LeftHip's offset 1.24777 vs RightHip's -1.18320):
// refused, naming the first asymmetric pair.
TEST(MirrorMotionTest, CmuClipIsNotSymmetric) {
  if (!std::ifstream(ClipPath()).good()) {
    GTEST_SKIP() << "shared models folder absent (" << ClipPath()
                 << "): set KIN_MODELS_DIR to run the BVH clip tests";
  }
  auto clip = LoadBvhFile(ClipPath());
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  const Motion m{clip->frame_time, clip->frames.leftCols(3)};
  const absl::Status st = MirrorMotion(*model, m, {}).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("LeftHip"));
  EXPECT_THAT(st.message(), HasSubstr("rest position"));
}

// ---------------------------------------------------------------- ExtractRootMotion

Pose GroundPose(const RootTrajectory& t, int k) {
  Pose g;
  g.rotation = Eigen::AngleAxisd(t.heading[k], Eigen::Vector3d::Unit(t.up_axis)).toRotationMatrix();
  g.translation = t.position.col(k);
  return g;
}

// Frames at or below `root` (by the parent array).
std::vector<int> Subtree(const Model& model, int root) {
  std::vector<int> out;
  for (int f = 0; f < model.num_frames(); ++f) {
    int g = f;
    while (g > 0 && g != root) g = model.parent[g];
    if (g == root) out.push_back(f);
  }
  return out;
}

void ExpectRecomposes(const Model& model, const Motion& m, const RootMotionResult& r,
                      double tolerance) {
  ASSERT_TRUE(CheckMotion(model, r.in_place).ok());
  ASSERT_EQ(r.in_place.frame_count(), m.frame_count());
  ASSERT_EQ(r.trajectory.position.cols(), m.frame_count());
  ASSERT_EQ(static_cast<int>(r.trajectory.heading.size()), m.frame_count());
  const int root = model.frame_by_name.at(r.root_frame);
  const std::vector<int> frames = Subtree(model, root);
  ASSERT_GT(frames.size(), 1u);
  const int up = r.trajectory.up_axis;
  for (int k = 0; k < m.frame_count(); ++k) {
    const std::vector<Pose> original = Fk(model, m.frames.col(k));
    const std::vector<Pose> in_place = Fk(model, r.in_place.frames.col(k));
    const Pose g = GroundPose(r.trajectory, k);
    for (const int f : frames) {
      const Pose back = g * in_place[f];
      ASSERT_LT((back.translation - original[f].translation).norm(), tolerance)
          << "frame " << k << " " << model.frame_names[f];
      ASSERT_LT((back.rotation - original[f].rotation).norm(), 1e-9)
          << "frame " << k << " " << model.frame_names[f];
    }
    // In place: no horizontal position, no heading.
    for (int a = 0; a < 3; ++a) {
      if (a != up) {
        EXPECT_NEAR(in_place[root].translation[a], 0.0, tolerance) << k;
      }
    }
    EXPECT_NEAR(r.trajectory.position(up, k), 0.0, 0.0);
    const Eigen::Quaterniond q(in_place[root].rotation);
    EXPECT_NEAR(q.vec()[up], 0.0, 1e-9) << k;  // twist about up removed
    if (k > 0) {
      EXPECT_LE(std::abs(r.trajectory.heading[k] - r.trajectory.heading[k - 1]), kPi) << k;
    }
  }
}

TEST(ExtractRootMotionTest, CmuClipRecomposes) {
  if (!std::ifstream(ClipPath()).good()) {
    GTEST_SKIP() << "shared models folder absent (" << ClipPath()
                 << "): set KIN_MODELS_DIR to run the BVH clip tests";
  }
  auto clip = LoadBvhFile(ClipPath());
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  const Motion m{clip->frame_time, clip->frames};
  auto r = ExtractRootMotion(*model, m);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->root_frame, "Hips");
  ExpectRecomposes(*model, m, *r, 1e-9);
  // The clip travels: the trajectory is not trivial.
  EXPECT_GT(
      (r->trajectory.position.col(m.frame_count() - 1) - r->trajectory.position.col(0)).norm(),
      1.0);
}

TEST(ExtractRootMotionTest, FreeRootClosedForm) {
  auto model = Compile(SymmetricSkeleton());
  Motion m = RandomMotion(*model, 40, 13);
  // Heading turning through several whole turns, a small tilt, positions far away.
  for (int k = 0; k < 40; ++k) {
    const double heading = 0.5 * k - 3.0;
    const Eigen::Quaterniond q = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 0, 1).normalized());
    m.frames.col(k).segment<3>(0) = Eigen::Vector3d(3.0 * k, 0.9, -2.0 * k);
    StoreQuaternion(q, &m.frames(3, k));
  }
  auto r = ExtractRootMotion(*model, m, 1);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->root_frame, "pelvis");
  ExpectRecomposes(*model, m, *r, 1e-9);
  // pelvis rest position (0, 1, 0) + the free position.
  for (int k = 0; k < 40; ++k) {
    EXPECT_NEAR(r->trajectory.heading[k], 0.5 * k - 3.0, 1e-12) << k;
    EXPECT_NEAR(r->trajectory.position(0, k), 3.0 * k, 1e-12);
    EXPECT_NEAR(r->trajectory.position(2, k), -2.0 * k, 1e-12);
  }
  // Z-up works too (a different split, same recomposition).
  auto rz = ExtractRootMotion(*model, m, 2);
  ASSERT_TRUE(rz.ok()) << rz.status();
  ExpectRecomposes(*model, m, *rz, 1e-9);
}

// A BVH root with another rotation order (Y X Z) and the up axis y or z.
TEST(ExtractRootMotionTest, BvhRootInAnotherChannelOrder) {
  const std::string text = R"(HIERARCHY
ROOT Hips
{
  OFFSET 1 10 -2
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Spine
  {
    OFFSET 0 3 0.5
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 2 0
    }
  }
}
MOTION
Frames: 0
Frame Time: 0.0333333
)";
  auto clip = ParseBvh(text);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  Motion m = RandomMotion(*model, 30, 19);
  for (int k = 0; k < 30; ++k) m.frames.col(k).head<3>() *= 100.0;
  for (const int up : {1, 2}) {
    SCOPED_TRACE(up);
    auto r = ExtractRootMotion(*model, m, up);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->root_frame, "Hips");
    ExpectRecomposes(*model, m, *r, 1e-9);
  }
}

TEST(ExtractRootMotionTest, Refusals) {
  auto model = Compile(SymmetricSkeleton());
  const Motion m = RandomMotion(*model, 2, 14);
  EXPECT_EQ(ExtractRootMotion(*model, m, 3).status().code(), absl::StatusCode::kInvalidArgument);
  Skeleton s = SymmetricSkeleton();
  s.frames.push_back(Frame("prop", "world", JointType::kFixed, Eigen::Vector3d(1, 0, 0)));
  auto two = Compile(s);
  const absl::Status st = ExtractRootMotion(*two, RandomMotion(*two, 2, 15)).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("2 children"));
  Skeleton arm;
  arm.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  arm.frames.push_back(Frame("link1", "world", JointType::kRevolute, Eigen::Vector3d::Zero()));
  auto arm_model = Compile(arm);
  EXPECT_THAT(ExtractRootMotion(*arm_model, RandomMotion(*arm_model, 2, 16)).status().message(),
              HasSubstr("neither a free joint"));
}

// ---------------------------------------------------------------- EulerAngles

TEST(EulerAnglesTest, ReconstructsAndPicksTheNearestTriple) {
  Rng rng(17);
  const std::vector<std::array<int, 3>> orders = {{2, 1, 0}, {2, 0, 1}, {0, 1, 2}, {1, 0, 2}};
  for (const auto& axes : orders) {
    for (int n = 0; n < 200; ++n) {
      const Eigen::Matrix3d r = RandomQuaternion(rng).toRotationMatrix();
      const Eigen::Vector3d reference(rng.Uniform(-10, 10), rng.Uniform(-10, 10),
                                      rng.Uniform(-10, 10));
      const Eigen::Vector3d e = internal::EulerAngles(r, axes, reference);
      const Eigen::Matrix3d back = (Eigen::AngleAxisd(e[0], Eigen::Vector3d::Unit(axes[0])) *
                                    Eigen::AngleAxisd(e[1], Eigen::Vector3d::Unit(axes[1])) *
                                    Eigen::AngleAxisd(e[2], Eigen::Vector3d::Unit(axes[2])))
                                       .toRotationMatrix();
      EXPECT_LT((back - r).norm(), 1e-12);
      for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(e[k] - reference[k]), kPi + 1e-12);
    }
  }
  // Near a known triple, that triple comes back (not its equivalent).
  const Eigen::Vector3d known(2.5, 2.0, -2.9);  // |b| > pi/2: the "other" branch of atan2
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(known[0], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(known[1], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(known[2], Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_LT(
      (internal::EulerAngles(r, {2, 1, 0}, known + Eigen::Vector3d(0.1, -0.1, 0.1)) - known).norm(),
      1e-12);
  EXPECT_LT((internal::EulerAngles(r, {2, 1, 0}, known + Eigen::Vector3d(4 * kPi, 0, 0)) - known -
             Eigen::Vector3d(4 * kPi, 0, 0))
                .norm(),
            1e-12);
  // Gimbal lock: still a reconstruction.
  const Eigen::Matrix3d lock = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d e = internal::EulerAngles(lock, {2, 1, 0}, Eigen::Vector3d::Zero());
  const Eigen::Matrix3d back = (Eigen::AngleAxisd(e[0], Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(e[2], Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  EXPECT_LT((back - lock).norm(), 1e-12);
}

}  // namespace
}  // namespace kin
