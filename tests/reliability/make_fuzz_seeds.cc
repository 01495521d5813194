// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/make_fuzz_seeds.cc
//
// kin-fuzz-seeds DIR: writes small seed inputs for the request-handler fuzzers of fuzz/service/
// into DIR/<target>/ (serialized request messages; for ik_session a sequence of length-prefixed
// IkSessionRequest messages, see fuzz/service/service_fuzz.h). Skeleton ids in the seeds are
// short tokens ("0".."3"); the fuzzers map such tokens to the skeletons they preload
// (planar_2link, planar_3link, ur5, iiwa14).

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "absl/strings/str_cat.h"
#include "tests/reliability/rel_support.h"

namespace {

namespace v1 = ::kinematics::v1;
using kin::reliability::ChainSkeleton;
using kin::reliability::WriteFile;

std::string g_dir;
int g_count = 0;

void Put(const std::string& target, const std::string& name, const std::string& bytes) {
  const std::string dir = absl::StrCat(g_dir, "/", target);
  ::mkdir(dir.c_str(), 0755);
  WriteFile(absl::StrCat(dir, "/", name), bytes);
  ++g_count;
}

void Put(const std::string& target, const std::string& name, const google::protobuf::Message& m) {
  Put(target, name, m.SerializeAsString());
}

v1::IkTarget Target(double x, double y) {
  v1::IkTarget t;
  t.set_frame("tip");
  t.mutable_position()->set_x(x);
  t.mutable_position()->set_y(y);
  return t;
}

std::string Framed(const std::vector<v1::IkSessionRequest>& messages) {
  std::string out;
  for (const auto& m : messages) {
    const std::string b = m.SerializeAsString();
    out.push_back(static_cast<char>(b.size() & 0xff));
    out.push_back(static_cast<char>((b.size() >> 8) & 0xff));
    out += b;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kUsage =
      "usage: kin-fuzz-seeds DIR (e.g. fuzz/corpus): writes the seed inputs of the "
      "request-handler\n"
      "fuzzers (fuzz/service/) into DIR/<target>/\n";
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (argc != 2 || argv[1][0] == '-' || argv[1][0] == '\0') {
    if (argc == 2)
      std::fprintf(stderr, "kin-fuzz-seeds: unknown flag or empty DIR '%s'\n", argv[1]);
    std::fputs(kUsage, stderr);
    return 2;
  }
  g_dir = argv[1];
  ::mkdir(g_dir.c_str(), 0755);

  // register
  {
    v1::RegisterSkeletonRequest r;
    *r.mutable_source()->mutable_skeleton() = ChainSkeleton(3, 0.3, "seed_chain");
    Put("register", "chain3", r);
    v1::Skeleton s = ChainSkeleton(2, 0.5, "seed_limits");
    s.mutable_frames(1)->add_lower(-1);
    s.mutable_frames(1)->add_upper(1);
    auto* m = s.mutable_frames(2)->mutable_mimic();
    m->set_leader("joint1");
    m->set_multiplier(0.5);
    s.mutable_frames(2)->mutable_orientation()->set_w(1);
    *r.mutable_source()->mutable_skeleton() = s;
    Put("register", "limits_mimic", r);
    v1::Skeleton b;
    b.set_name("ball_free");
    b.add_frames()->set_name("base");
    v1::Frame* f = b.add_frames();
    f->set_name("body");
    f->set_parent("base");
    f->set_type(v1::JOINT_TYPE_FREE);
    f = b.add_frames();
    f->set_name("shoulder");
    f->set_parent("body");
    f->set_type(v1::JOINT_TYPE_BALL);
    f->mutable_position()->set_z(0.3);
    *r.mutable_source()->mutable_skeleton() = b;
    Put("register", "ball_free", r);
    r.mutable_source()->set_urdf(
        "<robot name=\"u\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" "
        "type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0 0 0.1\" "
        "rpy=\"0 0 0.5\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" "
        "velocity=\"1\"/></joint></robot>");
    Put("register", "urdf", r);
    r.mutable_source()->set_bvh(
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n  JOINT Spine\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 "
        "Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 5 0\n    }\n  }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.033\n0 0 0 0 0 0 10 20 30\n");
    r.mutable_source()->set_bvh_scale(0.01);
    Put("register", "bvh", r);
  }
  // get_skeleton
  {
    v1::GetSkeletonRequest r;
    for (const char* id : {"0", "1", "2", "3"}) {
      r.set_skeleton_id(id);
      Put("get_skeleton", absl::StrCat("id", id), r);
    }
  }
  // forward_kinematics
  {
    v1::ForwardKinematicsRequest r;
    r.set_skeleton_id("0");
    r.add_configurations(0.5);
    r.add_configurations(0.5);
    Put("forward_kinematics", "planar", r);
    r.add_frames("tip");
    r.set_reference_frame("link1");
    r.set_layout(v1::POSE_LAYOUT_MATRIX_4X4);
    Put("forward_kinematics", "planar_ref_matrix", r);
    v1::ForwardKinematicsRequest b;
    b.set_skeleton_id("2");
    for (int i = 0; i < 4 * 6; ++i) b.add_configurations(0.1 * i);
    Put("forward_kinematics", "batch6", b);
    v1::ForwardKinematicsRequest in;
    *in.mutable_inline_skeleton()->mutable_skeleton() = ChainSkeleton(2, 0.4, "inline");
    in.add_configurations(0.1);
    in.add_configurations(-0.2);
    Put("forward_kinematics", "inline", in);
  }
  // jacobian
  {
    v1::ComputeJacobianRequest r;
    r.set_skeleton_id("1");
    for (int i = 0; i < 3; ++i) r.add_configuration(0.2 * i);
    r.set_frame("tip");
    Put("jacobian", "chain3", r);
    r.mutable_point()->set_x(0.1);
    r.set_expressed_in("link2");
    Put("jacobian", "point_expressed", r);
  }
  // solve_ik
  {
    v1::SolveIkRequest r;
    r.set_skeleton_id("0");
    auto* p = r.add_problems();
    p->add_seed(0.3);
    p->add_seed(0.3);
    *p->add_targets() = Target(1.2, 0.6);
    Put("solve_ik", "planar_dls", r);
    r.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC_2LINK);
    Put("solve_ik", "planar_analytic", r);
    for (v1::IkMethod m : {v1::IK_METHOD_PSEUDOINVERSE, v1::IK_METHOD_JACOBIAN_TRANSPOSE,
                           v1::IK_METHOD_CCD, v1::IK_METHOD_FABRIK}) {
      v1::SolveIkRequest q;
      q.set_skeleton_id("1");
      q.mutable_options()->set_method(m);
      q.mutable_options()->set_step_length(0.5);
      q.mutable_options()->add_locked_joints("theta2");
      q.mutable_options()->mutable_restarts()->set_value(false);
      *q.add_problems()->add_targets() = Target(0.5, 0.3);
      Put("solve_ik", absl::StrCat("method", static_cast<int>(m)), q);
    }
    v1::SolveIkRequest o;
    o.set_skeleton_id("3");  // iiwa14: frame flange
    v1::IkTarget t = Target(0.3, 0.2);
    t.set_frame("flange");
    t.mutable_position()->set_z(0.6);
    t.mutable_orientation()->set_w(std::sqrt(0.5));
    t.mutable_orientation()->set_z(std::sqrt(0.5));
    t.set_orientation_weight(0.5);
    *o.add_problems()->add_targets() = t;
    o.mutable_options()->set_continuity(v1::CONTINUITY_NEAREST_TO_SEED);
    Put("solve_ik", "orientation", o);
    // The closed form: every solution on the UR5 (three parallel axes), the iiwa's 7 joints
    // sampled, and the default method's closed-form path.
    v1::SolveIkRequest a;
    a.set_skeleton_id("2");  // ur5: frame tool0
    v1::IkTarget u = Target(0.4, -0.2);
    u.set_frame("tool0");
    u.mutable_position()->set_z(0.3);
    u.mutable_orientation()->set_x(1.0);
    *a.add_problems()->add_targets() = u;
    Put("solve_ik", "ur5_default_closed_form", a);
    a.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC);
    Put("solve_ik", "ur5_analytic", a);
    o.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC);
    o.mutable_options()->set_redundancy_samples(16);
    Put("solve_ik", "iiwa_analytic", o);
  }
  // describe_chain
  {
    v1::DescribeChainRequest r;
    r.set_skeleton_id("2");  // ur5
    r.set_tip("tool0");
    Put("describe_chain", "ur5", r);
    r.set_base("link1");
    for (int i = 0; i < 6; ++i) r.add_configuration(0.1 * i);
    r.add_locked_joints("joint6");
    Put("describe_chain", "ur5_base_locked", r);
    v1::DescribeChainRequest i;
    i.set_skeleton_id("3");  // iiwa14: 7 joints
    i.set_tip("flange");
    Put("describe_chain", "iiwa", i);
    v1::DescribeChainRequest p;
    p.set_skeleton_id("1");  // planar 3-link: no closed form
    p.set_tip("tip");
    Put("describe_chain", "planar3_none", p);
  }
  // ik_session
  {
    v1::IkSessionRequest open;
    open.mutable_open()->set_skeleton_id("0");
    open.mutable_open()->add_seed(0.3);
    open.mutable_open()->add_seed(0.8);
    std::vector<v1::IkSessionRequest> msgs = {open};
    for (int i = 0; i < 3; ++i) {
      v1::IkSessionRequest step;
      *step.mutable_targets()->add_targets() = Target(1.2, 0.5 + 0.02 * i);
      step.mutable_targets()->set_sequence(i + 1);
      msgs.push_back(step);
    }
    Put("ik_session", "planar_steps", Framed(msgs));
    v1::IkSessionRequest reseed;
    *reseed.mutable_targets()->add_targets() = Target(1.0, 0.2);
    reseed.mutable_targets()->add_reseed(0.1);
    reseed.mutable_targets()->add_reseed(0.2);
    Put("ik_session", "reseed", Framed({open, reseed}));
    Put("ik_session", "targets_first", Framed({reseed, open}));
  }
  std::printf("kin-fuzz-seeds: %d seeds written under %s\n", g_count, g_dir.c_str());
  return 0;
}
