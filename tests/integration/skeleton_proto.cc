// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/skeleton_proto.cc

#include "tests/integration/skeleton_proto.h"

namespace kin::testing {

namespace v1 = ::kinematics::v1;

v1::Skeleton ToProto(const Skeleton& skeleton) {
  v1::Skeleton out;
  out.set_name(skeleton.name);
  for (const FrameSpec& f : skeleton.frames) {
    v1::Frame* p = out.add_frames();
    p->set_name(f.name);
    p->set_parent(f.parent);
    p->set_joint_name(f.joint_name);
    switch (f.type) {
      case JointType::kFixed: p->set_type(v1::JOINT_TYPE_FIXED); break;
      case JointType::kRevolute: p->set_type(v1::JOINT_TYPE_REVOLUTE); break;
      case JointType::kPrismatic: p->set_type(v1::JOINT_TYPE_PRISMATIC); break;
      case JointType::kBall: p->set_type(v1::JOINT_TYPE_BALL); break;
      case JointType::kFree: p->set_type(v1::JOINT_TYPE_FREE); break;
    }
    p->mutable_position()->set_x(f.position.x());
    p->mutable_position()->set_y(f.position.y());
    p->mutable_position()->set_z(f.position.z());
    p->mutable_orientation()->set_w(f.orientation.w());
    p->mutable_orientation()->set_x(f.orientation.x());
    p->mutable_orientation()->set_y(f.orientation.y());
    p->mutable_orientation()->set_z(f.orientation.z());
    p->mutable_axis()->set_x(f.axis.x());
    p->mutable_axis()->set_y(f.axis.y());
    p->mutable_axis()->set_z(f.axis.z());
    for (double v : f.lower) p->add_lower(v);
    for (double v : f.upper) p->add_upper(v);
    if (f.mimic) {
      p->mutable_mimic()->set_leader(f.mimic->leader);
      p->mutable_mimic()->set_multiplier(f.mimic->multiplier);
      p->mutable_mimic()->set_offset(f.mimic->offset);
    }
  }
  return out;
}

}  // namespace kin::testing
